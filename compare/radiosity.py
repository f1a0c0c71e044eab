#!/usr/bin/env python3
"""Radiosity against the path tracer on the Cornell box: error against time.

    python3 -m compare.radiosity [--renders-dir /tmp/penumbra-radiosity]
        [--out-dir compare/results] [--budget 120] [--quick] [--plot-only]

Everything runs through penumbra's CLI (compare.common.penumbra_binary()):

  references  reference/cornell-box.exr: Mitsuba 3.9.1, path tracer,
              max_depth 8, 4096 spp ("mitsuba-d8").
              reference/cornell-box-unlimited.exr: the same at max_depth -1
              ("mitsuba-unlimited"; rows measured before it existed get it
              from their saved renders when the CSV is loaded).
              A converged penumbra path tracer at max_depth -1 (unlimited
              bounces, what radiosity solves), 8192 spp, seed 4242, rendered
              once into the renders dir ("pt-unlimited"; ~10-20 min here).
  path        penumbra render at max_depth 8 and -1, spp 1, 4, ..., 1024
              (seed 100 + i, so no point shares the reference's samples).
  radiosity   penumbra radiosity --patch-count N for N = 100 ... 50000,
              form factors by hemicube (resolution 64 ... 512, growing with
              N) and by rays (16 per pair, adaptive), progressive
              refinement to an unshot fraction of 1e-3 or --budget seconds
              of solve time (the ambient term covers the rest), unlimited
              bounces; each solution rendered with gouraud (16 spp, for
              anti-aliasing) and final_gather (64 spp).
              "hemicube-sub3": patches of 3x3 elements (N/9 shooters).
              "fg": one hemicube solution (3000 patches) under final gather
              at 16, 64, 256, 1024 spp: where the gather's noise meets the
              solution's bias.
              "d8": hemicube with max_depth 8 (Jacobi, 6 generations for the
              final gather), final_gather only: the same light transport as
              the Mitsuba reference.
Each configuration is one process. Time = what penumbra reports: scene load
+ BVH + radiosity preprocessing (meshing, form factors, solve) + rendering
of that display; EXR/PNG writing and process start are not included (a few
ms). Wall seconds on this shared 2-core machine; the CSV also has the CPU
seconds of the process (user + sys, all threads) and the 1-minute load
average before and after, since other jobs share the cores.

relMSE (eps = 0.01) from `penumbra compare` against the three references.
Writes OUT_DIR/radiosity.csv, radiosity.md, radiosity.png and
radiosity-progressive.png (error of the gouraud view during one progressive
solve, at doubling shot counts, from --convergence).
"""
import argparse
import csv
import json
import math
import os
import re
import resource
import subprocess
import sys
import time

from compare import common
from compare.penumbra_run import TIME_RE

ROOT = str(common.REPO)
SCENE = os.path.join(ROOT, "scenes", "cornell-box.xml")
MITSUBA_REF = os.path.join(ROOT, "reference", "cornell-box.exr")
MITSUBA_UNLIMITED_REF = os.path.join(ROOT, "reference", "cornell-box-unlimited.exr")

COUNTS = [100, 300, 1000, 3000, 10000, 30000, 50000]
SPPS = [1, 4, 16, 64, 256, 1024]


def hemicube_resolution(n):
    return 64 if n <= 100 else 128 if n <= 1000 else 256 if n <= 10000 else 512


def loadavg():
    return os.getloadavg()[0]


def run(cmd):
    """Runs cmd; returns (stdout, wall seconds, CPU seconds of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return p.stdout, wall, cpu


def relmse(test, ref):
    out, _, _ = run([common.default_penumbra(), "compare", test, ref])
    m = re.search(r"relMSE\s+([0-9.eE+-]+)", out)
    return float(m.group(1))


def pt_reference(renders):
    path = os.path.join(renders, "pt-unlimited-8192.exr")
    if not os.path.exists(path):
        print("rendering the converged path tracer (max_depth -1, 8192 spp) ...", flush=True)
        run([common.default_penumbra(), "render", SCENE, "-D", "max_depth=-1", "--spp", "8192", "--seed", "4242",
             "-o", path, "-q"])
    return path


def load_rows(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


FIELDS = ["series", "method", "display", "requested", "patches", "elements", "spp", "max_depth", "seconds", "solve_s",
          "render_s", "cpu_s", "wall_process_s", "shots", "unshot_fraction", "rel_mse_mitsuba_d8",
          "rel_mse_pt_unlimited", "load_before", "load_after", "rel_mse_mitsuba_unlimited"]


def append(path, row):
    new = not os.path.exists(path)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        if new:
            w.writeheader()
        w.writerow(row)


def done(rows, **key):
    return any(all(str(r[k]) == str(v) for k, v in key.items()) for r in rows)


def image_of(row, renders):
    """The saved render of a CSV row."""
    if row["method"] == "path":
        return os.path.join(renders, f"path-d{row['max_depth']}-{row['spp']}.exr")
    with open(os.path.join(renders, f"{row['series']}-{row['requested']}.json")) as f:
        s = json.load(f)
    for r in s["renders"]:
        if r["display"] == row["display"] and str(r["spp"]) == str(row["spp"]):
            return r["file"]
    raise KeyError(f"no render for {row}")


def backfill(rows, csv_path, renders):
    """Measures rows of an older CSV against the unlimited-depth Mitsuba
    reference (from their saved renders) and rewrites the CSV."""
    missing = [r for r in rows if not r.get("rel_mse_mitsuba_unlimited")]
    if not missing:
        return
    print(f"measuring {len(missing)} saved renders against {MITSUBA_UNLIMITED_REF} ...", flush=True)
    for r in missing:
        r["rel_mse_mitsuba_unlimited"] = relmse(image_of(r, renders), MITSUBA_UNLIMITED_REF)
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})


def path_runs(args, rows, refs, csv_path):
    for depth in (8, -1):
        for i, spp in enumerate(SPPS):
            if done(rows, series=f"path-d{depth}", spp=spp):
                continue
            out_exr = os.path.join(args.renders_dir, f"path-d{depth}-{spp}.exr")
            lb = loadavg()
            out, wall, cpu = run([common.default_penumbra(), "render", SCENE, "-D", f"max_depth={depth}",
                                  "--spp", str(spp), "--seed", str(100 + i), "-o", out_exr])
            load, bvh, render = (float(x) for x in TIME_RE.search(out).groups()[:3])
            row = dict(series=f"path-d{depth}", method="path", display="path", requested="", patches="", elements="", spp=spp,
                       max_depth=depth, seconds=load + bvh + render, solve_s=0, render_s=render, cpu_s=cpu,
                       wall_process_s=wall, shots="", unshot_fraction="",
                       rel_mse_mitsuba_d8=relmse(out_exr, refs["mitsuba"]),
                       rel_mse_pt_unlimited=relmse(out_exr, refs["pt"]), load_before=lb, load_after=loadavg(),
                       rel_mse_mitsuba_unlimited=relmse(out_exr, refs["mitsuba_unlimited"]))
            append(csv_path, row)
            rows.append(row)
            print(f"path d{depth} {spp:5d} spp: {row['seconds']:.2f} s, relMSE {row['rel_mse_mitsuba_d8']:.3e} "
                  f"(mitsuba d8) {row['rel_mse_pt_unlimited']:.3e} (pt unlimited)", flush=True)


def radiosity_run(args, rows, refs, csv_path, series, count, method, extra, displays, depth=-1, subdivision=1,
                  gather_spps=(64,)):
    if done(rows, series=series, requested=count):
        return
    tag = f"{series}-{count}"
    base = os.path.join(args.renders_dir, tag)
    summary = base + ".json"
    if not os.path.exists(summary):
        cmd = [common.default_penumbra(), "radiosity", SCENE, "--patch-count", str(max(1, count // (subdivision ** 2))),
               "--subdivision", str(subdivision), "--form-factors", method, *extra, "--max-depth", str(depth),
               "--time-budget", str(args.budget), "--render", base + ".exr", "--spp", "16",
               "--summary", summary, "-q"]
        for n in gather_spps:
            cmd += ["--gather-spp", str(n)]
        for d in displays:
            cmd += ["--display", d]
        if depth < 0:
            cmd += ["--reference", refs["mitsuba"], "--convergence", base + ".convergence.csv"]
        lb = loadavg()
        _, wall, cpu = run(cmd)
        with open(summary) as f:
            s = json.load(f)
        s["wall_process_s"], s["cpu_s"], s["load_before"], s["load_after"] = wall, cpu, lb, loadavg()
        with open(summary, "w") as f:
            json.dump(s, f, indent=1)
    with open(summary) as f:
        s = json.load(f)
    for r in s["renders"]:
        row = dict(series=series, method=method, display=r["display"], requested=count, patches=s["patches"], elements=s["elements"],
                   spp=r["spp"], max_depth=depth, seconds=s["load_s"] + s["preprocess_s"] + r["render_s"],
                   solve_s=s["preprocess_s"], render_s=r["render_s"], cpu_s=s["cpu_s"],
                   wall_process_s=s["wall_process_s"], shots=s["shots"], unshot_fraction=s["unshot_fraction"],
                   rel_mse_mitsuba_d8=relmse(r["file"], refs["mitsuba"]),
                   rel_mse_pt_unlimited=relmse(r["file"], refs["pt"]), load_before=s["load_before"],
                   load_after=s["load_after"], rel_mse_mitsuba_unlimited=relmse(r["file"], refs["mitsuba_unlimited"]))
        append(csv_path, row)
        rows.append(row)
        print(f"{series} {s['patches']:6d} patches {s['elements']:6d} elements {r['display']:12s}: "
              f"{row['seconds']:8.2f} s ({s['shots']} shots, unshot {s['unshot_fraction']:.2e}), relMSE "
              f"{row['rel_mse_mitsuba_d8']:.3e} (mitsuba d8) {row['rel_mse_pt_unlimited']:.3e} (pt unlimited)",
              flush=True)


def radiosity_runs(args, rows, refs, csv_path):
    counts = COUNTS if not args.quick else [100, 1000]
    both = ["gouraud", "final_gather"]
    for n in counts:
        radiosity_run(args, rows, refs, csv_path, "hemicube", n, "hemicube",
                      ["--hemicube-resolution", str(hemicube_resolution(n))], both)
    for n in counts:
        radiosity_run(args, rows, refs, csv_path, "rays", n, "rays", ["--rays", "16"], both)
    for n in ([3000, 10000, 30000, 50000] if not args.quick else [1000]):
        radiosity_run(args, rows, refs, csv_path, "hemicube-sub3", n, "hemicube",
                      ["--hemicube-resolution", str(hemicube_resolution(n))], both, subdivision=3)
    for n in ([100, 300, 1000, 3000] if not args.quick else [100]):
        radiosity_run(args, rows, refs, csv_path, "hemicube-d8", n, "hemicube",
                      ["--hemicube-resolution", str(hemicube_resolution(n))], ["final_gather"], depth=8)
    # Final gather at growing spp on one solution: where its noise meets the solution's bias.
    for n in ([3000] if not args.quick else [300]):
        radiosity_run(args, rows, refs, csv_path, "hemicube-fg", n, "hemicube",
                      ["--hemicube-resolution", str(hemicube_resolution(n))], ["final_gather"],
                      gather_spps=(16, 64, 256, 1024))


def series_points(rows, series, display, key, time_key="seconds"):
    pts = [(float(r[time_key]), float(r[key]), r) for r in rows if r["series"] == series and r["display"] == display]
    return sorted(pts, key=lambda p: p[0])


STYLE = {
    ("path-d8", "path"): ("path tracer, max_depth 8", "k", "o-"),
    ("path-d-1", "path"): ("path tracer, unlimited", "0.45", "o--"),
    ("hemicube", "gouraud"): ("radiosity hemicube, gouraud", "tab:blue", "s--"),
    ("hemicube", "final_gather"): ("radiosity hemicube, final gather", "tab:blue", "s-"),
    ("rays", "gouraud"): ("radiosity rays, gouraud", "tab:red", "^--"),
    ("rays", "final_gather"): ("radiosity rays, final gather", "tab:red", "^-"),
    ("hemicube-sub3", "gouraud"): ("hemicube, 3×3 elements/patch, gouraud", "tab:green", "D--"),
    ("hemicube-sub3", "final_gather"): ("hemicube, 3×3 elements/patch, final gather", "tab:green", "D-"),
    ("hemicube-d8", "final_gather"): ("hemicube, max_depth 8, final gather", "tab:purple", "v-"),
    ("hemicube-fg", "final_gather"): ("hemicube 3060 patches, final gather 16…1024 spp", "tab:cyan", "P-"),
}


def plot(rows, out_dir, renders_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [("rel_mse_mitsuba_d8", "against Mitsuba (path tracer, max_depth 8, 4096 spp)"),
              ("rel_mse_mitsuba_unlimited", "against Mitsuba (path tracer, unlimited depth, 4096 spp)"),
              ("rel_mse_pt_unlimited", "against penumbra's path tracer, unlimited depth, 8192 spp")]
    fig, axes = plt.subplots(1, len(panels), figsize=(7 * len(panels), 6), sharey=True)
    for ax, (key, title) in zip(axes, panels):
        for (series, display), (label, color, style) in STYLE.items():
            if key != "rel_mse_mitsuba_d8" and series in ("path-d8", "hemicube-d8"):
                continue
            if key == "rel_mse_mitsuba_d8" and series == "path-d-1":
                continue
            pts = series_points(rows, series, display, key)
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color=color, label=label, ms=5, lw=1.3)
            if series in ("hemicube", "rays") and display == "final_gather":
                for t, e, r in pts:
                    ax.annotate(f"{int(r['elements'])}", (t, e), fontsize=7, color=color,
                                xytext=(3, 3), textcoords="offset points")
            if series.startswith("path") or series == "hemicube-fg":
                for t, e, r in pts:
                    ax.annotate(f"{r['spp']}", (t, e), fontsize=7, color=color, xytext=(3, -9),
                                textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("seconds (load + radiosity solve + render; wall, shared 2-core machine)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("relMSE (ε = 0.01)")
    axes[0].legend(fontsize=8, loc="lower left")
    handles, labels = axes[1].get_legend_handles_labels()
    keep = [(h, l) for h, l in zip(handles, labels) if l == STYLE[("path-d-1", "path")][0]]
    axes[1].legend([h for h, _ in keep], [l for _, l in keep], fontsize=8, loc="lower left")
    fig.suptitle("Cornell box 256×256: radiosity vs path tracing (labels: elements; spp)", fontsize=11)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "radiosity.png"), dpi=110)

    # Progressive refinement: error of the gouraud view (4 spp) at doubling shot counts.
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for series, color in (("hemicube", "tab:blue"), ("rays", "tab:red")):
        for n in COUNTS:
            path = os.path.join(renders_dir, f"{series}-{n}.convergence.csv")
            if not os.path.exists(path):
                continue
            with open(path) as f:
                pts = [(float(r["seconds"]), float(r["rel_mse"])) for r in csv.DictReader(f) if float(r["seconds"]) > 0]
            if len(pts) < 2:
                continue
            alpha = 0.35 + 0.65 * COUNTS.index(n) / (len(COUNTS) - 1)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", color=color, alpha=alpha, lw=1.2)
            ax.annotate(str(n), pts[-1], fontsize=7, color=color, xytext=(3, 0), textcoords="offset points")
    for depth, color in ((8, "k"),):
        pts = series_points(rows, f"path-d{depth}", "path", "rel_mse_mitsuba_d8")
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=color, label="path tracer, max_depth 8", ms=4)
    ax.plot([], [], "-", color="tab:blue", label="progressive radiosity, hemicube (labels: patches)")
    ax.plot([], [], "-", color="tab:red", label="progressive radiosity, rays")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("solve seconds (checkpoint renders excluded)")
    ax.set_ylabel("relMSE of the gouraud view (4 spp, ambient term) vs Mitsuba")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Progressive refinement: error during the solve", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "radiosity-progressive.png"), dpi=110)


NOTES = """## Conclusion

Written by hand from the run recorded in radiosity.csv (numbers against PT∞
unless noted; revise them after a re-run).

* **Below ~10 s, radiosity with final gather wins.** A coarse hemicube
  solution (116–1090 patches, solve 0.2–7 s) plus a 64-spp final gather
  reaches relMSE 2.8–4.5e-3 in 4–11 s; the path tracer at the same time is
  1.3–2.5× worse (1.4–2.4× at equal CPU seconds). The max_depth-8 series
  against Mitsuba gives the same picture (1.5–2.6×). Gouraud alone is the
  quickest rough image (116 patches: 2.6e-2 in 0.46 s, 5.5× better than the
  path tracer at that time) but it only ties at ~7 s (1090 patches, 5.1e-3)
  and its meshing floor (2.9e-3 at 3060 patches, 2.2e-3 at best with
  1162 patches × 3×3 elements in 33 s) is beaten by the path tracer from
  ~30 s on.
* **The ~2.8e-3 plateau of the final-gather curves is the gather's noise,
  not the mesh.** The same 3060-patch solution gathered at 16, 64, 256 and
  1024 spp gives 1.1e-2, 2.7e-3, 8.0e-4, 3.1e-4: ∝ 1/spp up to 256 spp,
  then slower (a remaining solution bias of order 1e-4; PT∞'s own noise is
  ~4e-5). A gather sample is 2–3× cheaper than a full path (1024 spp: 66 s
  against 217 s wall, on unequal load) and less noisy (64 spp: 2.7e-3 against 4.9e-3), so once a
  solution exists, spp spent on the gather pay: at 148 s the 1024-spp gather
  beats the path tracer at equal wall time (3.1e-4 against 4.8e-4, ratio
  1.5) and ties it at equal CPU time (ratio 1.1, 118 CPU s each). A coarser,
  cheaper solution under a high-spp gather is the natural next point (not
  measured).
* **From ~3000 patches on, radiosity loses.** Each progressive shot costs
  O(N) and convergence needs O(N) shots: 3060 patches take 60–80 s
  (hemicube) to reach an unshot fraction of 1e-3, and 10k–50k patches do not
  converge within the 120-s budget (unshot 6–60 %). The ambient term keeps
  the mean brightness, but these images are 5–300× worse than the path
  tracer at the same time. Smaller patches only help while the solve
  converges.
* **Hemicube vs rays.** At equal patch count both give the same error
  (1090 patches: 2.79e-3 both) but ray-cast form factors cost 1.3–3.7× more
  solve time (1090 patches: 25 s against 7 s), so the hemicube is the
  practical method on this scene and the rays its cross-check.
* **Against Mitsuba at unlimited depth** (reference/cornell-box-unlimited.exr,
  added after these runs and measured on their saved renders) the
  final-gather and path-traced values are 2–5e-5 above their PT∞ values
  (the two references' own noise: PT∞ against Mitsuba∞ is 1.1e-4), the
  Gouraud ones up to 1.6e-4: the 1024-spp gather 3.5e-4, the 1024-spp path
  tracer 3.8e-4, the 348-patch gather 3.1e-3. The conclusions above hold
  unchanged against Mitsuba.
* **Against Mitsuba (max_depth 8)** unlimited-depth radiosity carries an
  extra ~4e-4 (the light of paths longer than 8 segments: penumbra's
  unlimited path tracer at 1024 spp is at 7.1e-4 against Mitsuba, its
  max_depth-8 one at 3.3e-4); the hemicube-d8 series (solution limited to
  the same depth) removes it.
* **When to use which.** Radiosity (hemicube, a few hundred to a thousand
  patches, final gather) for diffuse scenes when a medium-quality image is
  wanted fast, or for many views of one scene (the solution is
  view-independent; only the gather is per view). The path tracer for
  high accuracy without bias, for glossy or specular materials (radiosity
  keeps only their diffuse part), and for detailed geometry (the solve
  grows quadratically with the patch count).

Caveats: the machine was shared (1-minute load average 3–7 on 2 cores,
columns load_before/after; the same 3060-patch solve took 63 s in one run
and 82 s in another, with an identical result). All series but hemicube-fg
ran at commit 7e1d47e, hemicube-fg at 1b31eb1 plus the repeatable
--gather-spp (the same radiosity code on newer main, before the rebase onto
the faster triangle test): its 64-spp gather is bit-identical to the
hemicube series' 3060-patch point (relMSE 3.064265e-3 both).
"""


def pt_at(rows, series, key, t, time_key="seconds"):
    """The path tracer's relMSE at t seconds: log-log interpolation between its
    measured spp points; outside them, relMSE ∝ 1/t from the nearest point."""
    pts = [(p[0], p[1]) for p in series_points(rows, series, "path", key, time_key)]
    if not pts:
        return None
    if t <= pts[0][0]:
        return pts[0][1] * pts[0][0] / t
    if t >= pts[-1][0]:
        return pts[-1][1] * pts[-1][0] / t
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if t0 <= t <= t1:
            a = (math.log(t) - math.log(t0)) / (math.log(t1) - math.log(t0))
            return math.exp(math.log(e0) + a * (math.log(e1) - math.log(e0)))


def equal_time(rows):
    """Each radiosity point against the path tracer at the same total seconds."""
    lines = ["## Equal time",
             "",
             "Each radiosity point against the path tracer at the same total seconds (the path tracer's relMSE "
             "interpolated log-log between its spp points). Unlimited-depth radiosity is compared with the "
             "unlimited-depth path tracer against PT∞; the max_depth-8 series with the max_depth-8 path tracer "
             "against Mitsuba. **ratio** = relMSE of the path tracer / relMSE of radiosity: above 1, radiosity "
             "wins at that time. Since other jobs shared the cores unevenly, **ratio CPU** repeats the comparison "
             "in CPU seconds (user + sys, all threads): the radiosity process's whole CPU time (solve and *all* "
             "its renders, so conservative for radiosity) against the path tracer's.",
             "",
             "| series | display | elements | spp | total s | relMSE radiosity | relMSE path tracer | ratio | "
             "CPU s | ratio CPU |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for series in ["hemicube", "rays", "hemicube-sub3", "hemicube-fg", "hemicube-d8"]:
        path, key = ("path-d8", "rel_mse_mitsuba_d8") if series == "hemicube-d8" else ("path-d-1", "rel_mse_pt_unlimited")
        sel = [r for r in rows if r["series"] == series]
        sel.sort(key=lambda r: (r["display"], int(r["elements"] or 0), int(r["spp"])))
        for r in sel:
            t, e = float(r["seconds"]), float(r[key])
            pt = pt_at(rows, path, key, t)
            if pt is None:
                continue
            cpu = float(r["cpu_s"])
            pt_cpu = pt_at(rows, path, key, cpu, "cpu_s")
            lines.append(f"| {series} | {r['display']} | {r['elements']} | {r['spp']} | {t:.2f} | {e:.3e} | "
                         f"{pt:.3e} | {pt / e:.2f} | {cpu:.1f} | {pt_cpu / e:.2f} |")
    return lines


def table(rows, out_dir):
    lines = ["# Radiosity vs path tracing on the Cornell box",
             "",
             "Generated by `python3 -m compare.radiosity` (see its docstring for what is timed and how).",
             "relMSE (ε = 0.01) against **Mitsuba** = `reference/cornell-box.exr` (path tracer, max_depth 8, "
             "4096 spp), against **Mitsuba∞** = `reference/cornell-box-unlimited.exr` (the same at max_depth −1) "
             "and against **PT∞** = penumbra's path tracer at max_depth −1, 8192 spp (radiosity solves "
             "the unlimited-bounce problem, so Mitsuba∞ and PT∞ are its proper targets; the max_depth-8 reference "
             "lacks the light of paths longer than 8 segments). PT∞ and Mitsuba∞ differ by relMSE 1.1e-4, what "
             "their noise (4096 and 8192 spp) predicts; PT∞ has half Mitsuba∞'s noise, so it is the one used for "
             "the equal-time table. Seconds: load + radiosity preprocessing + render, wall clock on a "
             "shared 2-core machine (load average in the CSV).",
             "",
             "| series | display | patches | elements | spp | shots | unshot | solve s | render s | total s | "
             "relMSE Mitsuba | relMSE Mitsuba∞ | relMSE PT∞ |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    order = ["path-d8", "path-d-1", "hemicube", "rays", "hemicube-sub3", "hemicube-d8", "hemicube-fg"]
    for series in order:
        sel = [r for r in rows if r["series"] == series]
        sel.sort(key=lambda r: (r["display"], int(r["elements"] or 0), int(r["spp"])))
        for r in sel:
            unshot = f"{float(r['unshot_fraction']):.1e}" if r["unshot_fraction"] else ""
            lines.append(
                f"| {series} | {r['display']} | {r['patches']} | {r['elements']} | {r['spp']} | {r['shots']} | "
                f"{unshot} | {float(r['solve_s']):.2f} | {float(r['render_s']):.2f} | {float(r['seconds']):.2f} | "
                f"{float(r['rel_mse_mitsuba_d8']):.3e} | {float(r['rel_mse_mitsuba_unlimited']):.3e} | "
                f"{float(r['rel_mse_pt_unlimited']):.3e} |")
    lines += [""] + equal_time(rows) + ["", NOTES]
    lines += ["", "![relMSE against time](radiosity.png)", "", "![progressive refinement](radiosity-progressive.png)", ""]
    with open(os.path.join(out_dir, "radiosity.md"), "w") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--renders-dir", default="/tmp/penumbra-radiosity")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "compare", "results"))
    ap.add_argument("--budget", type=float, default=120.0, help="solve seconds per radiosity run")
    ap.add_argument("--quick", action="store_true", help="a few small configurations only")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.renders_dir, exist_ok=True)
    os.makedirs(args.out_dir, exist_ok=True)
    csv_path = os.path.join(args.renders_dir, "radiosity.csv")
    rows = load_rows(csv_path)
    if not args.plot_only:
        refs = {"mitsuba": MITSUBA_REF, "mitsuba_unlimited": MITSUBA_UNLIMITED_REF, "pt": pt_reference(args.renders_dir)}
        backfill(rows, csv_path, args.renders_dir)
        path_runs(args, rows, refs, csv_path)
        radiosity_runs(args, rows, refs, csv_path)
    with open(os.path.join(args.out_dir, "radiosity.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})
    table(rows, args.out_dir)
    plot(rows, args.out_dir, args.renders_dir)
    print(f"wrote {args.out_dir}/radiosity.md, radiosity.csv, radiosity.png, radiosity-progressive.png")


if __name__ == "__main__":
    main()
