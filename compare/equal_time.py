#!/usr/bin/env python3
"""Equal-time comparison of penumbra against Mitsuba 3.9.1 on one scene.

    python3 compare/equal_time.py SCENE.xml [--reference reference/NAME.exr]
        [--spps 4,16,64,256] [--penumbra-samplers independent,ldsampler]
        [--mitsuba-samplers independent,multijitter,ldsampler]
        [--variant llvm_ad_rgb|scalar_rgb] [--out-dir compare/results/NAME]
        [-D k=v ...] [--repeat R] [--seed S] [--renders-dir /tmp/...]

For each spp it renders the scene once (or R times) with penumbra for each
of its samplers (`penumbra render --sampler S`, overriding the scene's
sampler) and with Mitsuba for each of its samplers, interleaved (the
penumbra samplers, then the Mitsuba samplers; the order is reversed on odd
repeats). Each (renderer, sampler) pair is a separate series ("penumbra
independent", "penumbra ldsampler", "mitsuba multijitter", ...) in the CSV
(column `series`), the fits, the plot and the ratios (each penumbra series
against each Mitsuba series). penumbra's samplers: `independent` (uniform
random numbers per sample) and `ldsampler` (padded Owen-scrambled
(0,2)-sequences, like Mitsuba's ldsampler). It computes relMSE (eps = 0.01),
MSE and SMAPE (compare/metrics.py) against the reference (default
reference/<scene stem>.exr). Writes OUT_DIR/results.csv, OUT_DIR/fit.json and
OUT_DIR/convergence.png, and prints the efficiency ratios.

What is timed (time.perf_counter around the call, in this process):
  penumbra  seconds_total = the whole `penumbra render` process, started with
            subprocess.run: process start, XML parse, mesh load, BVH build,
            render, EXR + PNG-preview write, exit (of a copy of the binary
            made at the start, so that a rebuild by someone else during the
            comparison does not change it half-way). seconds_load, seconds_bvh,
            seconds_render are parsed from its summary line `time load X s |
            BVH Y s | render Z s | total T s`; the spp it really used from
            its `resolution ... N spp` line. The same for every sampler.
  Mitsuba   seconds_total = mitsuba_run.render() + writing the EXR
            (mitsuba_run.write_exr, to the renders dir): XML read, sampler
            substitution, mi.load_string (parse, mesh load, Embree BVH build),
            the first mi.render (tracing, JIT codegen + LLVM compile or Dr.Jit
            kernel-cache lookup, execution), conversion to numpy, EXR write.
            seconds_render = mi.render only (incl. JIT; `render_s`),
            seconds_load = mi.load_string, jit_s / kernels_compiled from
            Dr.Jit's kernel history.
            NOT included: Python start-up, `import mitsuba`, mi.set_variant
            and the LLVM back-end initialisation (a tiny warm-up render of a
            built-in scene before the first timed run): a long-running
            Mitsuba user pays those once per session, not per render.
Both renderers use all cores (2 here) and write an EXR. Each run also logs
the 1-minute load average before and after, and the CPU time used by OTHER
processes during the run (/proc/stat busy time minus our own CPU time), as a
measure of how noisy its timing is. With --repeat R each configuration is run
R times (same seed, so the same image) and the minimum time is kept; the
repeats are the outer loop (all spps and configurations, then again), so a
burst of other work on the machine disturbs at most one repeat of a point.
Points whose fastest run was still disturbed (other processes used more than
--disturbed = 25% of all CPUs during it) are re-run up to --retries = 2
more times, after --retry-wait = 30 s.

Seeds: spp index i uses seed S + i (default S = 1000) for every series, so
the points of a curve are independent, and none equals a reference seed
(reference batches use Mitsuba seeds 0..31).

Efficiency = 1/(relMSE * seconds). Unbiased MC has relMSE ~ c/t, so each
configuration is summarised by c (smaller is better) in three ways:
  whole     c = geomean(relMSE * seconds_total) over the points whose time is
            not dominated by fixed overhead (t0 < t/2, t0 from the fit below;
            at least the 2 highest-spp points are always kept);
  render    c = geomean(relMSE * seconds_render) over all points;
  asymptotic  seconds_total = t0 + a*spp (least squares, t0 >= 0) and
            relMSE = b/spp (b = geomean(relMSE*spp)): c = a*b, the
            whole-process efficiency once t >> t0 (fixed overhead removed).
The efficiency ratio of a penumbra series over a Mitsuba series is
c_mitsuba / c_penumbra (> 1: penumbra reaches the same error in less time);
fit.json's ratios_penumbra_over[penumbra series][Mitsuba series].
Bias check: the slope of log relMSE against log spp (-1 if unbiased and the
reference noise is negligible), and relMSE compared with the reference's own
noise floor mean(var_ref/spp_ref/(ref^2+eps)) and with the relMSE expected
of Mitsuba's estimator at that spp, mean(var_ref/spp/(ref^2+eps)) + floor
(var_ref = reference/NAME.var.exr, the per-sample variance).
"""
import argparse
import csv
import json
import math
import os
import re
import resource
import shlex
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import numpy as np  # noqa: E402
import mitsuba_run as mr  # noqa: E402  (sets DRJIT_LIBLLVM_PATH, registers phong)
import metrics  # noqa: E402

PENUMBRA = os.path.join(REPO, "target", "release", "penumbra")
EPS = 0.01
CSV_FIELDS = [
    "renderer", "sampler", "spp", "seconds_total", "seconds_render", "rel_mse", "mse", "smape",
    "efficiency", "efficiency_render", "seed", "variant", "seconds_load", "seconds_bvh", "jit_s",
    "kernels_compiled", "seconds_total_repeats", "rel_mse_expected_mitsuba_estimator",
    "loadavg_before", "loadavg_after", "others_cpu_frac", "others_cpu_frac_repeats", "series",
]
PENUMBRA_SAMPLERS = ("independent", "ldsampler")
MITSUBA_SAMPLERS = ("independent", "multijitter", "ldsampler")
_SPP_RE = re.compile(r"^resolution\s.*?\b(\d+)\s+spp\b", re.M)
_TIME_RE = re.compile(r"time\s+load\s+([\d.eE+-]+)\s*s\s*\|\s*BVH\s+([\d.eE+-]+)\s*s.*?\|\s*render\s+"
                      r"([\d.eE+-]+)\s*s\s*\|\s*total\s+([\d.eE+-]+)\s*s")


class PenumbraError(RuntimeError):
    pass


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
# the two renderers
# --------------------------------------------------------------------------
_snapshot = {}


def snapshot_penumbra(dest_dir="/tmp/penumbra-equal-time"):
    """Copies target/release/penumbra to dest_dir once per process and uses
    the copy from then on: other engineers rebuild the binary while a
    comparison runs, and every run of a comparison must use the same one."""
    if "exe" not in _snapshot:
        import shutil
        info = penumbra_version()
        os.makedirs(dest_dir, exist_ok=True)
        exe = os.path.join(dest_dir, f"penumbra-{os.getpid()}")
        shutil.copy2(PENUMBRA, exe)
        _snapshot.update(exe=exe, info=info)
        import atexit
        atexit.register(lambda: os.path.exists(exe) and os.remove(exe))
    return _snapshot["exe"]


def penumbra_exe():
    return _snapshot.get("exe", PENUMBRA)


def penumbra_cmd(scene, spp, seed, params, out_exr, threads=None, sampler=None):
    """sampler None: the scene's own sampler (no --sampler flag)."""
    cmd = [penumbra_exe(), "render", os.path.abspath(scene), "-o", out_exr, "--spp", str(int(spp)),
           "--seed", str(int(seed))]
    if sampler:
        cmd += ["--sampler", sampler]
    for k, v in (params or {}).items():
        cmd += ["-D", f"{k}={v}"]
    if threads:
        cmd += ["--threads", str(int(threads))]
    return cmd


def penumbra_version():
    """mtime, size and git HEAD of the penumbra binary and checkout (of the
    snapshot in use, if snapshot_penumbra() was called)."""
    if "info" in _snapshot:
        return dict(_snapshot["info"], snapshot=_snapshot["exe"])
    st = os.stat(PENUMBRA)
    try:
        head = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
    except OSError:
        head = ""
    return {"path": os.path.relpath(PENUMBRA, REPO), "mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(
        st.st_mtime)) + " UTC", "size": st.st_size, "git_head": head}


def run_penumbra(scene, spp, seed, params, out_exr, threads=None, sampler=None):
    """One whole `penumbra render` process. Returns (RGB image, timings)."""
    cmd = penumbra_cmd(scene, spp, seed, params, out_exr, threads, sampler)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise PenumbraError(f"penumbra failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()}")
    m = _TIME_RE.search(p.stdout + p.stderr)
    if m is None:
        raise PenumbraError(f"no `time load ... total` line in penumbra's output:\n{p.stdout}\n{p.stderr}")
    load_s, bvh_s, render_s, total_s = (float(x) for x in m.groups())
    ms = _SPP_RE.search(p.stdout + p.stderr)
    img = mr.read_exr(out_exr)[..., :3]
    return img, {"seconds_total": dt, "seconds_render": render_s, "seconds_load": load_s,
                 "seconds_bvh": bvh_s, "seconds_internal_total": total_s,
                 "spp": int(ms.group(1)) if ms else int(spp),
                 "jit_s": "", "kernels_compiled": "", "command": shlex.join(cmd)}


def run_mitsuba(scene, spp, seed, sampler, variant, params, out_exr):
    """mitsuba_run.render + EXR write, in this process. Returns (image, timings)."""
    t0 = time.perf_counter()
    img, t = mr.render(scene, spp, seed, sampler, variant, params)
    mr.write_exr(out_exr, img)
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
            pts = sorted([r for r in rows if _key(r) == k], key=lambda r: r["spp"])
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


def series_of(r):
    """Series name of a row: "penumbra independent", "mitsuba ldsampler", ...
    Also for CSVs written before the `series` column existed, whose penumbra
    rows have sampler "penumbra": that penumbra always ran with the scene's
    own sampler, `independent` in all our scenes."""
    if r.get("series"):
        return r["series"]
    s = r["sampler"]
    if r["renderer"] == "penumbra" and s in ("penumbra", ""):
        s = "independent"
    return f"{r['renderer']} {s}"


_key = series_of


def is_penumbra(k):
    return k.startswith("penumbra")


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
    ref = mr.read_exr(ref_exr)[..., :3].astype(np.float64)
    base = ref_exr[:-4] if ref_exr.endswith(".exr") else ref_exr
    var = mr.read_exr(base + ".var.exr")[..., :3].astype(np.float64) if os.path.exists(base + ".var.exr") else None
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
        penumbra_samplers=PENUMBRA_SAMPLERS):
    """Runs the comparison. `samplers` are Mitsuba's, `penumbra_samplers`
    penumbra's (`penumbra render --sampler S`). Returns a dict (rows, fits,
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
    # preflight: penumbra must load the scene with each sampler (also warms the page cache for both)
    pre = os.path.join(renders_dir, "preflight.exr")
    failed = {}
    for ps in penumbra_samplers:
        try:
            run_penumbra(scene, 1, seed, p, pre, threads, ps)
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
        f"penumbra samplers {penumbra_samplers}, Mitsuba samplers {list(samplers)}")

    configs = [("penumbra", s) for s in penumbra_samplers] + [("mitsuba", s) for s in samplers]
    order = {c: j for j, c in enumerate(configs)}
    best = {}  # (spp index, renderer, sampler) -> kept run

    def one(i, spp, renderer, sampler, tag=""):
        s = seed + i
        out_exr = os.path.join(renders_dir, f"{renderer}-{sampler}-{spp}.exr")
        with LoadProbe() as lp:
            if renderer == "penumbra":
                img, t = run_penumbra(scene, spp, s, p, out_exr, threads, sampler)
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
        log(f"[{name}] spp {n:5d} {_key(row):24s} total {row['seconds_total']:8.3f} s  render "
            f"{row['seconds_render']:8.3f} s  relMSE {row['rel_mse']:.4e}  SMAPE {row['smape']:.4f}  "
            f"load {row['loadavg_before']:.2f}->{row['loadavg_after']:.2f}  others {row['others_cpu_frac']:.0%}")

    fits = {}
    for k in dict.fromkeys(_key(r) for r in rows):
        fits[k] = fit_curve([r for r in rows if _key(r) == k])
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
        "penumbra_samplers_failed": failed, "repeat": repeat, "seed": seed,
        "fits": fits, "ratios_penumbra_over": rat,
        "penumbra_binary": penumbra_version(),
        "penumbra_command_examples": {
            ps: penumbra_cmd(scene, spps[-1], seed + len(spps) - 1, p,
                             os.path.join(renders_dir, f"penumbra-{ps}-{spps[-1]}.exr"), threads, ps)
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("scene")
    ap.add_argument("--reference", default=None, help="default: reference/<scene stem>.exr (teapot-museum: teapot-envmap.exr)")
    ap.add_argument("--spps", default="4,16,64,256")
    ap.add_argument("--penumbra-samplers", default=",".join(PENUMBRA_SAMPLERS),
                    help="penumbra `render --sampler` values, each a series (default %(default)s)")
    ap.add_argument("--mitsuba-samplers", default=",".join(MITSUBA_SAMPLERS),
                    help="Mitsuba samplers, each a series (default %(default)s)")
    ap.add_argument("--variant", default=None, help="default: llvm_ad_rgb if libLLVM 19 loads, else scalar_rgb")
    ap.add_argument("--out-dir", default=None, help="default: compare/results/<scene stem>")
    ap.add_argument("--renders-dir", default=None, help="where the EXRs go (default /tmp/penumbra-equal-time/NAME)")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--repeat", type=int, default=1, help="runs per configuration; the minimum time is kept")
    ap.add_argument("--seed", type=int, default=1000, help="spp index i uses seed+i")
    ap.add_argument("--threads", type=int, default=None, help="penumbra --threads (default: all cores)")
    ap.add_argument("--retries", type=int, default=2,
                    help="re-run points whose fastest run was disturbed (see --disturbed) up to N more times")
    ap.add_argument("--disturbed", type=float, default=0.25,
                    help="a run is disturbed if other processes used more than this share of all CPUs")
    ap.add_argument("--retry-wait", type=float, default=30.0, help="seconds to wait before each retry round")
    ap.add_argument("-v", "--verbose", action="store_true", help="log every single run")
    a = ap.parse_args(argv)
    if not os.path.exists(PENUMBRA):
        raise SystemExit(f"{PENUMBRA} missing: run `cargo build --release` first")
    res = run(a.scene, a.reference, parse_spps(a.spps), [s for s in a.mitsuba_samplers.split(",") if s],
              a.variant, a.out_dir, mr.parse_defines(a.defines), a.repeat, a.seed, a.renders_dir, a.threads,
              print, a.retries, a.disturbed, a.retry_wait, a.verbose,
              [s for s in a.penumbra_samplers.split(",") if s])
    return 0 if res is not None else 2


if __name__ == "__main__":
    sys.exit(main())
