"""The equal-time comparison of penumbra against Mitsuba 3.9.1 on one scene:
`run()`, its fits, plot and CSV; compare/equal_time.py is its command line
(its docstring says what is run, timed and fitted) and compare/all.py runs it
for every scene.
"""
import csv
import json
import math
import os
import resource
import time

import numpy as np

from compare import common
from compare import metrics
from compare import mitsuba_run as mr  # needs Mitsuba; registers phong
from compare.common import is_penumbra, series_of
from compare.penumbra_run import (PenumbraError, penumbra_cmd, penumbra_version, require_mode, run_penumbra,
                                  snapshot_penumbra)

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = str(common.REPO)
EPS = 0.01
CSV_FIELDS = [
    "renderer", "sampler", "spp", "seconds_total", "seconds_render", "rel_mse", "mse", "smape",
    "efficiency", "efficiency_render", "seed", "variant", "seconds_load", "seconds_bvh", "jit_s",
    "kernels_compiled", "seconds_total_repeats", "rel_mse_expected_mitsuba_estimator",
    "loadavg_before", "loadavg_after", "others_cpu_frac", "others_cpu_frac_repeats", "series",
]
PENUMBRA_SAMPLERS = ("independent", "ldsampler")
MITSUBA_SAMPLERS = ("independent", "multijitter", "ldsampler")


# --------------------------------------------------------------------------
# machine-load bookkeeping
# --------------------------------------------------------------------------
def loadavg1():
    return os.getloadavg()[0]


def _busy_cpu_s():
    """Busy CPU seconds of the whole machine since boot (/proc/stat)."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    idle = v[3] + (v[4] if len(v) > 4 else 0)  # idle + iowait
    return (sum(v[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def _own_cpu_s():
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


class LoadProbe:
    """Load average before/after and other processes' CPU share during a run."""

    def __enter__(self):
        self.la0 = loadavg1()
        self.busy0, self.own0, self.t0 = _busy_cpu_s(), _own_cpu_s(), time.perf_counter()
        return self

    def __exit__(self, *exc):
        wall = time.perf_counter() - self.t0
        others = (_busy_cpu_s() - self.busy0) - (_own_cpu_s() - self.own0)
        self.la1 = loadavg1()
        self.others_cpu_frac = max(0.0, others) / (os.cpu_count() * wall) if wall > 0 else 0.0
        return False


# --------------------------------------------------------------------------
# Mitsuba, timed (penumbra: compare/penumbra_run.py)
# --------------------------------------------------------------------------
def run_mitsuba(scene, spp, seed, sampler, variant, params, out_exr):
    """mitsuba_run.render + EXR write, in this process. Returns (image, timings)."""
    t0 = time.perf_counter()
    img, t = mr.render(scene, spp, seed, sampler, variant, params)
    common.write_exr(out_exr, img)
    dt = time.perf_counter() - t0
    return img, {"seconds_total": dt, "seconds_render": t["render_s"], "seconds_load": t["load_s"],
                 "seconds_bvh": "", "jit_s": t["jit_s"], "kernels_compiled": t["kernels_compiled"],
                 "spp": t["spp"], "variant": t["variant"]}


_warmed = set()


def warm_up_mitsuba(variant):
    """Variant selection + LLVM back-end start-up on a tiny built-in scene, so
    that these one-per-session costs are not charged to the first timed run."""
    v = mr.setup_variant(variant)
    if v in _warmed:
        return v
    import mitsuba as mi
    sc = mi.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8},
                   "sampler": {"type": "independent", "sample_count": 1}},
        "s": {"type": "sphere", "emitter": {"type": "area"}},
        "e": {"type": "constant"},
    })
    np.array(mi.render(sc, spp=1, seed=0))
    _warmed.add(v)
    return v


# --------------------------------------------------------------------------
# fits
# --------------------------------------------------------------------------
def _geomean(xs):
    xs = [x for x in xs if x > 0 and math.isfinite(x)]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def fit_curve(rows):
    """Summary of one configuration's points (rows sorted by spp)."""
    rows = sorted(rows, key=lambda r: r["spp"])
    spp = np.array([r["spp"] for r in rows], float)
    tt = np.array([r["seconds_total"] for r in rows], float)
    tr = np.array([r["seconds_render"] for r in rows], float)
    e = np.array([r["rel_mse"] for r in rows], float)
    out = {"n_points": len(rows), "spp": spp.tolist()}
    # seconds_total = t0 + a*spp, t0 >= 0
    if len(rows) >= 2:
        a, t0 = np.polyfit(spp, tt, 1)
        if t0 < 0:
            t0, a = 0.0, float(np.sum(tt * spp) / np.sum(spp * spp))
    else:
        t0, a = 0.0, float(tt[0] / spp[0])
    a = max(float(a), 1e-12)
    out["t0_s"], out["s_per_spp"] = float(t0), a
    b = _geomean(e * spp)
    out["b_relmse_x_spp"] = b
    out["slope_relmse_vs_spp"] = float(np.polyfit(np.log(spp), np.log(e), 1)[0]) if len(rows) >= 2 else float("nan")
    keep = [i for i in range(len(rows)) if t0 < 0.5 * tt[i]]
    for i in range(len(rows) - 1, max(-1, len(rows) - 3), -1):  # always keep the 2 highest spp
        if i not in keep:
            keep.append(i)
    keep.sort()
    out["whole_points_spp"] = [int(spp[i]) for i in keep]
    out["c_whole"] = _geomean([e[i] * tt[i] for i in keep])
    out["c_render"] = _geomean(e * tr)
    out["c_asymptotic"] = a * b
    return out


def ratios(fit_pb, fit_mi):
    return {k: fit_mi[c] / fit_pb[c] for k, c in
            (("whole", "c_whole"), ("render", "c_render"), ("asymptotic", "c_asymptotic"))}


# --------------------------------------------------------------------------
# plot
# --------------------------------------------------------------------------
def plot(rows, fits, out_png, title, floor=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    keys = sorted(fits, key=lambda k: (not is_penumbra(k), k))
    style = series_styles(keys)
    for ax, col, lab in ((axes[0], "seconds_total", "whole run"), (axes[1], "seconds_render", "render only")):
        allt, alle = [], []
        for k in keys:
            pts = sorted([r for r in rows if series_of(r) == k], key=lambda r: r["spp"])
            t = [r[col] for r in pts]
            e = [r["rel_mse"] for r in pts]
            allt += t
            alle += e
            c, mk, ls, lw = style[k]
            ax.loglog(t, e, marker=mk, ls=ls, color=c, label=k, lw=lw, ms=4.5)
            for r in pts:
                ax.annotate(str(r["spp"]), (r[col], r["rel_mse"]), fontsize=6, color=c,
                            xytext=(3, 3), textcoords="offset points")
        # slope -1 guide through the geometric centre of all points
        if allt:
            tc, ec = _geomean(allt), _geomean(alle)
            tg = np.array([min(allt) / 1.5, max(allt) * 1.5])
            ax.loglog(tg, ec * tc / tg, "k:", lw=0.9, label="slope −1")
        if floor is not None and floor > 0:
            ax.axhline(floor, color="gray", ls="-.", lw=0.8, label="reference noise floor")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(f"seconds ({lab})")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"{title}: {lab}", fontsize=10)
    axes[0].set_ylabel("relMSE (ε = 0.01)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)


_MARKERS = {"independent": "o", "ldsampler": "s", "multijitter": "^", "stratified": "D", "orthogonal": "v"}


def series_styles(keys):
    """(colour, marker, line style, width) per series: penumbra in warm
    colours, solid and thicker; Mitsuba in cool colours, dashed; the marker
    says the sampler."""
    warm, cool = iter(["C3", "C1", "C6", "C5", "C8"]), iter(["C0", "C2", "C4", "C9", "C7"])
    out = {}
    for k in keys:
        smp = k.split(" ", 1)[-1]
        if is_penumbra(k):
            out[k] = (next(warm, "C3"), _MARKERS.get(smp, "P"), "-", 2.0)
        else:
            out[k] = (next(cool, "C0"), _MARKERS.get(smp, "X"), "--", 1.2)
    return out


# --------------------------------------------------------------------------
# main driver
# --------------------------------------------------------------------------
# Scenes whose reference is not named after them (no committed file may end
# in museum.exr, the name of the public envmap asset).
REFERENCE_NAMES = {"teapot-museum": "teapot-envmap"}


def default_reference(scene):
    stem = os.path.splitext(os.path.basename(scene))[0]
    return os.path.join(REPO, "reference", REFERENCE_NAMES.get(stem, stem) + ".exr")


def reference_info(ref_exr):
    """(mean image, per-sample variance image or None, reference spp or None, params)."""
    ref = common.read_exr(ref_exr)[..., :3].astype(np.float64)
    base = ref_exr[:-4] if ref_exr.endswith(".exr") else ref_exr
    var = common.read_exr(base + ".var.exr")[..., :3].astype(np.float64) if os.path.exists(base + ".var.exr") else None
    spp, params = None, {}
    if os.path.exists(base + ".json"):
        with open(base + ".json") as f:
            j = json.load(f)
        spp, params = j.get("spp"), j.get("params", {})
    return ref, var, spp, params


def _fmt(x, nd=4):
    return "" if x is None or x == "" else (f"{x:.{nd}g}" if isinstance(x, float) else str(x))


def run(scene, reference=None, spps=(4, 16, 64, 256), samplers=MITSUBA_SAMPLERS,
        variant=None, out_dir=None, params=None, repeat=1, seed=1000, renders_dir=None, threads=None,
        log=print, retries=2, disturbed=0.25, retry_wait=30.0, verbose=False,
        penumbra_samplers=PENUMBRA_SAMPLERS, penumbra_mode=None):
    """Runs the comparison. `samplers` are Mitsuba's, `penumbra_samplers`
    penumbra's (`penumbra render --sampler S`); `penumbra_mode` is
    `penumbra render --mode` (None: no flag; a binary without the option
    stops the run with a message). Returns a dict (rows, fits,
    ratios, ...) or None if penumbra cannot render the scene with any of its
    samplers (the reason is in the log; a sampler that fails while another
    works is dropped with a message, listed in penumbra_samplers_failed)."""
    penumbra_samplers = list(dict.fromkeys(s for s in penumbra_samplers if s))
    if not penumbra_samplers:
        raise ValueError("no penumbra sampler given")
    name = os.path.splitext(os.path.basename(scene))[0]
    reference = reference or default_reference(scene)
    out_dir = out_dir or os.path.join(HERE, "results", name)
    renders_dir = renders_dir or os.path.join("/tmp", "penumbra-equal-time", name)
    os.makedirs(renders_dir, exist_ok=True)
    ref, var, ref_spp, ref_params = reference_info(reference)
    p = {k: v for k, v in ref_params.items() if k != "spp"}
    p.update(params or {})
    floor = float(np.mean(var / ref_spp / (ref * ref + EPS))) if var is not None and ref_spp else None
    var_rel = float(np.mean(var / (ref * ref + EPS))) if var is not None else None

    snapshot_penumbra()
    require_mode(penumbra_mode)
    # preflight: penumbra must load the scene with each sampler (also warms the page cache for both)
    pre = os.path.join(renders_dir, "preflight.exr")
    failed = {}
    for ps in penumbra_samplers:
        try:
            run_penumbra(scene, 1, seed, p, pre, threads, ps, penumbra_mode)
        except PenumbraError as e:
            failed[ps] = " ".join(str(e).split())
    if len(failed) == len(penumbra_samplers):
        errs = set(failed.values())
        log(f"[{name}] SKIPPED: penumbra cannot render this scene: " + (
            errs.pop() if len(errs) == 1 else "; ".join(f"--sampler {k}: {e}" for k, e in failed.items())))
        return None
    for ps, e in failed.items():
        log(f"[{name}] penumbra --sampler {ps} DROPPED (cannot render this scene): {e}")
    penumbra_samplers = [ps for ps in penumbra_samplers if ps not in failed]
    v = warm_up_mitsuba(variant)
    mr.load_scene(scene, None, dict(p, spp=1))  # page cache only; not timed
    log(f"[{name}] variant {v}, params {p}, reference {os.path.relpath(reference, REPO)} "
        f"({ref_spp} spp, noise floor relMSE {_fmt(floor)}), spps {list(spps)}, repeat {repeat}, "
        f"penumbra samplers {penumbra_samplers}" + (f" (--mode {penumbra_mode})" if penumbra_mode else "")
        + f", Mitsuba samplers {list(samplers)}")

    configs = [("penumbra", s) for s in penumbra_samplers] + [("mitsuba", s) for s in samplers]
    order = {c: j for j, c in enumerate(configs)}
    best = {}  # (spp index, renderer, sampler) -> kept run

    def one(i, spp, renderer, sampler, tag=""):
        s = seed + i
        out_exr = os.path.join(renders_dir, f"{renderer}-{sampler}-{spp}.exr")
        with LoadProbe() as lp:
            if renderer == "penumbra":
                img, t = run_penumbra(scene, spp, s, p, out_exr, threads, sampler, penumbra_mode)
            else:
                img, t = run_mitsuba(scene, spp, s, sampler, v, p, out_exr)
        key = (i, renderer, sampler)
        if key not in best:
            if img.shape != ref.shape:
                raise RuntimeError(f"{renderer} image {img.shape} vs reference {ref.shape}")
            best[key] = dict(t, renderer=renderer, sampler=sampler, seed=s,
                             rel_mse=metrics.relmse(img, ref, EPS), mse=metrics.mse(img, ref),
                             smape=metrics.smape(img, ref), times=[], loads=[], others=[])
        b = best[key]
        b["times"].append(t["seconds_total"])
        b["loads"].append((lp.la0, lp.la1))
        b["others"].append(lp.others_cpu_frac)
        if t["seconds_total"] <= min(b["times"]):  # keep the fastest repeat's timings
            for k in ("seconds_total", "seconds_render", "seconds_load", "seconds_bvh", "jit_s",
                      "kernels_compiled"):
                b[k] = t[k]
            b["loadavg_before"], b["loadavg_after"] = lp.la0, lp.la1
            b["others_cpu_frac"] = lp.others_cpu_frac
        if verbose:
            log(f"[{name}]   {tag}{renderer} {sampler} {spp} spp: {t['seconds_total']:.3f} s "
                f"(others {lp.others_cpu_frac:.0%})")

    # Repeats are the outer loop, so a configuration's repeats are spread over
    # the whole scene's run time (a burst of other work disturbs at most one).
    for rep in range(max(1, int(repeat))):
        for i, spp in enumerate(spps):
            for renderer, sampler in (configs if rep % 2 == 0 else configs[::-1]):
                one(i, spp, renderer, sampler, f"repeat {rep + 1}: ")
    # Retry the points whose kept (fastest) run was still disturbed.
    for attempt in range(max(0, int(retries))):
        bad = [(k, b) for k, b in best.items() if b["others_cpu_frac"] > disturbed]
        if not bad:
            break
        log(f"[{name}] {len(bad)} point(s) ran while other processes used > {disturbed:.0%} of the CPUs: "
            f"waiting {retry_wait:.0f} s, then retry {attempt + 1}/{retries}")
        time.sleep(retry_wait)
        for (i, renderer, sampler), b in bad:
            one(i, spps[i], renderer, sampler, f"retry {attempt + 1}: ")

    rows = []
    # by the spp really run, then the run order; for equal spp the lower index (kept) first
    for (i, renderer, sampler), b in sorted(best.items(), key=lambda kb: (kb[1]["spp"], order[kb[0][1:]], kb[0][0])):
        spp = spps[i]
        n = b["spp"]
        if any(r["renderer"] == renderer and r["sampler"] == sampler and r["spp"] == n for r in rows):
            log(f"[{name}] {renderer} {sampler}: {spp} spp ran as {n} spp, which is already a point: dropped")
            continue
        row = {
            "renderer": renderer, "sampler": sampler, "series": f"{renderer} {sampler}",
            "spp": n, "seconds_total": b["seconds_total"], "seconds_render": b["seconds_render"],
            "rel_mse": b["rel_mse"], "mse": b["mse"], "smape": b["smape"],
            "efficiency": 1.0 / (b["rel_mse"] * b["seconds_total"]),
            "efficiency_render": 1.0 / (b["rel_mse"] * b["seconds_render"]),
            "seed": b["seed"], "variant": "" if renderer == "penumbra" else v,
            "seconds_load": b["seconds_load"], "seconds_bvh": b["seconds_bvh"], "jit_s": b["jit_s"],
            "kernels_compiled": b["kernels_compiled"],
            "seconds_total_repeats": ";".join(f"{x:.4f}" for x in b["times"]),
            "others_cpu_frac_repeats": ";".join(f"{x:.2f}" for x in b["others"]),
            "rel_mse_expected_mitsuba_estimator": (var_rel / n + floor) if floor is not None else "",
            "loadavg_before": b["loadavg_before"], "loadavg_after": b["loadavg_after"],
            "others_cpu_frac": b["others_cpu_frac"],
        }
        rows.append(row)
        log(f"[{name}] spp {n:5d} {series_of(row):24s} total {row['seconds_total']:8.3f} s  render "
            f"{row['seconds_render']:8.3f} s  relMSE {row['rel_mse']:.4e}  SMAPE {row['smape']:.4f}  "
            f"load {row['loadavg_before']:.2f}->{row['loadavg_after']:.2f}  others {row['others_cpu_frac']:.0%}")

    fits = {}
    for k in dict.fromkeys(series_of(r) for r in rows):
        fits[k] = fit_curve([r for r in rows if series_of(r) == k])
    # rat[penumbra series][Mitsuba series]
    rat = {pk: {mk: ratios(fits[pk], fits[mk]) for mk in fits if not is_penumbra(mk)}
           for pk in fits if is_penumbra(pk)}

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r[k], 6) for k in CSV_FIELDS})
    result = {
        "scene": os.path.relpath(os.path.abspath(scene), REPO), "reference": os.path.relpath(reference, REPO),
        "reference_spp": ref_spp, "reference_noise_floor_relmse": floor, "params": p, "variant": v,
        "spps": list(spps), "samplers": list(samplers), "penumbra_samplers": penumbra_samplers,
        "penumbra_samplers_failed": failed, "penumbra_mode": penumbra_mode, "repeat": repeat, "seed": seed,
        "fits": fits, "ratios_penumbra_over": rat,
        "penumbra_binary": penumbra_version(),
        "penumbra_command_examples": {
            ps: penumbra_cmd(scene, spps[-1], seed + len(spps) - 1, p,
                             os.path.join(renders_dir, f"penumbra-{ps}-{spps[-1]}.exr"), threads, ps,
                             penumbra_mode)
            for ps in penumbra_samplers},
    }
    with open(os.path.join(out_dir, "fit.json"), "w") as f:
        json.dump(result, f, indent=1)
    plot(rows, fits, os.path.join(out_dir, "convergence.png"), name, floor)
    result["rows"] = rows

    log(f"[{name}] fits (c = relMSE*seconds, smaller is better; slope of log relMSE vs log spp):")
    for k, ft in fits.items():
        log(f"[{name}]   {k:24s} c_whole {ft['c_whole']:.4g} (spp {ft['whole_points_spp']})  c_render "
            f"{ft['c_render']:.4g}  t0 {ft['t0_s']:.3f} s  {ft['s_per_spp'] * 1e3:.3f} ms/spp  "
            f"c_asym {ft['c_asymptotic']:.4g}  slope {ft['slope_relmse_vs_spp']:.2f}")
    log(f"[{name}] efficiency ratio penumbra / Mitsuba at equal time (>1: penumbra better):")
    for pk, rk in rat.items():
        for k, r in rk.items():
            log(f"[{name}]   {pk:22s} vs {k:22s} whole run {r['whole']:.2f}x   render only "
                f"{r['render']:.2f}x   asymptotic (overhead removed) {r['asymptotic']:.2f}x")
    log(f"[{name}] wrote {os.path.relpath(out_dir, os.getcwd())}/results.csv, fit.json, convergence.png")
    return result


def parse_spps(s):
    return [int(x) for x in s.split(",") if x.strip()]
