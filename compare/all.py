#!/usr/bin/env python3
"""Equal-time comparison of penumbra against Mitsuba on all test scenes.

    python3 -m compare.all [--quick] [--spps 4,16,64,256] [--repeat R]
        [--scenes cornell-box,bunny,veach-mis,teapot-museum] [--variant V] [--penumbra-mode M]
        [--penumbra-samplers independent,ldsampler]
        [--mitsuba-samplers independent,multijitter,ldsampler]
        [--out-dir compare/results] [--wait-load 1.0 --wait-max 1200]

Runs compare.comparison.run() (what compare/equal_time.py runs) for each scene (in this one process, so
`import mitsuba` is paid once), writing OUT_DIR/<scene>/{results.csv,
fit.json, convergence.png}, OUT_DIR/summary.md (tables, machine, load,
command), OUT_DIR/log.txt, and copies the Cornell box plot to
OUT_DIR/cornell-box.png. Scenes penumbra cannot load are skipped with a
message and listed in the summary.
penumbra runs once per sampler in --penumbra-samplers (`penumbra render
--sampler S`), Mitsuba once per sampler in --mitsuba-samplers; each is a
series, and the summary gives the efficiency ratio of every penumbra series
over every Mitsuba series, and in the overview penumbra's best sampler over
Mitsuba's best and each penumbra sampler over the same Mitsuba sampler.
--penumbra-mode M runs `penumbra render --mode M` (issue 20; default: no
flag, RGB), --variant V Mitsuba's variant (compare/spectral.py: spectral
and llvm_ad_spectral on the spectral scenes).

--quick: spp 1,4, repeat 1, output to /tmp/penumbra-equal-time-quick (a
smoke test; does not touch compare/results). --wait-load X: before starting,
wait (re-checking every 60 s, at most --wait-max seconds) until the 1-minute
load average is below X.
"""
import argparse
import datetime
import os
import platform
import shlex
import shutil
import sys
import time

from compare import common
from compare import comparison as cmp
from compare import mitsuba_run as mr
from compare.common import is_penumbra, label, sampler_of, series_of
from compare.penumbra_run import penumbra_version, require_mode, snapshot_penumbra

HERE = os.path.dirname(os.path.abspath(__file__))

SCENES = ["cornell-box", "bunny", "veach-mis", "teapot-museum"]


def machine():
    model = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kb = int(f.readline().split()[1])
            mem = f"{kb / 2**20:.1f} GiB RAM"
    except (OSError, ValueError, IndexError):
        pass
    return {"nproc": os.cpu_count(), "cpu": model, "mem": mem, "kernel": platform.release(),
            "python": platform.python_version()}


def fmt_load(la):
    return " / ".join(f"{x:.2f}" for x in la)


def wait_for_load(limit, max_wait, log):
    t0 = time.time()
    while True:
        la = os.getloadavg()[0]
        if la < limit:
            log(f"load average {la:.2f} < {limit}: starting")
            return True
        if time.time() - t0 >= max_wait:
            log(f"load average still {la:.2f} after {max_wait:.0f} s: starting anyway (noted in summary)")
            return False
        log(f"load average {la:.2f} >= {limit}: waiting 60 s")
        time.sleep(60)


def g(x, nd=3):
    if x is None or x == "":
        return ""
    return f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.{nd}e}"


def s2(x):
    return f"{x:.2f}"


def tri(r):
    return f"{s2(r['whole'])}×, {s2(r['render'])}×, {s2(r['asymptotic'])}×" if r else ""


def best_series(fits, penumbra):
    """The penumbra (or Mitsuba) series with the best whole-run efficiency (smallest c_whole)."""
    ks = [k for k in fits if is_penumbra(k) == penumbra]
    return min(ks, key=lambda k: fits[k]["c_whole"]) if ks else None


def scene_section(name, res):
    rows = res["rows"]
    fits = res["fits"]
    rat = res["ratios_penumbra_over"]  # [penumbra series][Mitsuba series]
    pb_keys = [k for k in fits if is_penumbra(k)]
    mi_keys = [k for k in fits if not is_penumbra(k)]
    best_pb, best_mi = best_series(fits, True), best_series(fits, False)
    ind = "mitsuba independent" if "mitsuba independent" in fits else (mi_keys[0] if mi_keys else None)
    cols = list(dict.fromkeys(k for k in pb_keys + [ind, best_mi] if k))

    def by(k):
        return {r["spp"]: r for r in rows if series_of(r) == k}

    tab = {k: by(k) for k in cols}
    spps = sorted({r["spp"] for r in rows})
    out = [f"## {name}", ""]
    failed = res.get("penumbra_samplers_failed") or {}
    out.append(f"Scene `{res['scene']}`, params {res['params']}, reference `{res['reference']}` "
               f"({res['reference_spp']} spp; its own noise adds relMSE ≈ {g(res['reference_noise_floor_relmse'])} "
               f"to every figure). Best sampler by whole-run efficiency: penumbra **{sampler_of(best_pb)}**, "
               f"Mitsuba **{sampler_of(best_mi)}**. Plot: `{name}/convergence.png`."
               + "".join(f" penumbra `--sampler {k}` could not render this scene and is left out: "
                         f"{' '.join(str(e).split())}" for k, e in failed.items()))
    out.append("")
    head = ["spp", "expected relMSE (Mitsuba's estimator)"]
    for k in cols:
        lab = label(k)
        if (k == best_mi and k != ind) or (k == best_pb and len(pb_keys) > 1):
            lab += " (best)"
        head += [f"{lab} relMSE", f"{lab} whole s", f"{lab} render s"]
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    for n in spps:
        anyr = next((tab[k][n] for k in cols if n in tab[k]), None)
        line = [str(n), g(anyr["rel_mse_expected_mitsuba_estimator"]) if anyr else ""]
        for k in cols:
            r = tab[k].get(n)
            line += [g(r["rel_mse"]), s2(r["seconds_total"]), s2(r["seconds_render"])] if r else ["", "", ""]
        out.append("| " + " | ".join(line) + " |")
    out.append("")
    out.append("Efficiency ratio of each penumbra sampler over each Mitsuba sampler at equal time "
               "(> 1: penumbra reaches the same relMSE sooner; (best): the renderer's best sampler here):")
    out.append("")
    out.append("| penumbra | vs Mitsuba | whole run | render only | asymptotic (fixed overhead removed) |")
    out.append("|---|---|---|---|---|")
    for pk in pb_keys:
        for k in mi_keys:
            r = rat[pk][k]
            out.append(f"| {sampler_of(pk)}{' (best)' if pk == best_pb and len(pb_keys) > 1 else ''} | "
                       f"{sampler_of(k)}{' (best)' if k == best_mi and len(mi_keys) > 1 else ''} | "
                       f"{s2(r['whole'])}× | "
                       f"{s2(r['render'])}× | {s2(r['asymptotic'])}× |")
    out.append("")
    if len(pb_keys) > 1:
        base = pb_keys[0]
        # cmp.ratios(a, b) = c_b / c_a: the efficiency of a over b
        gains = "; ".join(f"{sampler_of(k)} over {sampler_of(base)}: {tri(cmp.ratios(fits[k], fits[base]))}"
                          for k in pb_keys[1:])
        out.append(f"penumbra's samplers against each other, efficiency ratio at equal time (whole, render, "
                   f"asymptotic; > 1: the first named reaches the same relMSE sooner): {gains}.")
        out.append("")
    out.append("| series | c_whole = relMSE·s | c_render | fixed overhead t0 | ms per spp | slope of log relMSE vs log spp |")
    out.append("|---|---|---|---|---|---|")
    for k, ft in fits.items():
        out.append(f"| {k} | {g(ft['c_whole'])} | {g(ft['c_render'])} | {ft['t0_s']:.3f} s | "
                   f"{ft['s_per_spp'] * 1e3:.2f} | {ft['slope_relmse_vs_spp']:.2f} |")
    out.append("")
    la = [(r["loadavg_before"], r["loadavg_after"]) for r in rows]
    oth = [r["others_cpu_frac"] for r in rows]
    jit = [r for r in rows if r["renderer"] == "mitsuba" and r["kernels_compiled"] not in ("", 0)]
    jit_txt = ", ".join(f"{r['sampler']} {r['spp']} spp ({r['jit_s']:.2f} s)" for r in jit) or "none"
    out.append(f"Load average during this scene's runs: {min(min(x) for x in la):.2f}–{max(max(x) for x in la):.2f}; "
               f"other processes used {min(oth):.0%}–{max(oth):.0%} of the CPUs during the kept runs. "
               f"Mitsuba runs that compiled kernels (the others hit Dr.Jit's kernel cache): {jit_txt}.")
    out.append("")
    return out, best_pb, best_mi


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--spps", default=None, help="default 4,16,64,256 (--quick: 1,4)")
    ap.add_argument("--scene-spps", action="append", default=[], metavar="NAME=LIST",
                    help="per-scene override, e.g. bunny=4,16,64")
    ap.add_argument("--repeat", type=int, default=None, help="default 1")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--penumbra-samplers", default=",".join(cmp.PENUMBRA_SAMPLERS),
                    help="penumbra `render --sampler` values, each a series (default %(default)s)")
    ap.add_argument("--mitsuba-samplers", default=",".join(cmp.MITSUBA_SAMPLERS),
                    help="Mitsuba samplers, each a series (default %(default)s)")
    ap.add_argument("--variant", default=None)
    ap.add_argument("--penumbra-mode", default=None, help="penumbra `render --mode` (rgb, spectral); default: no flag")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--out-dir", default=None, help="default compare/results (--quick: /tmp/penumbra-equal-time-quick)")
    ap.add_argument("--wait-load", type=float, default=None)
    ap.add_argument("--wait-max", type=float, default=1200)
    ap.add_argument("--retries", type=int, default=2, help="see compare/equal_time.py")
    ap.add_argument("--disturbed", type=float, default=0.25, help="see compare/equal_time.py")
    ap.add_argument("-v", "--verbose", action="store_true", help="log every single run")
    a = ap.parse_args(argv)
    cmdline = "python3 -m compare.all" + "".join(" " + shlex.quote(x) for x in (sys.argv[1:] if argv is None else argv))
    spps = cmp.parse_spps(a.spps or ("1,4" if a.quick else "4,16,64,256"))
    scene_spps = {}
    for s in a.scene_spps:
        k, v = s.split("=", 1)
        scene_spps[k] = cmp.parse_spps(v)
    repeat = a.repeat or 1
    psamps = list(dict.fromkeys(s for s in a.penumbra_samplers.split(",") if s))
    msamps = list(dict.fromkeys(s for s in a.mitsuba_samplers.split(",") if s))
    if not psamps:
        raise SystemExit("--penumbra-samplers: at least one sampler")
    out_dir = a.out_dir or ("/tmp/penumbra-equal-time-quick" if a.quick else os.path.join(HERE, "results"))
    os.makedirs(out_dir, exist_ok=True)
    logf = open(os.path.join(out_dir, "log.txt"), "w")

    def log(msg):
        print(msg, flush=True)
        logf.write(msg + "\n")
        logf.flush()

    common.default_penumbra()  # stops with a message if there is no binary
    require_mode(a.penumbra_mode)  # and if it has no --mode when one is asked for
    log(f"$ {cmdline}")
    snapshot_penumbra()  # one binary for all scenes, even if someone rebuilds it meanwhile
    waited_ok = None
    if a.wait_load is not None:
        waited_ok = wait_for_load(a.wait_load, a.wait_max, log)
    la_before = os.getloadavg()
    t_start = time.time()
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    log(f"start {started}, load average {fmt_load(la_before)}")
    results, skipped = {}, {}
    for name in [s for s in a.scenes.split(",") if s]:
        scene = name if name.endswith(".xml") else os.path.join(common.SHARED_SCENES, name + ".xml")
        stem = os.path.splitext(os.path.basename(scene))[0]
        msgs = []

        def slog(m, msgs=msgs):
            msgs.append(m)
            log(m)

        res = cmp.run(scene, None, scene_spps.get(stem, spps), msamps, a.variant,
                     os.path.join(out_dir, stem), None, repeat, a.seed, None, None, slog,
                     a.retries, a.disturbed, 30.0, a.verbose, psamps, a.penumbra_mode)
        if res is None:
            skipped[stem] = msgs[-1] if msgs else "skipped"
        else:
            results[stem] = res
    la_after = os.getloadavg()
    elapsed = time.time() - t_start
    log(f"done in {elapsed / 60:.1f} min, load average {fmt_load(la_after)}")

    if "cornell-box" in results:
        shutil.copyfile(os.path.join(out_dir, "cornell-box", "convergence.png"),
                        os.path.join(out_dir, "cornell-box.png"))

    import mitsuba as mi
    import drjit as dr
    m = machine()
    pv = penumbra_version()
    variant = next(iter(results.values()))["variant"] if results else (a.variant or mr.default_variant())
    L = ["# penumbra vs Mitsuba 3.9.1: equal-time comparison", ""]
    L.append(f"Generated by `compare/all.py` on {started} in {elapsed / 60:.1f} min. Command:")
    L += ["", "    " + cmdline, ""]
    L.append(f"- Machine: {m['nproc']} cores (nproc), CPU `{m['cpu']}`, {m['mem']}, Linux {m['kernel']}, "
             f"Python {m['python']}.")
    L.append(f"- Load average (1/5/15 min) before: {fmt_load(la_before)}; after: {fmt_load(la_after)}"
             + ("" if waited_ok is None else
                f" (waited for the 1-min load to fall below {a.wait_load}: "
                f"{'yes' if waited_ok else f'not reached within {a.wait_max:.0f} s, ran anyway'})") +
             ". The machine is shared with other engineers' compiles and tests; the per-run load and "
             "the share of CPU used by other processes are in each results.csv (`loadavg_before/after`, "
             "`others_cpu_frac`).")
    L.append(f"- Mitsuba {mi.__version__} (Dr.Jit {dr.__version__}), variant `{variant}`, samplers "
             f"{', '.join(msamps)}; path integrator and max_depth from the scene "
             f"(the reference's parameters). penumbra: `{pv['path']}` built {pv['mtime']} ({pv['size']} bytes; "
             f"copied at the start and that copy used throughout), checkout HEAD {pv['git_head']}, "
             + (f"`--mode {a.penumbra_mode}`, " if a.penumbra_mode else "") + "run with "
             f"each of the samplers {', '.join(f'`--sampler {x}`' for x in psamps)} (overriding the scene's "
             f"sampler; `independent`: uniform random numbers per sample, `ldsampler`: padded Owen-scrambled "
             f"(0,2)-sequences, the same construction as Mitsuba's `ldsampler`), same path integrator and "
             f"parameters. Every (renderer, sampler) pair is a separate series: "
             f"{', '.join(['penumbra ' + x for x in psamps] + ['Mitsuba ' + x for x in msamps])}.")
    L.append(f"- spp {spps}" + (f", per scene {scene_spps}" if scene_spps else "") +
             f"; repeat {repeat} (minimum time kept; repeats are the outer loop); points whose fastest "
             f"run had other processes using > {a.disturbed:.0%} of the CPUs re-run up to {a.retries} more "
             f"times; seeds {a.seed}+i for the i-th spp (every series, both renderers; "
             f"never a reference seed).")
    L.append("")
    L.append("**What is timed** (time.perf_counter around each run, runs interleaved per spp: penumbra with "
             "each of its samplers, then Mitsuba with each of its samplers; the order reversed on odd repeats). "
             "*penumbra, whole run*: the whole `penumbra render --sampler S` process "
             "(start, XML parse, mesh load, BVH build, render, EXR + PNG write), the same for each sampler. "
             "*Mitsuba, whole run*: "
             "`mitsuba_run.render()` + EXR write in a Python process that already imported Mitsuba and "
             "set the variant: XML read, `mi.load_string` (parse, mesh load, Embree BVH build), the first "
             "`mi.render` (tracing, JIT codegen + compile or kernel-cache hit, execution), numpy copy, EXR "
             "write. Python start-up, `import mitsuba` and the LLVM back-end start-up are excluded (paid "
             "once per session). *render only*: penumbra's own `render` time; Mitsuba's `mi.render` call "
             "including JIT. The headline is the whole run: it is what a user waits for per image. "
             "relMSE = mean((x−r)²/(r²+0.01)) against the Mitsuba reference.")
    L.append("")
    L.append("**Efficiency ratios**: each series (renderer + sampler) is summarised by c = relMSE·seconds "
             "(relMSE ≈ c/t for unbiased MC); ratio = c_Mitsuba / c_penumbra, for every penumbra series "
             "against every Mitsuba series (per-scene tables). *whole run*: geometric mean of relMSE·t_whole "
             "over the points not dominated by fixed overhead (t0 < t/2; the 2 highest-spp points are always "
             "kept). *render only*: geometric mean of relMSE·t_render over all points. *asymptotic*: fit "
             "t_whole = t0 + a·spp and relMSE = b/spp, c = a·b: the ratio once t ≫ t0. The overview gives "
             "penumbra's best sampler over Mitsuba's best (each the smallest c_whole on that scene) and each "
             "penumbra sampler over the same Mitsuba sampler.")
    L.append("")
    if results:
        mkeys = {k for res in results.values() for k in res["fits"] if not is_penumbra(k)}
        same = [x for x in psamps if f"mitsuba {x}" in mkeys]  # penumbra samplers Mitsuba also ran
        L.append("## Overview")
        L.append("")
        head = ["scene", "best sampler: penumbra / Mitsuba",
                "**penumbra best / Mitsuba best** (whole, render, asymptotic)"]
        head += [f"penumbra {x} / Mitsuba {x} (whole, render, asymptotic)" for x in same]
        head += ["slope of log relMSE vs log spp: " + ", ".join(f"penumbra {x}" for x in psamps)
                 + "; Mitsuba independent"]
        if same:
            head += ["relMSE at equal spp, penumbra / Mitsuba, same sampler (" + ", ".join(same) + ")",
                     "ms per spp, penumbra vs Mitsuba, same sampler (" + ", ".join(same) + ")"]
        L.append("| " + " | ".join(head) + " |")
        L.append("|" + "---|" * len(head))
        sections = []
        for name, res in results.items():
            sec, best_pb, best_mi = scene_section(name, res)
            sections += sec
            fits, rat = res["fits"], res["ratios_penumbra_over"]
            line = [name, f"{sampler_of(best_pb)} / {sampler_of(best_mi)}",
                    tri(rat[best_pb].get(best_mi)) if best_mi else ""]
            for x in same:
                line.append(tri(rat.get(f"penumbra {x}", {}).get(f"mitsuba {x}")))

            def fv(k, f):
                return f(fits[k]) if k in fits else "–"

            line.append(", ".join(fv(f"penumbra {x}", lambda ft: f"{ft['slope_relmse_vs_spp']:.2f}") for x in psamps)
                        + "; " + fv("mitsuba independent", lambda ft: f"{ft['slope_relmse_vs_spp']:.2f}"))
            if same:
                line.append(", ".join(
                    f"{fits[f'penumbra {x}']['b_relmse_x_spp'] / fits[f'mitsuba {x}']['b_relmse_x_spp']:.2f}"
                    if f"penumbra {x}" in fits and f"mitsuba {x}" in fits else "–" for x in same))
                line.append(", ".join(
                    f"{fits[f'penumbra {x}']['s_per_spp'] * 1e3:.1f} vs "
                    f"{fits[f'mitsuba {x}']['s_per_spp'] * 1e3:.1f}"
                    if f"penumbra {x}" in fits and f"mitsuba {x}" in fits else "–" for x in same))
            L.append("| " + " | ".join(line) + " |")
        L.append("")
        L += sections
    for name, msg in skipped.items():
        L.append(f"## {name}: skipped")
        L.append("")
        L.append(msg.replace(f"[{name}] ", ""))
        L.append("")
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    log(f"wrote {os.path.join(out_dir, 'summary.md')}")
    logf.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
