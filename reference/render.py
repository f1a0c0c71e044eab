#!/usr/bin/env python3
"""Renders the Mitsuba 3 reference images that penumbra is tested against.

    python3 -m reference.render SCENE.xml [--spp N] [--seed S] [--variant V]
                                [-D name=value ...] [--out NAME] [--batch-spp B]
    python3 -m reference.render --all          # the default list, default spp
    python3 -m reference.render --table        # README table from the .json files

(from the checkout's root; the JSONs of references rendered before it was a
module record the old command, `python3 reference/render.py ...`).

SCENE may be a path or a scene name from ../shared/scenes (relative to the
checkout), e.g. `cornell-box`. For each reference NAME (default: the scene
file's stem) it writes, next to this script:

  NAME.exr      per-pixel mean, RGB float32 (PIZ-compressed, lossless)
  NAME.var.exr  per-pixel *sample variance*, RGB float32: the unbiased
                variance of ONE sample's value in that pixel,
                s^2 = (sum L^2 - N mean^2) / (N - 1) over the pixel's N = spp
                samples. The variance of the reference pixel mean is
                s^2 / spp; a test rendered with n spp has variance of its
                pixel mean ~ s^2 / n if its estimator is Mitsuba's.
  NAME.json     scene, Mitsuba version, variant, spp, seeds, resolution,
                command, timings, and checks.

How the variance is obtained: the scene's integrator is wrapped in the
`rgb_moment` integrator from compare/mitsuba_run.py, which adds AOVs L.r^2,
L.g^2, L.b^2 of the same samples (box filter: each sample lands in one pixel
with weight 1), so the film gives mean(L) and mean(L^2) per pixel exactly.
(Mitsuba's own `moment` integrator does the same but stores the moments in
XYZ, channel by channel; RGB variances cannot be derived from per-channel XYZ
moments, since they need the XYZ cross moments.) The render is split into
K = spp / batch_spp independent mi.render calls with seeds seed*65536 + k,
k = 0..K-1 (bounded memory); moments are accumulated in float64. As a check,
the variance across the K batch means, times batch_spp, is a second
independent estimate of the same sample variance: the ratio of the two,
summed over the image, is stored as checks.var_ratio_batches (~1, but
dominated by a few firefly pixels), and the median over pixels of the
per-pixel ratio as checks.var_ratio_batches_median (~ median of
chi2(K-1)/(K-1), e.g. 0.96 for K = 16).
"""
import argparse
import json
import os
import shlex
import sys
import time

import mitsuba as mi
import numpy as np

from compare import common
from compare import mitsuba_run as mr

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = str(common.REPO)

# name -> (spp, batch_spp); spp chosen so each render stays well under 10 min
# on 2 cores with llvm_ad_rgb (see README.md for the measured times).
DEFAULTS = {
    "cornell-box": (4096, 256),
    "cornell-lights": (4096, 256),
    "bunny": (16384, 512),
    "veach-mis": (8192, 512),
    "teapot-museum": (8192, 512),
    "furnace": (65536, 4096),
    "white-sphere": (16384, 2048),
    "textured-plane": (4096, 512),
    "light-without-bsdf": (65536, 4096),
}


def scene_path_of(s):
    if os.path.exists(s):
        return os.path.abspath(s)
    p = os.path.join(common.SHARED_SCENES, s if s.endswith(".xml") else s + ".xml")
    if os.path.exists(p):
        return p
    raise SystemExit(f"scene not found: {s}")


def scene_defaults(path):
    """<default name=... value=...> entries of the scene file."""
    import re
    with open(path) as f:
        txt = f.read()
    return dict(re.findall(r'<default\s+name="([^"]+)"\s+value="([^"]*)"', txt))


def analytic_checks(name, mean, var, spp, params):
    """Furnace and white-sphere have known answers (see the scene headers)."""
    out = {}
    if name.startswith("furnace"):
        h, w = mean.shape[:2]
        albedo = float(params.get("albedo", 0.8))
        # camera at z=4 looking at the origin, fov 40 deg along x, unit sphere
        fov = np.radians(40.0)
        tx = np.tan(fov / 2)
        xs = ((np.arange(w) + 0.5) / w * 2 - 1) * tx
        ys = ((np.arange(h) + 0.5) / h * 2 - 1) * tx * h / w
        X, Y = np.meshgrid(xs, ys)
        ang = np.arctan(np.sqrt(X * X + Y * Y))
        r_ang = np.arcsin(1 / 4.0)
        px = fov / w
        inside = ang < r_ang - 1.5 * px
        outside = ang > r_ang + 1.5 * px
        m_in = mean[inside].mean()
        m_out = mean[outside].mean()
        se_in = np.sqrt(var[inside].mean() / (spp * inside.sum()))
        out["furnace"] = {
            "sphere_pixels": int(inside.sum()), "sphere_mean": float(m_in), "expected": albedo,
            "sphere_rel_err": float(m_in / albedo - 1), "sphere_rel_se": float(se_in / albedo),
            "sphere_mean_rgb": [float(v) for v in mean[inside].mean(axis=0)],
            "background_pixels": int(outside.sum()), "background_mean": float(m_out),
            "background_rel_err": float(m_out - 1.0),
            "background_max_abs_err": float(np.abs(mean[outside] - 1).max()),
        }
    if name.startswith("white-sphere"):
        rho = float(params.get("rho", 0.5))
        D = int(params.get("max_depth", 16))
        expect = 1 / (1 - rho) if D < 0 else (1 - rho ** D) / (1 - rho)
        m = mean.mean()
        se = np.sqrt(var.mean() / (spp * mean[..., 0].size))
        out["white_sphere"] = {
            "expected": expect, "mean": float(m), "rel_err": float(m / expect - 1),
            "rel_se_of_mean": float(se / expect),
            "pixel_rel_err_min": float(mean.min() / expect - 1),
            "pixel_rel_err_max": float(mean.max() / expect - 1),
            "pixel_sample_std_mean": float(np.sqrt(var).mean()),
            "pixel_sample_rel_std_mean": float(np.sqrt(var).mean() / expect),
        }
    return out


def render_reference(scene, spp=None, seed=0, variant=None, defines=None, out=None,
                     batch_spp=None, argv=None):
    t_whole = time.perf_counter()
    path = scene_path_of(scene)
    stem = os.path.splitext(os.path.basename(path))[0]
    name = out or stem
    d_spp, d_batch = DEFAULTS.get(stem, (4096, 256))
    spp = int(spp or d_spp)
    batch_spp = int(batch_spp or min(d_batch, spp))
    if spp % batch_spp:
        raise SystemExit(f"spp {spp} must be a multiple of batch_spp {batch_spp}")
    K = spp // batch_spp
    v = mr.setup_variant(variant)
    params = dict(scene_defaults(path))
    params.update(defines or {})
    params["spp"] = str(batch_spp)
    scn, load_s = mr.load_scene(path, sampler=None, params=params, wrap_integrator="rgb_moment")
    film = scn.sensors()[0].film()
    sampler_type = scn.sensors()[0].sampler().class_name() if hasattr(scn.sensors()[0].sampler(), "class_name") else "?"
    chans = None
    s1 = s2 = None
    bm_sum = bm_sq = None  # batch-mean moments, for the cross-check
    render_times = []
    jit = []
    load_before = os.getloadavg()[0]
    cpu0 = time.process_time()
    for k in range(K):
        arr, dt, info = mr.render_loaded(scn, batch_spp, seed * 65536 + k)
        render_times.append(dt)
        jit.append(info)
        if chans is None:
            chans = mr.film_channels(scn)
            ir, ig, ib = chans.index("R"), chans.index("G"), chans.index("B")
            jr, jg, jb = chans.index("m2.R"), chans.index("m2.G"), chans.index("m2.B")
        a = arr.astype(np.float64)
        m1 = a[..., [ir, ig, ib]]
        m2 = a[..., [jr, jg, jb]]
        if s1 is None:
            s1, s2 = np.zeros_like(m1), np.zeros_like(m2)
            bm_sum, bm_sq = np.zeros_like(m1), np.zeros_like(m1)
        s1 += m1
        s2 += m2
        bm_sum += m1
        bm_sq += m1 * m1
        print(f"  {name}: batch {k + 1}/{K} ({batch_spp} spp) {dt:.2f} s", flush=True)
    mean = s1 / K
    m2 = s2 / K
    var = np.maximum(m2 - mean * mean, 0.0) * spp / (spp - 1)
    checks = {}
    # With a filter other than box a sample lands in several pixels with
    # weights, so the film's mean(L^2) is a weighted second moment, not the
    # pixel's: the variance is then the one across the K independent batch
    # means (times batch_spp, so that var / spp is the variance of the mean).
    box_filter = film.rfilter().is_box_filter()
    var_method = "per-sample moments (box filter)" if box_filter else f"across the {K} batch means x batch_spp"
    if not box_filter and K < 16:
        raise SystemExit(f"a {film.rfilter().class_name()} reference needs K >= 16 batches for its variance, got {K}")
    if K > 1:
        var_b = np.maximum(bm_sq / K - (bm_sum / K) ** 2, 0.0) * K / (K - 1) * batch_spp
        checks["var_ratio_batches"] = float(var_b.sum() / max(var.sum(), 1e-300))
        ok = var > 0
        # robust version: median over pixels of the per-pixel ratio; for K
        # batches its expected value is the median of chi2(K-1)/(K-1)
        checks["var_ratio_batches_median"] = float(np.median(var_b[ok] / var[ok])) if ok.any() else None
        if not box_filter:
            checks["var_ratio_batches_to_weighted_moments"] = checks.pop("var_ratio_batches")
            checks.pop("var_ratio_batches_median")
            var = var_b
    checks["nonfinite_pixels"] = int((~np.isfinite(mean)).sum() + (~np.isfinite(var)).sum())
    checks.update(analytic_checks(stem, mean, var, spp, params))
    render_s = float(sum(render_times))
    render_cpu_s = time.process_time() - cpu0
    load_after = os.getloadavg()[0]
    h, w = mean.shape[:2]
    meta = {
        "name": name,
        "scene": os.path.relpath(path, REPO),
        "mitsuba": mi.__version__,
        "variant": v,
        "integrator": str(scn.integrator().inner).replace("\n", " "),
        "sampler": sampler_type,
        "spp": spp,
        "batch_spp": batch_spp,
        "batches": K,
        "seed": seed,
        "mitsuba_seeds": f"{seed}*65536 + k, k = 0..{K - 1}",
        "resolution": [w, h],
        "params": {k_: v_ for k_, v_ in params.items() if k_ != "spp"},
        "command": "python3 -m reference.render " + " ".join(shlex.quote(x) for x in (argv or [])),
        "timings": {
            "load_s": load_s,
            "render_s": render_s,
            "first_batch_s": render_times[0],
            "first_batch_jit_s": jit[0]["jit_s"],
            "first_batch_kernels_compiled": jit[0]["kernels_compiled"],
            "later_batch_mean_s": float(np.mean(render_times[1:])) if K > 1 else None,
            "render_cpu_s": render_cpu_s,
            "loadavg_1min_before_after": [load_before, load_after],
        },
        "var_meaning": "per-pixel unbiased sample variance of one sample (divide by spp for the variance of the mean)",
        "var_method": var_method,
        "rfilter": str(film.rfilter()).replace("\n", " "),
        "checks": checks,
    }
    exr_meta = {"mitsuba_version": mi.__version__, "variant": v, "spp": spp, "seed": seed,
                "scene": meta["scene"]}
    common.write_exr(os.path.join(HERE, name + ".exr"), mean.astype(np.float32), metadata=exr_meta)
    common.write_exr(os.path.join(HERE, name + ".var.exr"), var.astype(np.float32),
                 metadata=dict(exr_meta, content="per-pixel sample variance of one sample"))
    meta["timings"]["total_s"] = time.perf_counter() - t_whole
    meta["files"] = {f: os.path.getsize(os.path.join(HERE, f)) for f in (name + ".exr", name + ".var.exr")}
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(meta, f, indent=1)
    print(f"{name}: {w}x{h} {spp} spp ({K} x {batch_spp}), render {render_s:.1f} s "
          f"(first batch {render_times[0]:.2f} s incl. JIT {jit[0]['jit_s']:.2f} s), "
          f"total {meta['timings']['total_s']:.1f} s, checks {json.dumps(checks)}", flush=True)
    return meta


def table():
    rows = []
    for f in sorted(os.listdir(HERE)):
        if f.endswith(".json"):
            with open(os.path.join(HERE, f)) as fh:
                rows.append(json.load(fh))
    print("| file | scene | Mitsuba | variant | spp (batches) | seed | resolution "
          "| mi.render wall (CPU) | first batch (JIT) | whole run | load avg | size mean + var | command |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in rows:
        t = m["timings"]
        size = sum(m["files"].values()) / 1e6
        cpu = t.get("render_cpu_s")
        cpu = f" ({cpu:.0f} s)" if cpu is not None else ""
        la = t.get("loadavg_1min_before_after")
        la = f"{la[0]:.1f}–{la[1]:.1f}" if la else "n/a"
        print(f"| `{m['name']}.exr` | {m['scene']} | {m['mitsuba']} | {m['variant']} "
              f"| {m['spp']} ({m['batches']}×{m['batch_spp']}) | {m['seed']} "
              f"| {m['resolution'][0]}×{m['resolution'][1]} | {t['render_s']:.1f} s{cpu} "
              f"| {t['first_batch_s']:.2f} s ({t['first_batch_jit_s']:.2f} s) | {t['total_s']:.1f} s "
              f"| {la} | {size:.2f} MB | `{m['command']}` |")


def main():
    ap = argparse.ArgumentParser(description="Render Mitsuba reference images (see module doc).")
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--all", action="store_true", help="render the default list at the default spp")
    ap.add_argument("--table", action="store_true", help="print the README table from the .json files")
    ap.add_argument("--spp", type=int)
    ap.add_argument("--batch-spp", type=int)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variant")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--out")
    a = ap.parse_args()
    if a.table:
        table()
        return
    defines = common.parse_defines(a.defines)
    if a.all:
        for name in DEFAULTS:
            render_reference(name, seed=a.seed, variant=a.variant,
                             argv=[name] + ([f"--seed={a.seed}"] if a.seed else []))
        return
    if not a.scene:
        ap.error("give a SCENE or --all")
    render_reference(a.scene, a.spp, a.seed, a.variant, defines, a.out, a.batch_spp, argv=sys.argv[1:])


if __name__ == "__main__":
    main()
