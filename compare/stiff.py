#!/usr/bin/env python3
"""Mitsuba 3.9.1 on penumbra's stiff and extreme cases (tests/stiff.rs).

Every case of tests/stiff.rs that Mitsuba can express is rebuilt here with the
same scene generator (geometry, camera, resolution, spp, parameters; ported
from the Rust `format!` strings), rendered with Mitsuba, and measured against
the same analytic expectation the Rust test asserts. Writes
compare/results/stiff.md (table) and compare/results/stiff.csv.

    nice -n 10 python3 -m compare.stiff [--variant llvm_ad_rgb] [--out-dir compare/results]

Differences from the Rust scenes, all deliberate:
  * every generated film gets <rfilter type="box"/>: penumbra always uses a
    box filter (it approximates the others by box), Mitsuba's hdrfilm
    defaults to gaussian, which would blur the per-pixel expectations;
  * seeds are the Rust seeds, but the two renderers' random streams differ;
  * where the Rust test uses its own camera/intersector to pick pixels
    (plane pixels, covered pixels) this script uses the same rule on an
    analytic float64 pinhole camera with Mitsuba's conventions
    (compare/README.md: film (0,0) is top-left and looks camera-left/up);
  * case 7 (tiny sphere light): the Rust test averages the analytic value
    over the exact sub-pixel positions its sampler used. Here the 64 spp are
    64 renders at 1 spp with an `aov` position channel, which gives each
    sample's hit point exactly; the pixel-footprint average (32x32
    supersampled) is reported too.
Standard errors come from compare/mitsuba_run.py's `rgb_moment` wrapper
(per-pixel second moment).
"""
import argparse
import csv
import math
import os
import tempfile
import time
import warnings

import mitsuba as mi
import numpy as np

from compare import common
from compare import mitsuba_run as mr

HERE = os.path.dirname(os.path.abspath(__file__))
PROJECT = str(common.REPO)

F32 = np.float32
TMP = tempfile.mkdtemp(prefix="penumbra-stiff-mitsuba-")


# ---------------------------------------------------------------- formatting
def e32(x):
    """Rust `{:e}` of an f32: shortest round-trip digits."""
    return np.format_float_scientific(F32(x), unique=True, trim="-")


def e64(x):
    return np.format_float_scientific(np.float64(x), unique=True, trim="-")


def v(p):
    """Rust v(): an f32 Vec3 as 'x, y, z'."""
    return ", ".join(e32(c) for c in p)


def vec3(*c):
    return np.array(c, dtype=F32)


# ---------------------------------------------------------------- rendering
def render_xml(xml, spp, seed, moment=False, name="scene"):
    """Renders XML text. Returns (rgb HxWx3 float64, sample variance HxWx3 or
    None). moment=True wraps the integrator in rgb_moment (needs a
    non-self-closing <integrator> element)."""
    path = os.path.join(TMP, name + ".xml")
    with open(path, "w") as f:
        f.write(xml)
    scene, _ = mr.load_scene(path, wrap_integrator="rgb_moment" if moment else None)
    arr, _, _ = mr.render_loaded(scene, spp, seed)
    arr = arr.astype(np.float64)
    rgb = arr[..., :3]
    if not moment:
        return rgb, None
    m2 = arr[..., -3:]
    return rgb, np.maximum(m2 - rgb ** 2, 0.0)


def image_mean_se(rgb, var, spp, channel=0):
    n = rgb.shape[0] * rgb.shape[1]
    mean = rgb[..., channel].mean()
    se = math.sqrt((var[..., channel] / spp).sum()) / n
    return mean, se


def nonfinite(a):
    return int(np.count_nonzero(~np.isfinite(a)))


# ---------------------------------------------------------------- analytic camera
def camera_rays(origin, target, up, fov_deg, w, h, offsets):
    """Pinhole rays (float64) with Mitsuba's perspective conventions
    (fov_axis x). offsets: list of (dx, dy) in pixel units. Returns
    (o (3,), d (len(offsets), h, w, 3), unit)."""
    o = np.asarray(origin, np.float64)
    fwd = np.asarray(target, np.float64) - o
    fwd /= np.linalg.norm(fwd)
    left = np.cross(np.asarray(up, np.float64), fwd)
    left /= np.linalg.norm(left)
    upv = np.cross(fwd, left)
    tx = math.tan(math.radians(fov_deg) / 2)
    ty = tx * h / w
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    out = []
    for dx, dy in offsets:
        u = (xs + dx) / w
        vv = (ys + dy) / h
        lx = (1 - 2 * u) * tx
        ly = (1 - 2 * vv) * ty
        d = lx[..., None] * left + ly[..., None] * upv + fwd
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        out.append(d)
    return o, np.stack(out)


def hit_plane_z0(o, d, half):
    """Hit point on the rectangle z = 0, |x|,|y| <= half; NaN where missed."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[2] / d[..., 2]
    p = o + t[..., None] * d
    ok = (t > 0) & (np.abs(p[..., 0]) <= half) & (np.abs(p[..., 1]) <= half)
    p[~ok] = np.nan
    return p, ok


def hit_sphere(o, d, c, r):
    """Nearest hit on a sphere (float64), NaN where missed."""
    oc = o - np.asarray(c, np.float64)
    b = (d * oc).sum(-1)
    cc = (oc * oc).sum() - r * r
    disc = b * b - cc
    ok = disc >= 0
    t = -b - np.sqrt(np.where(ok, disc, 0))
    ok &= t > 0
    p = o + t[..., None] * d
    p[~ok] = np.nan
    return p, ok


CORNERS = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]


# ---------------------------------------------------------------- scene generators (ports of tests/stiff.rs)
def white_sphere(s, t, rho, max_depth, rr_depth, res, spp):
    s32 = F32(s)
    t = np.asarray(t, F32)
    origin = vec3(0.3, -0.2, 0.1) * s32 + t
    target = vec3(1.0, 0.5, 0.0) * s32 + t
    return f"""<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{max_depth}"/><integer name="rr_depth" value="{rr_depth}"/></integrator>
        <sensor type="perspective"><float name="fov" value="90"/><float name="near_clip" value="{e64(1e-3 * s)}"/><float name="far_clip" value="{e64(1e3 * s)}"/>
            <transform name="to_world"><lookat origin="{v(origin)}" target="{v(target)}" up="0, 0, 1"/></transform>
            <sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>
            <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/><rfilter type="box"/></film></sensor>
        <shape type="sphere"><point name="center" value="{v(t)}"/><float name="radius" value="{e64(s)}"/>
            <boolean name="flip_normals" value="true"/>
            <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"""


def cornell(s, t, res):
    with open(os.path.join(PROJECT, "scenes", "cornell-box.xml")) as f:
        text = f.read()
    t = np.asarray(t, F32)
    origin = vec3(0.0, 0.0, 3.9) * F32(s) + t
    reps = [
        ('<lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>',
         f'<lookat origin="{v(origin)}" target="{v(t)}" up="0, 1, 0"/>'),
        ('<float name="near_clip" value="0.001"/>', f'<float name="near_clip" value="{e64(1e-3 * s)}"/>'),
        ('<float name="far_clip" value="100.0"/>', f'<float name="far_clip" value="{e64(100.0 * s)}"/>'),
        ("$res", str(res)),
    ]
    for a, b in reps:
        assert a in text, a
        text = text.replace(a, b)
    out, rest = "", text
    while "<shape" in rest:
        i = rest.index("<shape")
        head, tail = rest[:i], rest[i:]
        out += head
        end = tail.index("</transform>")
        out += tail[:end] + f'<scale value="{e64(s)}"/><translate value="{v(t)}"/>'
        rest = tail[end:]
    return out + rest


def normalize32(p):
    p = p.astype(F32)
    length = F32(math.sqrt(float(F32(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]))))
    return (p * (F32(1.0) / length)).astype(F32)


def icosphere(subdivisions):
    p = F32((1.0 + math.sqrt(5.0)) / 2.0)
    base = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p), (0, 1, -p),
            (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]
    verts = [normalize32(np.array(b, F32)) for b in base]
    faces = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
             [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
             [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    for _ in range(subdivisions):
        cache = {}

        def mid(a, b):
            k = (min(a, b), max(a, b))
            if k not in cache:
                verts.append(normalize32((verts[a] + verts[b]) * F32(0.5)))
                cache[k] = len(verts) - 1
            return cache[k]

        nxt = []
        for a, b, c in faces:
            ab = mid(a, b)
            bc = mid(b, c)
            ca = mid(c, a)
            nxt += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = nxt
    return verts, faces


def obj_text(verts, faces):
    def f(x):
        return np.format_float_positional(F32(x), unique=True, trim="-")
    s = "".join(f"v {f(p[0])} {f(p[1])} {f(p[2])}\n" for p in verts)
    return s + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)


# ---------------------------------------------------------------- cases
def tag_of(s, t):
    at = "" if tuple(t) == (0, 0, 0) else " at (" + ", ".join("%g" % c for c in t) + ")"
    return "scale %g%s" % (s, at)


ROWS = []


def row(case, expected, measured, note, **raw):
    ROWS.append({"case": case, "expected": expected, "measured": measured, "note": note, **raw})
    print(f"  {case}: {measured}  [{note}]", flush=True)


def case1_white_sphere():
    rho, depth = 0.9, 8
    expected = (1 - rho ** depth) / (1 - rho)
    cases = [(1.0, (0, 0, 0)), (1e-6, (0, 0, 0)), (1e-3, (0, 0, 0)), (1e3, (0, 0, 0)), (1e6, (0, 0, 0)),
             (1.0, (1e4, -2e4, 3e4)), (1.0, (1e6, 1e6, -1e6)), (1e-3, (1e5, 0, 0))]
    for s, t in cases:
        rgb, _ = render_xml(white_sphere(s, t, rho, depth, 1000, 24, 8), 8, 1, name="ws")
        rel = rgb[..., 0] / expected - 1
        black = float(np.mean(rgb.sum(-1) == 0))
        tag = tag_of(s, t)
        note = "baseline (per-sample quirk)" if (s, t) == (1.0, (0, 0, 0)) else ""
        if black > 0:
            note = f"{black:.0%} black pixels"
        elif rel.mean() < -0.01:
            note = f"ENERGY LOST: pixel mean {rgb[..., 0].mean():.3f} (1 = emission only)"
        elif rel.mean() > 0.01:
            note = "energy gained"
        row(f"1 white sphere {tag}", f"{expected:.6f} every pixel (Rust: max rel err < 1e-4)",
            f"max {np.max(np.abs(rel)):.2e}, mean {rel.mean():+.2e}", note,
            max_rel=float(np.max(np.abs(rel))), mean_rel=float(rel.mean()), black_frac=black,
            nonfinite=nonfinite(rgb))


def case2_cornell():
    base, bvar = render_xml(cornell(1.0, (0, 0, 0), 48), 64, 11, moment=True, name="cb")
    bm = base.mean()
    bse = math.sqrt((bvar / 64).sum()) / bvar.size
    row("2 Cornell unit (reference)", "-", f"image mean {bm:.5f} ± {bse:.1e}, black {np.mean(base.sum(-1) == 0):.1%}",
        "independent render, seed 11", mean=bm, se=bse)
    for s, t in [(1e-6, (0, 0, 0)), (1e-3, (0, 0, 0)), (1e3, (0, 0, 0)), (1e6, (0, 0, 0)),
                 (1.0, (1e4, 1e4, 1e4)), (1.0, (-1e6, 1e6, 1e6))]:
        rgb, var = render_xml(cornell(s, t, 48), 64, 12, moment=True, name="cb")
        m = rgb.mean()
        se = math.sqrt((var / 64).sum()) / var.size
        rel = m / bm - 1
        z = (m - bm) / math.sqrt(se ** 2 + bse ** 2)
        black = float(np.mean(rgb.sum(-1) == 0))
        tag = tag_of(s, t)
        note = f"z = {z:+.1f}" + ("" if abs(z) < 4.5 else " BIASED")
        row(f"2 Cornell {tag}", "= unit render (Rust: block z-test, image z within ±4.5)",
            f"mean {rel:+.2%} vs unit, black {black:.1%}", note,
            rel_mean=rel, z=z, black_frac=black, nonfinite=nonfinite(rgb))


def case3_icosphere():
    d = os.path.join(TMP, "ico")
    os.makedirs(d, exist_ok=True)
    verts, faces = icosphere(3)
    with open(os.path.join(d, "ico.obj"), "w") as f:
        f.write(obj_text(verts, faces))
    xml = f"""<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="6"/><integer name="rr_depth" value="100"/></integrator>
            <sensor type="perspective"><float name="fov" value="90"/>
                <transform name="to_world"><lookat origin="0.1, -0.2, 0.05" target="0.9, 0.3, 0.2" up="0, 0, 1"/></transform>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film></sensor>
            <shape type="obj"><string name="filename" value="{os.path.join(d, 'ico.obj')}"/><boolean name="face_normals" value="true"/>
                <boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"""
    rgb, var = render_xml(xml, 64, 2, moment=True, name="ico")
    mean, se = image_mean_se(rgb, var, 64)
    expected = (1 - 0.5 ** 6) / 0.5
    z = (mean - expected) / se if se > 0 else float("inf")
    row(f"3 icosphere enclosure ({len(faces)} tris)", f"{expected:.5f} (Rust: within 5 SE)",
        f"mean {mean:.5f} ± {se:.1e} ({mean / expected - 1:+.2e})",
        f"z = {z:+.1f}; black px {np.mean(rgb.sum(-1) == 0):.1%}, min px {rgb[..., 0].min():.4f}",
        mean=mean, se=se, z=z, nonfinite=nonfinite(rgb))


def case4_grazing():
    g = F32(math.radians(89.9))
    gs, gc = F32(math.sin(g)), F32(math.cos(g))
    light = np.array([gs, 0.0, -gc], F32)
    rho, e = 0.6, 3.0
    eye = np.array([F32(-50.0) * gs, 0.3, F32(50.0) * gc], F32)
    xml = f"""<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="2"/></integrator>
        <sensor type="perspective"><float name="fov" value="0.2"/><float name="near_clip" value="1e-3"/>
            <transform name="to_world"><lookat origin="{v(eye)}" target="0, 0.3, 0" up="0, 0, 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/><rfilter type="box"/></film></sensor>
        <emitter type="directional"><vector name="direction" value="{v(light)}"/><float name="irradiance" value="{e}"/></emitter>
        <shape type="rectangle"><transform name="to_world"><scale value="1000"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf></shape>
        </scene>"""
    rgb, _ = render_xml(xml, 4, 0, name="grazing")
    expected = F32(rho) * F32(e) * gc / F32(math.pi)
    o, d = camera_rays(eye.astype(np.float64), (0, 0.3, 0), (0, 0, 1), 0.2, 64, 64, CORNERS)
    _, ok = hit_plane_z0(o, d, 1000.0)
    plane = ok.all(axis=0)
    rel = rgb[..., 0][plane] / float(expected) - 1
    bad = int(np.count_nonzero(np.abs(rel) >= 1e-3))
    row("4 grazing 89.9° light and view", f"{float(expected):.5e} on {plane.sum()} plane px (Rust: all within 1e-3)",
        f"max {np.max(np.abs(rel)):.2e}, mean {rel.mean():+.2e}",
        f"{bad} plane px off by ≥1e-3 (acne/leak)" if bad else "no acne",
        max_rel=float(np.max(np.abs(rel))), mean_rel=float(rel.mean()), bad_px=bad, plane_px=int(plane.sum()),
        nonfinite=nonfinite(rgb))


def phong_specular_factor(cos_i, n, steps=2048):
    """penumbra's Phong::specular_albedo_factor (src/bsdf/phong.rs), vectorised
    over cos_i, float64."""
    cos_r = np.asarray(cos_i, np.float64)[..., None]
    sin_r = np.sqrt(np.maximum(1 - cos_r ** 2, 0))
    u = (np.arange(steps) + 0.5) / steps
    lu = np.log(u)
    cos_a = np.exp(lu / (n + 1))
    sin_a = np.sqrt(np.maximum(-np.expm1(2 * lu / (n + 1)), 0))
    c, s = cos_a * cos_r, sin_a * sin_r
    with np.errstate(divide="ignore", invalid="ignore"):
        phi0 = np.arccos(np.clip(-c / s, -1, 1))
        mid = (c * phi0 + s * np.sin(phi0)) / np.pi
    pm = np.where(c >= s, c, np.where(c <= -s, 0.0, mid))
    f = (n + 2) / (n + 1) * pm.mean(-1)
    return np.where(cos_r[..., 0] >= 1, 1.0, f)


def case5_phong():
    kd, ks = 0.3, 0.6
    W = 32
    o, dc = camera_rays((0, 0, 4), (0, 0, 0), (0, 1, 0), 30, W, W, CORNERS)
    covered = hit_sphere(o, dc, (0, 0, 0), 1.0)[1].all(axis=0)
    sub = 8
    offs = [((i + 0.5) / sub, (j + 0.5) / sub) for j in range(sub) for i in range(sub)]
    _, ds = camera_rays((0, 0, 4), (0, 0, 0), (0, 1, 0), 30, W, W, offs)
    p, ok = hit_sphere(o, ds, (0, 0, 0), 1.0)
    cos_i = np.clip(-(p * ds).sum(-1), 0, 1)  # unit sphere at the origin: normal = p
    for exponent in ["0", "1000", "1e6", "1e9"]:
        n = float(exponent)
        xml = f"""<scene version="3.0.0">
            <integrator type="path"></integrator>
            <sensor type="perspective"><float name="fov" value="30"/>
                <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film></sensor>
            <emitter type="constant"/>
            <shape type="sphere"><bsdf type="phong"><float name="exponent" value="{exponent}"/>
                <float name="diffuse_reflectance" value="{kd}"/><float name="specular_reflectance" value="{ks}"/></bsdf></shape>
            </scene>"""
        try:
            rgb, var = render_xml(xml, 64, 4, moment=True, name="phong")
        except Exception as ex:  # the Python plugin failing is a result too
            row(f"5 Phong furnace n = {exponent}", "albedo", "FAILED", str(ex)[:120])
            continue
        alb = np.where(ok, kd + ks * phong_specular_factor(np.where(ok, cos_i, 1.0), n), np.nan)
        with warnings.catch_warnings():  # pixels with no sphere hit: NaN, unused
            warnings.simplefilter("ignore", RuntimeWarning)
            alb_px = np.nanmean(alb, axis=0)
        g, gv = rgb[..., 1][covered], var[..., 1][covered]
        mean, exp_mean = g.mean(), alb_px[covered].mean()
        se = math.sqrt((gv / 64).sum()) / g.size
        z = (mean - exp_mean) / se if se > 0 else float("inf")
        bad = nonfinite(rgb)
        worst = rgb[..., 1][covered].max()
        over = int(np.count_nonzero(g > 0.9 + 1e-3 * 0.9 + 5 * np.sqrt(gv / 64)))
        rel = mean / exp_mean - 1
        note = f"z = {z:+.1f}, {bad} NaN/Inf, max px {worst:.3f}, {over} px > kd+ks + 5 SE"
        if abs(z) > 5 and abs(rel) > 2e-3:
            note += " BIASED"
        row(f"5 Phong furnace n = {exponent}", f"mean albedo {exp_mean:.5f} over {covered.sum()} px (Rust: 5 SE + 2e-3)",
            f"mean {mean:.5f} ± {se:.1e} ({rel:+.2e})", note,
            mean=mean, se=se, expected_mean=exp_mean, z=z, nonfinite=bad, max_px=float(worst))


def case6_high_albedo():
    for rho in [0.99, 0.999]:
        for rr in [1, 10]:
            expected = 1 / (1 - rho)
            for res, tag in [(8, "Rust size 8² px"), (64, "64² px")]:
                rgb, var = render_xml(white_sphere(1.0, (0, 0, 0), rho, -1, rr, res, 32), 32, 6, moment=True, name="enc")
                mean, se = image_mean_se(rgb, var, 32)
                rel = mean / expected - 1
                z = (mean - expected) / se
                px_max = rgb[..., 0].max()
                alpha = math.log(1 / 0.95) / math.log(rho / 0.95)
                row(f"6 enclosure ρ {rho}, rr_depth {rr} ({tag}, 32 spp)", f"{expected:g} (Rust: within 5 SE, SE < 10%)",
                    f"mean {mean:.2f} ± {se:.2f} ({rel:+.1%})",
                    f"z = {z:+.1f}; max pixel {px_max:.0f}; SE/mean {se / mean:.1%}; "
                    f"q = 0.95 cap: tail index {alpha:.2f}, variance infinite",
                    mean=mean, se=se, rel=rel, z=z, max_px=float(px_max), nonfinite=nonfinite(rgb))


def case7_tiny_lights():
    rho, intensity, height = 0.5, 2.0, 1.0
    W, SPP = 16, 64
    o, dc = camera_rays((0, 0, 3), (0, 0, 0), (0, 1, 0), 40, W, W, CORNERS + [(0.5, 0.5)])
    for radius in [0.1, 1e-3, 1e-6]:
        radiance = F32(intensity) / (F32(math.pi) * F32(radius) * F32(radius))
        c = (0.0, 0.0, height)
        sphere_hit = hit_sphere(o, dc, c, radius)[1]
        plane_ok = hit_plane_z0(o, dc, 10.0)[1]
        use = (~sphere_hit & plane_ok).all(axis=0)
        xml = f"""<scene version="3.0.0">
            <integrator type="aov"><string name="aovs" value="pos:position"/>
            <integrator type="path"><integer name="max_depth" value="2"/></integrator></integrator>
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film></sensor>
            <shape type="sphere"><point name="center" value="0, 0, {height}"/><float name="radius" value="{e32(radius)}"/>
                <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="{e32(radiance)}"/></emitter></shape>
            <shape type="rectangle"><transform name="to_world"><scale value="10"/></transform>
                <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf></shape>
            </scene>"""
        path = os.path.join(TMP, "tiny.xml")
        with open(path, "w") as f:
            f.write(xml)
        scene, _ = mr.load_scene(path)
        vals, exps = [], []
        for k in range(SPP):  # 64 x 1 spp: each pixel's single sample and its hit point
            a, _, _ = mr.render_loaded(scene, 1, 7 * 1000 + k)
            a = a.astype(np.float64)
            vals.append(a[..., 0])
            pos = a[..., -3:]
            dd = np.asarray(c) - pos
            d2 = (dd * dd).sum(-1)
            exps.append(rho * intensity * (dd[..., 2] / np.sqrt(d2)) / (math.pi * d2))
        vals, exps = np.array(vals), np.array(exps)
        value = vals.mean(0)
        exact = exps.mean(0)
        bad = nonfinite(vals)
        signed = (value / exact - 1)[use]
        rel = np.abs(signed)
        # pixel-footprint average, 32x32 supersampled
        sub = 32
        offs = [((i + 0.5) / sub, (j + 0.5) / sub) for j in range(sub) for i in range(sub)]
        _, ds = camera_rays((0, 0, 3), (0, 0, 0), (0, 1, 0), 40, W, W, offs)
        p, _ = hit_plane_z0(o, ds, 10.0)
        dd = np.asarray(c) - p
        d2 = (dd * dd).sum(-1)
        foot = (rho * intensity * (dd[..., 2] / np.sqrt(d2)) / (math.pi * d2)).mean(0)
        relf = np.abs(value / foot - 1)[use]
        bound = max(3e-2 * radius / 0.1, 1e-5)
        note = f"{bad} NaN/Inf samples; vs footprint avg: max {np.nanmax(relf):.1e}"
        if not np.all(np.isfinite(rel)) or np.nanmax(rel) >= bound:
            note += f"; exceeds Rust bound {bound:.0e}"
        if np.nanmean(value[use]) == 0:
            note += "; plane BLACK"
        row(f"7 sphere light r = {e64(radius)} (L = {e32(radiance)})",
            f"ρI cosθ/(πd²) at the samples, {use.sum()} px (Rust bound {bound:.0e})",
            f"max {np.nanmax(rel):.2e}, mean {np.nanmean(signed):+.1e}", note,
            max_rel=float(np.nanmax(rel)), max_rel_footprint=float(np.nanmax(relf)), nonfinite=bad)
    for z in ["0", "1e-7"]:
        # no integrator in the Rust XML: penumbra defaults to path, Mitsuba's
        # load_string leaves none, so say it
        xml = f"""<scene version="3.0.0">
            <integrator type="path"></integrator>
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film></sensor>
            <emitter type="point"><point name="position" value="0.01, 0.02, {z}"/><float name="intensity" value="5"/></emitter>
            <shape type="rectangle"><bsdf type="diffuse"/></shape>
            </scene>"""
        rgb, _ = render_xml(xml, 16, 8, name="point")
        bad = nonfinite(rgb)
        fin = rgb[np.isfinite(rgb)]
        row(f"7 point light at z = {z} on a plane", "finite image (Rust: no NaN/Inf)",
            f"{bad} NaN/Inf channels", ("light in the plane: black is exact; " if z == "0" else "") + f"max finite px {fin.max() if fin.size else float('nan'):.3g}, "
            f"mean {fin.mean() if fin.size else float('nan'):.3g}", nonfinite=bad)


def case9_linearity():
    path = os.path.join(PROJECT, "scenes", "cornell-box.xml")
    scene, _ = mr.load_scene(path, params={"res": 32, "spp": 8})
    params = mi.traverse(scene)
    keys = [k for k in params.keys() if k.endswith("emitter.radiance.value")]
    orig = {k: mi.Color3f(params[k]) for k in keys}
    ref, _, _ = mr.render_loaded(scene, 8, 9)
    again, _, _ = mr.render_loaded(scene, 8, 9)
    ref, again = ref.astype(np.float64), again.astype(np.float64)
    pos = ref > 0
    rep = np.max(np.abs(again - ref)[pos] / ref[pos])
    row("9 emitters ×1 (same seed twice)", "identical", f"max rel {rep:.1e}", "run-to-run determinism", max_rel=rep)
    for k in [1e20, 1e-20]:
        for key in keys:
            params[key] = orig[key] * float(F32(k))
        params.update()
        a, _, _ = mr.render_loaded(scene, 8, 9)
        a = a.astype(np.float64)
        expected = ref * float(F32(k))
        dev = np.abs(a - expected)[pos] / expected[pos]
        zero_bad = int(np.count_nonzero(a[~pos] != 0))
        bad = nonfinite(a)
        row(f"9 emitters ×{e64(k)} (Cornell 32², 8 spp)", "image × k (Rust: within 1e-5 per channel)",
            f"max rel {dev.max():.1e}", f"{bad} NaN/Inf, {zero_bad} px nonzero where ref is 0",
            max_rel=float(dev.max()), nonfinite=bad)
    for key in keys:
        params[key] = orig[key]
    params.update()


def case10_inside_cube():
    xml = """<scene version="3.0.0">
        <integrator type="path"></integrator>
        <sensor type="perspective"><float name="fov" value="90"/>
            <transform name="to_world"><lookat origin="0.2, 0.1, 0.3" target="1, 0, 0" up="0, 0, 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/><rfilter type="box"/></film></sensor>
        <shape type="cube"><boolean name="flip_normals" value="true"/><bsdf type="diffuse"/>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
    </scene>"""
    rgb, _ = render_xml(xml, 4, 0, name="cube")
    low = int(np.count_nonzero(rgb[..., 0] < 1 - 1e-6))
    row("10 camera inside an emitting cube (render part only)", "every pixel ≥ 1",
        f"{low} px < 1, min {rgb[..., 0].min():.4f}", "ray-level checks not expressible", low_px=low,
        nonfinite=nonfinite(rgb))


SKIPPED = [
    ("8 degenerate geometry", "skipped: the test asserts penumbra's warning text (counted degenerate triangles, zero normals)"),
    ("10 axis-aligned/parallel rays", "ray-level checks on penumbra's own intersector; only the inside-cube render is run"),
    ("11 sample index ≥ 2³², 1e38 samples", "skipped: penumbra film/sampler internals (PixelStats), no scene to render"),
    ("3 vertex/edge ray aiming", "skipped: ray-level check; the enclosure render is run"),
]


NOTES = """What the bad rows mean (mechanisms checked against Mitsuba's source):

* **Scale and distance (cases 1, 2).** Mitsuba offsets every spawned ray by
  RayEpsilon·(1 + max|p|) ≈ 8.9e-5·(1 + max|p|) along the normal
  (`Interaction::offset_p`), an absolute length. When it exceeds the
  geometry (a sphere of radius 1e-6; far from the origin the offset is
  ≈ 0.9 at max|p| = 1e4, 2.7 at 3e4, 89 at 1e6), continuation rays start outside the enclosure: the white
  sphere keeps only its emission (≈ 1 instead of 5.70, −78 … −82 %), the
  Cornell box loses 27 % (scale 1e-6), 9 % (1e4 away) and 64 % (1e6 away) and
  shows black pixels. Scales ≥ 1 keep the offset relative to the scene
  (1e3: −7e-5; 1e6: +1.2 % mean, 5 % max, cause not investigated). The scale-1 white sphere row is Mitsuba's known per-sample
  quirk (compare/README.md), not a stiffness effect.
* **Tiny sphere lights (case 7).** The cone pdf is 1/(2π(1 − cos θmax)) with
  cos θmax = sqrt(1 − sin²θmax) in float32. At r = 1e-3 (sin²θmax ≈ 1e-6)
  1 − cos θmax is a few float32 ulps, so each pixel is off by up to 14 %
  (+5 % on average); at r = 1e-6 it rounds to 0, the pdf is infinite and the
  plane is black (no NaN, just zero). Mitsuba's sampling has a Taylor branch
  for small cones, its pdf does not.
* **High albedo (case 6).** Mitsuba's roulette survival is
  min(max throughput, 0.95), so beyond the first bounces every path survives
  with 0.95 and its throughput grows by ρ/0.95 per bounce: the estimator's
  variance is infinite for ρ > √0.95 ≈ 0.975 (tail index
  ln(1/0.95)/ln(ρ/0.95): 1.24 at ρ = 0.99, 1.02 at 0.999, where even the mean
  barely exists). Typical renders read low (−10 % at 0.99, −78 % at 0.999 on
  131k paths) with rare huge pixels, and the sample standard error is
  meaningless (z = −30 at 0.999).
* Cases 3, 4, 5, 9, 10 and the point lights: Mitsuba passes what the Rust test
  asserts (Phong uses compare/phong.py; expected = penumbra's directional
  albedo formula averaged over 8×8 sub-pixel hit points, the Rust test uses
  the pixel centre).

Scene differences from the Rust XML: a box `rfilter` on every film (penumbra
always filters with a box, Mitsuba defaults to gaussian), `<integrator
type="path">` added to the point-light scene (Mitsuba's `load_string`
leaves none), pixel selections (plane/covered pixels) from an analytic
float64 camera with Mitsuba's conventions, and case 7's expectation from
64 renders at 1 spp with a position AOV (each sample's exact hit point, like
the Rust test's replayed sampler).

""".replace("\n  ", " ")


def write(out_dir, variant, elapsed):
    os.makedirs(out_dir, exist_ok=True)
    keys = ["case", "expected", "measured", "note"]
    extra = sorted({k for r in ROWS for k in r} - set(keys))
    with open(os.path.join(out_dir, "stiff.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys + extra)
        w.writeheader()
        for r in ROWS:
            w.writerow(r)
        for c, n in SKIPPED:
            w.writerow({"case": c, "note": n})
    with open(os.path.join(out_dir, "stiff.md"), "w") as f:
        f.write("# Mitsuba 3.9.1 on penumbra's stiff cases (tests/stiff.rs)\n\n")
        f.write(f"Generated by `compare/stiff.py` (variant `{variant}`, Mitsuba {mi.__version__}, "
                f"{elapsed:.0f} s{', DRJIT_LIBLLVM_PATH=' + os.environ['DRJIT_LIBLLVM_PATH'] if variant.startswith('llvm') else ''}). Scenes are ports of the Rust generators; films use a box filter "
                "like penumbra. Relative errors are pixel mean / expected − 1 (red channel unless "
                "noted; green for Phong). SE = standard error from per-pixel second moments.\n\n")
        f.write(NOTES)
        f.write("| case | expected | Mitsuba 3.9.1 measured error | note |\n|---|---|---|---|\n")
        for r in ROWS:
            f.write(f"| {r['case']} | {r['expected']} | {r['measured']} | {r['note']} |\n")
        for c, n in SKIPPED:
            f.write(f"| {c} | - | not run | {n} |\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variant", default=None)
    ap.add_argument("--out-dir", default=os.path.join(HERE, "results"))
    ap.add_argument("--only", default=None, help="comma-separated case numbers, e.g. 1,7")
    a = ap.parse_args()
    variant = mr.setup_variant(a.variant)
    print(f"variant {variant}, temp {TMP}", flush=True)
    t0 = time.perf_counter()
    cases = {"1": case1_white_sphere, "2": case2_cornell, "3": case3_icosphere, "4": case4_grazing,
             "5": case5_phong, "6": case6_high_albedo, "7": case7_tiny_lights, "9": case9_linearity,
             "10": case10_inside_cube}
    for k, fn in cases.items():
        if a.only and k not in a.only.split(","):
            continue
        t = time.perf_counter()
        print(f"case {k}", flush=True)
        fn()
        print(f"  ({time.perf_counter() - t:.1f} s)", flush=True)
    elapsed = time.perf_counter() - t0
    if a.only:
        print("--only: results not written")
        return
    write(a.out_dir, variant, elapsed)
    print(f"wrote {a.out_dir}/stiff.md and stiff.csv ({elapsed:.0f} s)")


if __name__ == "__main__":
    main()
