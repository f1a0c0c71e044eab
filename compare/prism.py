#!/usr/bin/env python3
"""Writes the dispersion scene of issue 20 and the glass spectra it uses:

    python3 -m compare.prism    # writes scenes/prism.xml, scenes/prism/*.xml,
                                # scenes/meshes/prism.obj,
                                # scenes/spectra/ior/{N-BK7,SF11}.spd

**The glasses.** n(λ) of Schott N-BK7 and SF11 from the three-term Sellmeier
formula of the Schott optical glass catalogue,

    n²(λ) − 1 = Σ_i B_i λ² / (λ² − C_i),   λ in µm,

with the catalogue's coefficients (SCHOTT optical glass data sheets; the
same numbers as refractiveindex.info's "SCHOTT" entries for N-BK7 and SF11):

    N-BK7  B = 1.03961212, 0.231792344, 1.01046945
           C = 0.00600069867, 0.0200179144, 103.560653        n_d 1.51680
    SF11   B = 1.73759695, 0.313747346, 1.89878101
           C = 0.013188707, 0.0623068142, 155.23629            n_d 1.78472

tabulated every nm over 350–850 nm (penumbra reads a spectral η by linear
interpolation; the interpolation error of this table is below 3e-6). The
script checks n at the d line (587.5618 nm) against the catalogue's n_d to
5e-5 and prints the Abbe numbers V_d = (n_d − 1)/(n_F − n_C) (64.17 and
25.68; the catalogues give 64.17 and 25.76).

**The scene** (our own geometry): a 45° prism of SF11 (an isosceles
triangle of apex angle 45° and faces 6 long in the x-z plane, 4 high,
centroid near z = 6) in front of a pinhole camera at the origin looking
down +z (24° horizontal field of view, 96 × $height pixels). The prism is
turned so that at 550 nm the central ray passes at minimum deviation
D₀ = 2·asin(n·sin 22.5°) − 45° = 41.54° (n = n_SF11(550 nm)). Far behind
it, 4000 units from where the central ray leaves the prism, along the
deviated directions D₀ − 7°, D₀ and D₀ + 7° (rotating from +z towards −x),
stand three thin vertical emitting bars (15 wide: 0.21°, 0.86 pixel;
8000 high) of radiance `$light` (an .spd file; default spectra/d65.spd,
D65 × 3). Nothing else: a camera ray either passes the prism to a bar or
to the black background, so a path tracer converges in a few hundred
samples per pixel, and the bars' edges spread into spectra, 4.5° (18
pixels) from 400 to 700 nm. (A 60° prism of SF11 reflects totally at the
exit face 3° off minimum deviation.) `-D glass=dispersive` (default) gives the prism the
SF11 spectrum (scenes/prism/glass-dispersive.xml, penumbra only);
`-D glass=constant` gives it the constant `$ior` (default n_d of SF11,
1.78472; scenes/prism/glass-constant.xml), what Mitsuba renders.

The 2-D geometry (the y = 0 plane) is checked here by tracing the central
ray with Snell's law: it leaves the prism at D₀, and every column's ray
enters by the face towards the camera and leaves by the other.
"""
import math
import os

import numpy as np

from compare import common

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

GLASSES = {
    "N-BK7": ((1.03961212, 0.231792344, 1.01046945), (0.00600069867, 0.0200179144, 103.560653), 1.51680, 64.17),
    "SF11": ((1.73759695, 0.313747346, 1.89878101), (0.013188707, 0.0623068142, 155.23629), 1.78472, 25.76),
}
D_LINE, F_LINE, C_LINE = 587.5618, 486.1327, 656.2725

APEX = math.radians(45.0)
SIDE = 6.0
HEIGHT = 4.0
CENTER_Z = 6.0
BAR_DISTANCE = 4000.0
BAR_WIDTH = 15.0
BAR_HEIGHT = 8000.0
BAR_OFFSETS = (-7.0, 0.0, 7.0)
FOV = 24.0
WIDTH = 96
DESIGN_WAVELENGTH = 550.0


def sellmeier(glass, nm):
    b, c, _, _ = GLASSES[glass]
    l2 = (np.asarray(nm, dtype=float) / 1000.0) ** 2
    return np.sqrt(1.0 + sum(bi * l2 / (l2 - ci) for bi, ci in zip(b, c)))


def write_spd(glass):
    nm = np.arange(350.0, 850.0 + 1e-9, 1.0)
    n = sellmeier(glass, nm)
    b, c, nd, _ = GLASSES[glass]
    lines = [
        f"# Schott {glass}: refractive index n(lambda) from the catalogue's Sellmeier coefficients",
        f"# B = {b}, C = {c} (um^2); n_d = {nd}. Written by `python3 -m compare.prism`.",
        "# wavelength (nm) index",
    ] + [f"{w:.0f} {v:.7f}" for w, v in zip(nm, n)]
    path = os.path.join(ROOT, "scenes", "spectra", "ior", f"{glass}.spd")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    # Checks: n_d against the catalogue, the table's interpolation error, V_d.
    n_d = float(sellmeier(glass, D_LINE))
    assert abs(n_d - nd) < 5e-5, (glass, n_d, nd)
    fine = np.linspace(360.0, 830.0, 4701)
    err = np.max(np.abs(np.interp(fine, nm, n) - sellmeier(glass, fine)))
    assert err < 3e-6, (glass, err)
    abbe = (n_d - 1.0) / float(sellmeier(glass, F_LINE) - sellmeier(glass, C_LINE))
    print(f"{glass}: n_d {n_d:.5f} (catalogue {nd}), V_d {abbe:.2f} (catalogue {GLASSES[glass][3]}), "
          f"table interpolation error {err:.1e}, n(400) {float(sellmeier(glass, 400)):.5f}, "
          f"n(700) {float(sellmeier(glass, 700)):.5f}")


def direction(phi):
    """The unit vector in the x-z plane at angle phi from +z towards -x."""
    return np.array([-math.sin(phi), 0.0, math.cos(phi)])


def min_deviation(n):
    return 2.0 * math.asin(n * math.sin(APEX / 2.0)) - APEX


def prism_vertices():
    """(apex, v1, v2) in the y = 0 plane: v1 the base vertex on the camera's side."""
    d0 = min_deviation(float(sellmeier("SF11", DESIGN_WAVELENGTH)))
    inside = direction(d0 / 2.0)  # the ray inside, parallel to the base
    apex_dir = np.array([math.cos(d0 / 2.0), 0.0, math.sin(d0 / 2.0)])  # perpendicular, away from the base
    # An isosceles triangle of apex angle APEX and faces SIDE long.
    h = SIDE * math.cos(APEX / 2.0)
    half_base = SIDE * math.sin(APEX / 2.0)
    c = np.array([0.0, 0.0, CENTER_Z])
    apex = c + apex_dir * (2.0 * h / 3.0)
    v1 = c - apex_dir * (h / 3.0) - inside * half_base
    v2 = c - apex_dir * (h / 3.0) + inside * half_base
    # Shift along x so that the central camera ray (x = 0) meets the entry
    # face where the internal ray through the centroid does.
    t, _ = hit_segment(c - inside * 10.0, inside, v1, apex)
    shift = np.array([(c - inside * 10.0 + inside * t)[0], 0.0, 0.0])
    return d0, apex - shift, v1 - shift, v2 - shift


def exit_point():
    """Where the central ray at the design wavelength leaves the prism."""
    d0, apex, v1, v2 = prism_vertices()
    c = (apex + v1 + v2) / 3.0
    inside = direction(d0 / 2.0)
    t, _ = hit_segment(c, inside, v2, apex)
    return c + inside * t


def refract(d, n_out, eta):
    """Snell: d through a face of outward normal n_out, eta = n_t / n_i."""
    normal = n_out if np.dot(d, n_out) < 0 else -n_out
    cos_i = -np.dot(d, normal)
    k = 1.0 - (1.0 - cos_i * cos_i) / (eta * eta)
    if k <= 0:
        return None
    return d / eta + normal * (cos_i / eta - math.sqrt(k))


def hit_segment(o, d, a, b):
    """Ray o + t d against segment a-b in the x-z plane: (t, s) or None."""
    e = b - a
    m = np.array([[d[0], -e[0]], [d[2], -e[2]]])
    if abs(np.linalg.det(m)) < 1e-12:
        return None
    t, s = np.linalg.solve(m, np.array([a[0] - o[0], a[2] - o[2]]))
    return (t, s) if t > 1e-9 and 0.0 <= s <= 1.0 else None


def outward(a, b, centroid):
    e = b - a
    n = np.array([e[2], 0.0, -e[0]])
    n /= np.linalg.norm(n)
    return n if np.dot(n, (a + b) / 2.0 - centroid) > 0 else -n


def trace_2d(theta, n):
    """The exit direction angle of the camera ray at angle theta, or a reason."""
    _, apex, v1, v2 = prism_vertices()
    centroid = (apex + v1 + v2) / 3.0
    o, d = np.zeros(3), direction(theta)
    first = hit_segment(o, d, v1, apex)
    if first is None:
        return "misses the entry face"
    p = o + d * first[0]
    d = refract(d, outward(v1, apex, centroid), n)
    second = hit_segment(p, d, v2, apex)
    if second is None:
        return "leaves through the base"
    d = refract(d, outward(v2, apex, centroid), 1.0 / n)
    if d is None:
        return "is reflected totally at the exit face"
    return math.atan2(-d[0], d[2])


def write_mesh():
    _, apex, v1, v2 = prism_vertices()
    bottom = [p + np.array([0.0, -HEIGHT / 2.0, 0.0]) for p in (apex, v1, v2)]
    top = [p + np.array([0.0, HEIGHT / 2.0, 0.0]) for p in (apex, v1, v2)]
    verts = bottom + top
    centroid = sum(verts) / 6.0
    quads = [(0, 1, 4, 3), (1, 2, 5, 4), (2, 0, 3, 5)]
    tris = [(0, 1, 2), (3, 4, 5)] + [t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]
    oriented = []
    for t in tris:
        a, b, c = (verts[i] for i in t)
        n = np.cross(b - a, c - a)
        oriented.append(t if np.dot(n, (a + b + c) / 3.0 - centroid) > 0 else (t[0], t[2], t[1]))
    lines = ["# A 45-degree prism (see compare/prism.py, which writes this file)."]
    lines += [f"v {v[0]:.9f} {v[1]:.9f} {v[2]:.9f}" for v in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in oriented]
    with open(os.path.join(ROOT, "scenes", "meshes", "prism.obj"), "w") as f:
        f.write("\n".join(lines) + "\n")


def bar_xml(index, phi):
    origin = exit_point()
    center = origin + direction(phi) * BAR_DISTANCE
    return f"""    <shape type="rectangle" id="bar-{index}">
        <transform name="to_world">
            <scale x="{BAR_WIDTH / 2}" y="{BAR_HEIGHT / 2}"/>
            <lookat origin="{center[0]:.6f}, 0, {center[2]:.6f}" target="{origin[0]:.6f}, 0, {origin[2]:.6f}" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <spectrum name="radiance" filename="$light"/>
        </emitter>
    </shape>
"""


def write_scene():
    d0, _, _, _ = prism_vertices()
    n_d = GLASSES["SF11"][2]
    bars = "".join(bar_xml(i, d0 + math.radians(o)) for i, o in enumerate(BAR_OFFSETS))
    scene = f"""<?xml version="1.0" encoding="utf-8"?>
<!-- Dispersion (issue 20). Written by `python3 -m compare.prism` (see its
     docstring); do not edit by hand.

     A 45-degree prism of Schott SF11 (meshes/prism.obj) in front of the
     camera, turned so that the central ray passes it at minimum deviation
     D0 = {math.degrees(d0):.4f} deg at 550 nm; three thin vertical emitting bars
     far behind it along D0 - 7, D0, D0 + 7 deg, radiance $light. Seen
     through the prism, each bar's edges spread into a spectrum.
     -D glass=dispersive (default): int_ior is SF11's n(lambda)
     (spectra/ior/SF11.spd; a penumbra extension, spectral mode refracts
     each wavelength with its own index; RGB mode uses n_d);
     -D glass=constant: int_ior = $ior (default {n_d}, SF11's n_d), what
     Mitsuba 3.9.1 can render. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="height" value="64"/>
    <default name="glass" value="dispersive"/>
    <default name="ior" value="{n_d}"/>
    <default name="light" value="spectra/d65.spd"/>

    <integrator type="path">
        <integer name="max_depth" value="16"/>
    </integrator>

{common.sensor_xml(f"{FOV:g}", "0, 0, 0", "0, 0, 1", WIDTH, "$height")}
    <include filename="prism/glass-$glass.xml"/>

    <shape type="obj">
        <string name="filename" value="meshes/prism.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="glass"/>
    </shape>

{bars}</scene>
"""
    with open(os.path.join(ROOT, "scenes", "prism.xml"), "w") as f:
        f.write(scene)
    os.makedirs(os.path.join(ROOT, "scenes", "prism"), exist_ok=True)
    glass = {
        "dispersive": '    <bsdf type="dielectric" id="glass">\n'
        '        <spectrum name="int_ior" filename="spectra/ior/SF11.spd"/>\n'
        '        <string name="ext_ior" value="vacuum"/>\n    </bsdf>\n',
        "constant": '    <bsdf type="dielectric" id="glass">\n'
        '        <float name="int_ior" value="$ior"/>\n'
        '        <string name="ext_ior" value="vacuum"/>\n    </bsdf>\n',
    }
    for name, body in glass.items():
        with open(os.path.join(ROOT, "scenes", "prism", f"glass-{name}.xml"), "w") as f:
            f.write(f'<?xml version="1.0" encoding="utf-8"?>\n<!-- The prism\'s glass for scenes/prism.xml '
                    f'(-D glass={name}); written by `python3 -m compare.prism`. -->\n<scene version="3.0.0">\n'
                    f"{body}</scene>\n")


def check_geometry():
    d0, _, _, _ = prism_vertices()
    n = float(sellmeier("SF11", DESIGN_WAVELENGTH))
    central = trace_2d(0.0, n)
    assert abs(central - d0) < 1e-9, (central, d0)
    half = math.radians(FOV / 2.0)
    for nm in (360.0, 400.0, 550.0, 700.0, 830.0):
        for theta in np.linspace(-half, half, 97):
            out = trace_2d(theta, float(sellmeier("SF11", nm)))
            assert not isinstance(out, str), (nm, math.degrees(theta), out)
    print(f"D0 = {math.degrees(d0):.4f} deg at {DESIGN_WAVELENGTH} nm; every column's ray passes the prism")


def main():
    for glass in GLASSES:
        write_spd(glass)
    write_mesh()
    write_scene()
    check_geometry()


if __name__ == "__main__":
    main()
