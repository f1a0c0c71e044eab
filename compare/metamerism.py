#!/usr/bin/env python3
"""Writes the metamerism scene of issue 20 and checks that its two patches
have the same RGB:

    python3 -m compare.metamerism      # writes scenes/metamerism.xml,
                                       # scenes/spectra/{d65,lines}.spd

Two diffuse patches side by side, lit by one `directional` light whose
irradiance is the spectrum file `spectra/$light.spd` (`-D light=d65`, the
default, or `-D light=lines`):

    patch A   ρ_A(λ) = 0.5, a flat grey (wavelength:value pairs, 360–830 nm
              every 5 nm)
    patch B   ρ_B(λ) = ρ_A(λ) + m(λ), m a *metameric black*: its XYZ under
              D65 is zero, so ρ_A and ρ_B have the same linear sRGB

How m is made: let A be the 3 × 95 matrix that maps the 95 node values of
a piecewise-linear spectrum to its XYZ under D65 exactly as Mitsuba 3.9.1's
RGB variants compute it for a reflectance (the Riemann sum of
`spectrum_list_to_srgb` with `d65` = true: 1000 wavelengths over
[360, 830] nm, linear interpolation between the nodes, the CIE 1931 curves
and D65 of `mi.cie1931_xyz` / `mi.cie_d65`). Start from a wanted shape g
(+0.45 on a Gaussian bump of σ 6 nm at 610 nm, −0.45 on one at 450 nm:
where the `lines` light shines) and add three compensating bumps b_j
(σ 18 nm at 490, 530 and 570 nm, away from the lines) with weights c that
cancel g's XYZ: m = g + B c, c = −(A B)⁻¹ A g, so A m = 0. Then m lies in
[−0.414, 0.438] (ρ_B in [0.086, 0.938]) and is −0.414 at 450 nm, +0.438 at
610 nm. m is written with 6 decimals, which leaves |A m| ≈ 1e-7.

The check (printed, and in the scene's comment): the RGB of both patches
by Mitsuba's own conversion, `mi.spectrum_list_to_srgb(λ, ρ, bounded=True,
d65=True)`, what its scene loader calls for a reflectance
(src/core/properties.cpp), and by reading the written scene back with
`mi.load_file` + `mi.traverse` in scalar_rgb. They must agree to 1e-3
(they agree to ~1e-6). penumbra's conversion of the same elements is
asserted in tests/spectra.rs (`metamerism_patches_have_the_same_rgb`).

The lights: `d65.spd` is Mitsuba's `cie_d65` table (normalised D65, 5 nm,
360–830 nm) times a scale; `lines.spd` two 10 nm bands (flat tops 446–454
and 606–614 nm, 2 nm ramps). Under D65 the two patches look the same (in
RGB and in spectral rendering); under `lines` spectral rendering shows
ρ_A vs ρ_B at 450 and 610 nm, i.e. different colours, while RGB rendering
still shows the same colour (it only knows the patches' RGB).
"""
import os

import numpy as np

from compare import common

NODES = np.arange(360.0, 830.0 + 1e-9, 5.0)
STEPS = 1000
GREY = 0.5
# The two bands of the `lines` light (nm): (centre, half width of the flat top).
LINES = ((450.0, 4.0), (610.0, 4.0))
# m's wanted shape: +AMP near 610 nm, -AMP near 450 nm (bumps of width WIDTH),
# and the centres of the compensating bumps (width COMP_WIDTH).
AMP = 0.45
WIDTH = 6.0
COMPENSATORS = (490.0, 530.0, 570.0)
COMP_WIDTH = 18.0
D65_SCALE = 3.0  # irradiance scale of the D65 light
LINES_VALUE = 25.0  # irradiance of the bands' flat tops

SCENE = """<?xml version="1.0" encoding="utf-8"?>
<!-- Metamerism (issue 20). Written by `python3 -m compare.metamerism`
     (see its docstring); do not edit by hand.

     Two diffuse patches, A (left) a flat grey rho_A = {grey} and B (right)
     rho_B = rho_A + m with m a metameric black under D65 (XYZ of m under
     D65 zero in Mitsuba's conversion), so both have the same linear sRGB:
       Mitsuba 3.9.1 spectrum_list_to_srgb (reflectance, d65):
         A {rgb_a}
         B {rgb_b}
         max |A - B| = {diff:.1e}
     They are lit by one directional light of irradiance spectra/$light.spd:
     light=d65 (default): D65, both patches look the same in RGB and in
     spectral rendering; light=lines: two narrow bands at 450 and 610 nm,
     where m is {m450:+.3f} and {m610:+.3f}: in spectral rendering B is redder than A,
     in RGB rendering they stay the same. Direct light only (max_depth 2; the
     patches are coplanar, so there is no interreflection anyway), box
     filter, 128x64, black background. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="light" value="d65"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

{sensor}
    <emitter type="directional">
        <vector name="direction" x="0" y="-0.5" z="-1"/>
        <spectrum name="irradiance" filename="spectra/$light.spd"/>
    </emitter>

{patch_a}{patch_b}</scene>
"""


PATCH = """    <shape type="rectangle" id="{id}">
        <transform name="to_world">
            <scale x="0.6" y="0.6"/>
            <translate x="{x}"/>
        </transform>
        <bsdf type="diffuse">
            <spectrum name="reflectance" value="{rho}"/>
        </bsdf>
    </shape>
"""


def mitsuba():
    import mitsuba as mi
    if mi.variant() != "scalar_rgb":
        mi.set_variant("scalar_rgb")
    return mi


def hat_matrix(wavelengths, nodes=NODES):
    """H[i, k]: the weight of node k in the piecewise-linear spectrum at wavelengths[i]."""
    h = np.zeros((len(wavelengths), len(nodes)))
    for i, w in enumerate(wavelengths):
        k = min(np.searchsorted(nodes, w, side="right") - 1, len(nodes) - 2)
        t = (w - nodes[k]) / (nodes[k + 1] - nodes[k])
        h[i, k], h[i, k + 1] = 1.0 - t, t
    return h


def xyz_matrix():
    """The 3 x len(NODES) matrix: node values -> XYZ of the reflectance under D65 (Mitsuba's sum)."""
    mi = mitsuba()
    w = mi.MI_CIE_MIN + np.arange(STEPS) / (STEPS - 1) * (mi.MI_CIE_MAX - mi.MI_CIE_MIN)
    cmf = np.array([list(mi.cie1931_xyz(float(x))) for x in w])  # STEPS x 3
    d65 = np.array([float(mi.cie_d65(float(x))) for x in w])
    scale = (mi.MI_CIE_MAX - mi.MI_CIE_MIN) * mi.MI_CIE_Y_NORMALIZATION / STEPS
    return scale * (cmf * d65[:, None]).T @ hat_matrix(w)


def bump(center, width):
    return np.exp(-0.5 * ((NODES - center) / width) ** 2)


def metameric_black():
    a = xyz_matrix()
    g = AMP * (bump(LINES[1][0], WIDTH) - bump(LINES[0][0], WIDTH))
    b = np.stack([bump(c, COMP_WIDTH) for c in COMPENSATORS], axis=1)
    m = g - b @ np.linalg.solve(a @ b, a @ g)
    return np.round(m, 6), a


def pairs(values):
    return ", ".join(f"{w:g}:{v:.6f}".rstrip("0").rstrip(".") for w, v in zip(NODES, values))


def spd(header, wavelengths, values):
    return "".join(f"# {line}\n" for line in header) + "".join(
        f"{w:g} {v:.6g}\n" for w, v in zip(wavelengths, values))


def lines_spectrum():
    w, v = [], []
    for c, half in LINES:
        w += [c - half - 2, c - half, c + half, c + half + 2]
        v += [0.0, LINES_VALUE, LINES_VALUE, 0.0]
    return w, v


def main():
    mi = mitsuba()
    m, a = metameric_black()
    rho_a = np.full(len(NODES), GREY)
    rho_b = rho_a + m
    assert rho_b.min() >= 0.0 and rho_b.max() <= 1.0, (rho_b.min(), rho_b.max())
    print(f"m: min {m.min():.4f} max {m.max():.4f}, |A m| = {np.abs(a @ m).max():.2e} (XYZ)")
    text_a, text_b = pairs(rho_a), pairs(rho_b)
    parse = lambda t: [float(x.split(":")[1]) for x in t.split(", ")]  # noqa: E731
    rgb = [np.array(mi.spectrum_list_to_srgb(NODES.tolist(), parse(t), True, True), dtype=np.float64)
           for t in (text_a, text_b)]
    diff = float(np.abs(rgb[0] - rgb[1]).max())
    fmt = lambda c: "(" + ", ".join(f"{x:.6f}" for x in c) + ")"  # noqa: E731
    print(f"Mitsuba spectrum_list_to_srgb: A {fmt(rgb[0])}, B {fmt(rgb[1])}, max |A - B| {diff:.2e}")
    assert diff < 1e-3
    scenes = common.REPO / "scenes"
    (scenes / "spectra").mkdir(exist_ok=True)
    d65 = [float(mi.cie_d65(float(x))) * D65_SCALE for x in NODES]
    (scenes / "spectra" / "d65.spd").write_text(spd(
        ["CIE D65 as Mitsuba 3.9.1's cie_d65 table (D65 / 98.997, 5 nm, 360-830 nm) times "
         f"{D65_SCALE:g};", "written by `python3 -m compare.metamerism` for scenes/metamerism.xml.",
         "wavelength (nm) value"], NODES, d65))
    lw, lv = lines_spectrum()
    (scenes / "spectra" / "lines.spd").write_text(spd(
        ["Two narrow bands, flat tops 446-454 nm and 606-614 nm with 2 nm ramps, value "
         f"{LINES_VALUE:g}, zero elsewhere;", "written by `python3 -m compare.metamerism` for "
         "scenes/metamerism.xml.", "wavelength (nm) value"], lw, lv))
    path = scenes / "metamerism.xml"
    path.write_text(SCENE.format(grey=GREY, rgb_a=fmt(rgb[0]), rgb_b=fmt(rgb[1]), diff=diff, m450=float(np.interp(450, NODES, m)),
                                 m610=float(np.interp(610, NODES, m)),
                                 patch_a=PATCH.format(id="patch-a", x=-0.7, rho=text_a),
                                 patch_b=PATCH.format(id="patch-b", x=0.7, rho=text_b),
                                 sensor=common.sensor_xml(40, "0, 0, 4", "0, 0, 0", 128, 64)))
    # the written scene read back by Mitsuba's loader
    params = mi.traverse(mi.load_file(str(path)))
    back = [np.array(params[f"{p}.bsdf.reflectance.value"], dtype=np.float64) for p in ("patch-a", "patch-b")]
    print(f"read back by mi.load_file: A {fmt(back[0])}, B {fmt(back[1])}, "
          f"max |A - B| {np.abs(back[0] - back[1]).max():.2e}")
    assert np.abs(back[0] - back[1]).max() < 1e-3
    print(f"wrote {path.relative_to(common.REPO)}, scenes/spectra/d65.spd, scenes/spectra/lines.spd")


if __name__ == "__main__":
    main()
