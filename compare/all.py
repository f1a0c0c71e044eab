#!/usr/bin/env python3
"""Equal-time comparison of penumbra against Mitsuba on all test scenes.

    python3 compare/all.py [--quick] [--spps 4,16,64,256] [--repeat R]
        [--scenes cornell-box,bunny,veach-mis,teapot-museum] [--variant V]
        [--out-dir compare/results] [--wait-load 1.0 --wait-max 1200]

Runs compare/equal_time.py's run() for each scene (in this one process, so
`import mitsuba` is paid once), writing OUT_DIR/<scene>/{results.csv,
fit.json, convergence.png}, OUT_DIR/summary.md (tables, machine, load,
command), OUT_DIR/log.txt, and copies the Cornell box plot to
OUT_DIR/cornell-box.png. Scenes penumbra cannot load (teapot-museum needs an
envmap emitter) are skipped with a message and listed in the summary.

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

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SHARED_SCENES = os.path.normpath(os.path.join(REPO, "..", "shared", "scenes"))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import equal_time as et  # noqa: E402
import mitsuba_run as mr  # noqa: E402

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


def scene_section(name, res):
    rows = res["rows"]
    fits = res["fits"]
    rat = res["ratios_penumbra_over"]
    mi_keys = [k for k in fits if k != "penumbra"]
    best = min(mi_keys, key=lambda k: fits[k]["c_whole"]) if mi_keys else None
    ind = "mitsuba independent" if "mitsuba independent" in fits else (mi_keys[0] if mi_keys else None)
    cols = [k for k in ["penumbra", ind, best] if k]
    cols = list(dict.fromkeys(cols))

    def by(k):
        return {r["spp"]: r for r in rows if et._key(r) == k}

    tab = {k: by(k) for k in cols}
    spps = sorted({r["spp"] for r in rows})
    out = [f"## {name}", ""]
    out.append(f"Scene `{res['scene']}`, params {res['params']}, reference `{res['reference']}` "
               f"({res['reference_spp']} spp; its own noise adds relMSE ≈ {g(res['reference_noise_floor_relmse'])} "
               f"to every figure). Best Mitsuba sampler (by whole-run efficiency): **{best.replace('mitsuba ', '')}**. "
               f"Plot: `{name}/convergence.png`.")
    out.append("")
    head = ["spp", "expected relMSE (Mitsuba's estimator)"]
    for k in cols:
        lab = k.replace("mitsuba ", "Mitsuba ")
        if k == best and k != ind:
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
    out.append("Efficiency ratio penumbra / Mitsuba at equal time (> 1: penumbra reaches the same relMSE sooner):")
    out.append("")
    out.append("| vs | whole run | render only | asymptotic (fixed overhead removed) |")
    out.append("|---|---|---|---|")
    for k in mi_keys:
        r = rat[k]
        tag = " (best)" if k == best else ""
        out.append(f"| {k.replace('mitsuba', 'Mitsuba')}{tag} | {s2(r['whole'])}× | {s2(r['render'])}× | "
                   f"{s2(r['asymptotic'])}× |")
    out.append("")
    out.append("| configuration | c_whole = relMSE·s | c_render | fixed overhead t0 | ms per spp | slope of log relMSE vs log spp |")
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
    return out, best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--spps", default=None, help="default 4,16,64,256 (--quick: 1,4)")
    ap.add_argument("--scene-spps", action="append", default=[], metavar="NAME=LIST",
                    help="per-scene override, e.g. bunny=4,16,64")
    ap.add_argument("--repeat", type=int, default=None, help="default 1")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--mitsuba-samplers", default="independent,multijitter,ldsampler")
    ap.add_argument("--variant", default=None)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--out-dir", default=None, help="default compare/results (--quick: /tmp/penumbra-equal-time-quick)")
    ap.add_argument("--wait-load", type=float, default=None)
    ap.add_argument("--wait-max", type=float, default=1200)
    ap.add_argument("--retries", type=int, default=2, help="see equal_time.py")
    ap.add_argument("--disturbed", type=float, default=0.25, help="see equal_time.py")
    ap.add_argument("-v", "--verbose", action="store_true", help="log every single run")
    a = ap.parse_args(argv)
    cmdline = "python3 " + shlex.join([os.path.relpath(os.path.abspath(__file__), os.getcwd())] +
                                      (sys.argv[1:] if argv is None else list(argv)))
    spps = et.parse_spps(a.spps or ("1,4" if a.quick else "4,16,64,256"))
    scene_spps = {}
    for s in a.scene_spps:
        k, v = s.split("=", 1)
        scene_spps[k] = et.parse_spps(v)
    repeat = a.repeat or 1
    out_dir = a.out_dir or ("/tmp/penumbra-equal-time-quick" if a.quick else os.path.join(HERE, "results"))
    os.makedirs(out_dir, exist_ok=True)
    logf = open(os.path.join(out_dir, "log.txt"), "w")

    def log(msg):
        print(msg, flush=True)
        logf.write(msg + "\n")
        logf.flush()

    if not os.path.exists(et.PENUMBRA):
        raise SystemExit(f"{et.PENUMBRA} missing: run `cargo build --release` first")
    log(f"$ {cmdline}")
    et.snapshot_penumbra()  # one binary for all scenes, even if someone rebuilds it meanwhile
    waited_ok = None
    if a.wait_load is not None:
        waited_ok = wait_for_load(a.wait_load, a.wait_max, log)
    la_before = os.getloadavg()
    t_start = time.time()
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    log(f"start {started}, load average {fmt_load(la_before)}")
    results, skipped = {}, {}
    for name in [s for s in a.scenes.split(",") if s]:
        scene = name if name.endswith(".xml") else os.path.join(SHARED_SCENES, name + ".xml")
        stem = os.path.splitext(os.path.basename(scene))[0]
        msgs = []

        def slog(m, msgs=msgs):
            msgs.append(m)
            log(m)

        res = et.run(scene, None, scene_spps.get(stem, spps),
                     [s for s in a.mitsuba_samplers.split(",") if s], a.variant,
                     os.path.join(out_dir, stem), None, repeat, a.seed, None, None, slog,
                     a.retries, a.disturbed, 30.0, a.verbose)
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
    pv = et.penumbra_version()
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
             f"{a.mitsuba_samplers.replace(',', ', ')}; path integrator and max_depth from the scene "
             f"(the reference's parameters). penumbra: `{pv['path']}` built {pv['mtime']} ({pv['size']} bytes; "
             f"copied at the start and that copy used throughout), checkout HEAD {pv['git_head']}; its sampler is its own (independent random numbers), not configurable.")
    L.append(f"- spp {spps}" + (f", per scene {scene_spps}" if scene_spps else "") +
             f"; repeat {repeat} (minimum time kept; repeats are the outer loop); points whose fastest "
             f"run had other processes using > {a.disturbed:.0%} of the CPUs re-run up to {a.retries} more "
             f"times; seeds {a.seed}+i for the i-th spp (both renderers; "
             f"never a reference seed).")
    L.append("")
    L.append("**What is timed** (time.perf_counter around each run, runs interleaved per spp: penumbra, "
             "then each Mitsuba sampler). *penumbra, whole run*: the whole `penumbra render` process "
             "(start, XML parse, mesh load, BVH build, render, EXR + PNG write). *Mitsuba, whole run*: "
             "`mitsuba_run.render()` + EXR write in a Python process that already imported Mitsuba and "
             "set the variant: XML read, `mi.load_string` (parse, mesh load, Embree BVH build), the first "
             "`mi.render` (tracing, JIT codegen + compile or kernel-cache hit, execution), numpy copy, EXR "
             "write. Python start-up, `import mitsuba` and the LLVM back-end start-up are excluded (paid "
             "once per session). *render only*: penumbra's own `render` time; Mitsuba's `mi.render` call "
             "including JIT. The headline is the whole run: it is what a user waits for per image. "
             "relMSE = mean((x−r)²/(r²+0.01)) against the Mitsuba reference.")
    L.append("")
    L.append("**Efficiency ratios**: each curve is summarised by c = relMSE·seconds (relMSE ≈ c/t for unbiased "
             "MC); ratio = c_Mitsuba / c_penumbra. *whole run*: geometric mean of relMSE·t_whole over the "
             "points not dominated by fixed overhead (t0 < t/2; the 2 highest-spp points are always kept). "
             "*render only*: geometric mean of relMSE·t_render over all points. *asymptotic*: fit "
             "t_whole = t0 + a·spp and relMSE = b/spp, c = a·b: the ratio once t ≫ t0.")
    L.append("")
    if results:
        L.append("## Overview")
        L.append("")
        L.append("| scene | penumbra / Mitsuba independent (whole, render, asymptotic) | best Mitsuba sampler | "
                 "penumbra / best (whole, render, asymptotic) | penumbra slope | Mitsuba indep. slope | "
                 "relMSE at equal spp, penumbra / Mitsuba indep. | penumbra ms/spp vs Mitsuba indep. |")
        L.append("|---|---|---|---|---|---|---|---|")
        sections = []
        for name, res in results.items():
            sec, best = scene_section(name, res)
            sections += sec
            ri = res["ratios_penumbra_over"].get("mitsuba independent")
            rb = res["ratios_penumbra_over"][best]
            fi = res["fits"].get("mitsuba independent")

            def tri(r):
                return f"{s2(r['whole'])}×, {s2(r['render'])}×, {s2(r['asymptotic'])}×" if r else ""

            fp = res["fits"]["penumbra"]
            L.append(f"| {name} | {tri(ri)} | {best.replace('mitsuba ', '')} | {tri(rb)} | "
                     f"{fp['slope_relmse_vs_spp']:.2f} | "
                     + (f"{fi['slope_relmse_vs_spp']:.2f} | {fp['b_relmse_x_spp'] / fi['b_relmse_x_spp']:.2f} | "
                        f"{fp['s_per_spp'] * 1e3:.1f} vs {fi['s_per_spp'] * 1e3:.1f} |" if fi else " | | |"))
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
