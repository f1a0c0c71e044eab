"""Mitsuba 3.9.1's roughconductor eval and pdf that src/bsdf/roughconductor.rs
(`eval_and_pdf_equal_mitsubas`) records, printed as its MITSUBA_VALUES
table: `python3 -m compare.roughconductor_values` (scalar_rgb).

wi at (theta 50, phi 30) degrees; wo at (35, 200) and (70, 215); the shading
frame is the identity (x the tangent of alpha_u).
"""
import math

import mitsuba as mi
import numpy as np

CASES = [
    ("Au", "beckmann", 0.3, 0.3, True),
    ("Cu", "ggx", 0.1, 0.1, True),
    ("none", "ggx", 0.3, 0.2, True),
    ("Al", "beckmann", 0.05, 0.3, True),
    ("Ag", "ggx", 0.6, 0.6, True),
    ("Cr", "beckmann", 0.2, 0.2, True),
    ("Au", "beckmann", 0.3, 0.3, False),
    ("none", "ggx", 0.3, 0.2, False),
]


def f32(x):
    """The shortest decimal that reads back as the same f32, as a Rust literal."""
    s = str(np.float32(float(x)))
    return s if any(c in s for c in ".e") else s + ".0"


def direction(theta, phi):
    t, p = math.radians(theta), math.radians(phi)
    return mi.Vector3f(math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t))


def main():
    mi.set_variant("scalar_rgb")
    si = mi.SurfaceInteraction3f()
    si.wi = direction(50, 30)
    si.sh_frame = mi.Frame3f([0, 0, 1])
    ctx = mi.BSDFContext()
    wos = [direction(35, 200), direction(70, 215)]
    for material, distribution, au, av, visible in CASES:
        spec = {"type": "roughconductor", "material": material, "distribution": distribution,
                "sample_visible": visible}
        if au == av:
            spec["alpha"] = au
        else:
            spec["alpha_u"], spec["alpha_v"] = au, av
        b = mi.load_dict(spec)
        values = []
        for wo in wos:
            f, pdf = b.eval(ctx, si, wo), b.pdf(ctx, si, wo)
            values.append("([" + ", ".join(f32(c) for c in f) + f"], {f32(pdf)})")
        print(f'    ("{material}", "{distribution}", {au}, {av}, {str(visible).lower()}, [{", ".join(values)}]),')


if __name__ == "__main__":
    main()
