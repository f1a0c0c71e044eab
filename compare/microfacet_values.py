"""Mitsuba 3.9.1's MicrofacetDistribution values that
src/bsdf/microfacet.rs (`values_equal_mitsubas`,
`smith_g1_at_grazing_angles_equal_mitsubas`) records:
`python3 -m compare.microfacet_values` (scalar_rgb, no LLVM needed).

alpha = (0.3, 0.2); wi at (theta 50, phi 30) degrees, wo at (35, 200), m the
half vector; D, G1, G, pdf and three samples per type and sampler.
"""
import math

import mitsuba as mi


def direction(theta, phi):
    t, p = math.radians(theta), math.radians(phi)
    return mi.Vector3f(math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t))


def main():
    mi.set_variant("scalar_rgb")
    wi, wo = direction(50, 30), direction(35, 200)
    m = mi.Vector3f(wi + wo)
    m = m / math.sqrt(sum(c * c for c in m))
    for name, kind in [("GGX", mi.MicrofacetType.GGX), ("Beckmann", mi.MicrofacetType.Beckmann)]:
        for visible in [True, False]:
            d = mi.MicrofacetDistribution(kind, 0.3, 0.2, visible)
            print(f"{name} sample_visible={visible}")
            print(f"  D {d.eval(m)!r} G1(wi) {d.smith_g1(wi, m)!r} G1(wo) {d.smith_g1(wo, m)!r}"
                  f" G {d.G(wi, wo, m)!r} pdf {d.pdf(wi, m)!r}")
            for u in [(0.3, 0.7), (0.9, 0.1), (0.05, 0.55)]:
                mm, pdf = d.sample(wi, mi.Point2f(*u))
                print(f"  sample u={u}: m {list(mm)} pdf {pdf!r}")
        d = mi.MicrofacetDistribution(kind, 0.3, 0.2, True)
        print(f"{name} smith_g1(v at (80, 30), z) {d.smith_g1(direction(80, 30), mi.Vector3f(0, 0, 1))!r}")


if __name__ == "__main__":
    main()
