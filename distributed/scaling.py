#!/usr/bin/env python3
"""Scaling of the Ray driver on this machine: throughput against the number of
workers, the overhead of a task, and the chunk size that keeps it under 5%.

    python3 -m distributed.scaling [--res 128] [--spp 256] [--chunks 2,4,...,256]
        [--workers 1,2] [--repeats 2] [--out compare/results/distributed]

One local Ray instance with as many CPUs as the largest worker count runs
the Cornell box (res², spp samples per pixel, one penumbra thread per task)
cut into chunks of K samples; W workers means at most W tasks in flight
(the driver's --max-in-flight). The machine is shared, so the
configurations (every K for every W, and plain `penumbra render` with 1 and
2 threads) are run round-robin, `--repeats` rounds, and the fastest run of
each kept: all see the same drifting load, and the fastest is the least
disturbed. Timed is the driver's wall time from submitting the first task to
the final merged image (Ray startup excluded: it is paid once per job).

The overhead of a task is fitted on W = 1, where tasks run one after
another: wall(K) = T + n(K)·c with n(K) = spp/K tasks, by least squares over
K, gives c (seconds per task: Ray scheduling, starting penumbra, loading the
scene, writing, shipping and merging the part) and T (the rendering). With
r = T/spp the time of one sample per pixel, the overhead share of a chunk of
K samples is c/(c + K·r), under 5% for K > 19·c/r.

Writes OUT.md (tables, fits, the command) and OUT.json (every measurement;
--report-only rewrites OUT.md from it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

import ray

from compare.common import REPO
from distributed import ray_render

SCENE = REPO / "scenes" / "cornell-box.xml"


def load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


def plain_render_seconds(penumbra: Path, res: int, spp: int, threads: int) -> float:
    """Wall time of one penumbra process rendering the same image (no Ray)."""
    out = Path("/tmp") / f"penumbra-scaling-{os.getpid()}.exr"
    start = time.monotonic()
    subprocess.run([str(penumbra), "render", str(SCENE), "-D", f"res={res}", "--spp", str(spp), "--threads",
                    str(threads), "-o", str(out), "--quiet"], check=True)
    wall = time.monotonic() - start
    for suffix in (".exr", ".png"):
        out.with_suffix(suffix).unlink(missing_ok=True)
    return wall


def least_squares(xs: list[float], ys: list[float]) -> tuple[float, float]:
    """(slope, intercept) of the line through (xs, ys)."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    return slope, my - slope * mx


OVERHEAD_SPP, OVERHEAD_CHUNKS = 64, (2, 8, 32)


def fit_overhead_per_resolution(drive, resolutions: list[int], repeats: int) -> list[tuple[int, float, float]]:
    """(res, c seconds per task, r seconds per spp) fitted on 1 worker at each resolution."""
    fits = []
    for res in resolutions:
        walls = [min(drive(1, k, res, OVERHEAD_SPP)["wall_seconds"] for _ in range(repeats)) for k in OVERHEAD_CHUNKS]
        per_task, work = least_squares([OVERHEAD_SPP / k for k in OVERHEAD_CHUNKS], walls)
        fits.append((res, per_task, work / OVERHEAD_SPP))
        print(f"overhead at {res}²: {per_task * 1e3:.0f} ms per task", flush=True)
    return fits


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--res", type=int, default=128)
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--chunks", default="2,4,8,16,32,64,128,256")
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--overhead-res", default="64,128,256",
                        help="resolutions at which c is fitted on 1 worker (chunks 2, 8, 32 of 64 spp)")
    parser.add_argument("--out", type=Path, default=REPO / "compare" / "results" / "distributed")
    parser.add_argument("--report-only", action="store_true", help="rewrite OUT.md from the measurements in OUT.json")
    args = parser.parse_args()
    json_path = args.out.with_suffix(".json")
    if args.report_only:
        data = json.loads(json_path.read_text())
    else:
        data = measure(args)
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(data, indent=1) + "\n")
    args.out.with_suffix(".md").write_text(report(data))
    print(f"wrote {args.out.with_suffix('.md')} and {json_path}")


def measure(args: argparse.Namespace) -> dict:
    """Runs every configuration; returns the raw measurements (OUT.json)."""
    penumbra = ray_render.find_penumbra(None)
    chunk_sizes = [int(k) for k in args.chunks.split(",")]
    worker_counts = [int(w) for w in args.workers.split(",")]
    load_before = load_average()

    def drive(workers: int, chunk: int, res: int = args.res, spp: int = args.spp) -> dict:
        out = Path("/tmp") / f"penumbra-scaling-{os.getpid()}-{workers}-{chunk}.exr"
        summary = ray_render.main([str(SCENE), "--spp", str(spp), "--chunk", str(chunk), "-D", f"res={res}",
                                   "-o", str(out), "--quiet", "--penumbra", str(penumbra),
                                   "--max-in-flight", str(workers)])
        for suffix in (".exr", ".png"):
            out.with_suffix(suffix).unlink(missing_ok=True)
        assert summary["complete"] and not summary["failure"], summary
        return summary

    most = max(worker_counts)
    init_start = time.monotonic()
    ray.init(address="local", num_cpus=most, include_dashboard=False, log_to_driver=False)
    init_seconds = time.monotonic() - init_start
    # The first job on a fresh instance also starts the worker processes and ships the task function: a cost
    # per job, not per task, reported apart. Two tasks per worker warm every worker.
    first_job = (most, max(1, args.spp // (2 * most)))
    first_job_wall = drive(*first_job)["wall_seconds"]
    runs, plain_runs = [], {t: [] for t in worker_counts}
    for repeat in range(args.repeats):
        for threads in worker_counts:
            plain_runs[threads].append(plain_render_seconds(penumbra, args.res, args.spp, threads))
        for chunk in chunk_sizes:
            for workers in worker_counts:
                s = drive(workers, chunk)
                n = s["chunks_rendered"]
                runs.append({"workers": workers, "chunk": chunk, "tasks": s["chunks"], "repeat": repeat,
                             "wall_s": s["wall_seconds"], "render_s": s["render_seconds"],
                             "task_s": s["task_seconds"], "merge_s": s["merge_seconds"],
                             "penumbra_fixed_ms": (s["process_seconds"] - s["render_seconds"]) / n * 1e3,
                             "ray_in_task_ms": (s["task_seconds"] - s["process_seconds"]) / n * 1e3,
                             "merge_per_task_ms": s["merge_seconds"] / n * 1e3,
                             "mpix_samples_per_s": s["pixel_samples_per_second"] / 1e6})
                print(f"round {repeat + 1}: workers {workers} chunk {chunk:>4}: {s['wall_seconds']:.2f} s, "
                      f"{s['pixel_samples_per_second'] / 1e6:.3f} M/s", flush=True)
    overhead_fits = fit_overhead_per_resolution(drive, [int(r) for r in args.overhead_res.split(",") if r],
                                                args.repeats)
    ray.shutdown()
    return {"command": f"python3 -m distributed.scaling --res {args.res} --spp {args.spp} --chunks {args.chunks} "
                       f"--workers {args.workers} --repeats {args.repeats} --overhead-res {args.overhead_res}",
            "date": time.strftime("%Y-%m-%d"), "res": args.res, "spp": args.spp, "chunks": chunk_sizes,
            "workers": worker_counts, "repeats": args.repeats, "cores": os.cpu_count(),
            "load_before": load_before, "load_after": load_average(),
            "ray_init_s": init_seconds,
            "first_job": {"workers": first_job[0], "chunk": first_job[1], "wall_s": first_job_wall},
            "plain_wall_s": {str(t): walls for t, walls in plain_runs.items()}, "runs": runs,
            "overhead_fits": [{"res": res, "c_s": c, "r_s_per_spp": r} for res, c, r in overhead_fits]}


def round_spread(runs: list[dict]) -> float:
    """The largest relative difference in wall time between rounds of one configuration."""
    walls: dict[tuple[int, int], list[float]] = {}
    for r in runs:
        walls.setdefault((r["workers"], r["chunk"]), []).append(r["wall_s"])
    return max((max(w) / min(w) - 1 for w in walls.values() if len(w) > 1), default=0.0)


def report(data: dict) -> str:
    """The Markdown report of the measurements."""
    chunk_sizes, worker_counts, spp = data["chunks"], data["workers"], data["spp"]
    pixels = data["res"] ** 2
    plain = {int(t): min(walls) for t, walls in data["plain_wall_s"].items()}
    best = {}
    for r in data["runs"]:
        key = (r["workers"], r["chunk"])
        if key not in best or r["wall_s"] < best[key]["wall_s"]:
            best[key] = r
    one = [best[(1, k)] for k in chunk_sizes] if 1 in worker_counts else []
    res = data["res"]
    lines = ["# Distributed rendering with Ray: scaling on this machine", "",
             f"Measured {data['date']} by `{data['command']}` (raw numbers in `distributed.json`; `--report-only` "
             f"rewrites this file from them). Cornell box {res}×{res}, {spp} spp, one penumbra thread per task, "
             f"local Ray instance; fastest of {data['repeats']} round-robin rounds; load average "
             f"{data['load_before']} before, {data['load_after']} after, on {data['cores']} cores shared with other "
             "work. Wall time from the first task's submission to the final merged image; throughput = pixels × "
             "spp / wall.", "",
             "Plain `penumbra render` of the same image (whole process, fastest of the rounds): "
             + ", ".join(f"{t} thread{'s' if t > 1 else ''} {plain[t]:.2f} s "
                         f"({pixels * spp / plain[t] / 1e6:.3f} M pixel samples/s)" for t in worker_counts)
             + ".", "",
             "Per task: *penumbra fixed* = the penumbra process's time outside its render loop (start, scene "
             "load, BVH, writing the part and its PNG); *Ray in task* = the rest of the task (Python, "
             "starting the process, reading the part); *merge* = the driver's `penumbra merge` time per part.", "",
             "| workers | chunk (spp) | tasks | wall (s) | M pixel samples/s | vs plain penumbra, same threads | "
             "penumbra fixed (ms/task) | Ray in task (ms/task) | merge (ms/task) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (workers, chunk), r in sorted(best.items()):
        plain_rate = pixels * spp / plain[workers] / 1e6
        lines.append(f"| {workers} | {chunk} | {r['tasks']} | {r['wall_s']:.2f} | {r['mpix_samples_per_s']:.3f} | "
                     f"{r['mpix_samples_per_s'] / plain_rate:.2f} | {r['penumbra_fixed_ms']:.0f} | "
                     f"{r['ray_in_task_ms']:.0f} | {r['merge_per_task_ms']:.0f} |")
    if len(one) >= 2:
        per_task, work = least_squares([r["tasks"] for r in one], [r["wall_s"] for r in one])
        per_spp = work / spp
        threshold = 19 * per_task / per_spp
        fixed = sum(r["penumbra_fixed_ms"] for r in one) / len(one)
        in_task = sum(r["ray_in_task_ms"] for r in one) / len(one)
        lines += ["", "## Overhead per task", "",
                  f"Fit on 1 worker, wall = T + tasks·c: **c = {per_task * 1e3:.0f} ms per task**, T = {work:.2f} s "
                  f"of rendering (r = {per_spp * 1e3:.1f} ms per sample per pixel of the {res}² image). In the "
                  f"table's terms, c ≈ penumbra fixed ({fixed:.0f} ms) + Ray in task ({in_task:.0f} ms) + the "
                  "driver's merge, when it does not overlap with rendering, + Ray's scheduling.", "",
                  f"Overhead share c/(c + K·r) < 5% for **K > 19·c/r = {threshold:.0f} samples per pixel per task** "
                  f"here (≈ {threshold * per_spp:.1f} s of rendering per task).", ""]
        for r in one:
            share = per_task / (per_task + r["chunk"] * per_spp)
            lines.append(f"- K = {r['chunk']}: overhead share {100 * share:.1f}%")
    first = data["first_job"]
    key = (first["workers"], first["chunk"])
    warm = f", against {best[key]['wall_s']:.2f} s for the same configuration in the rounds" if key in best else ""
    init = f"; `ray.init` of the local instance took {data['ray_init_s']:.1f} s" if "ray_init_s" in data else ""
    lines += ["", "Once per job: the first job on a fresh Ray instance (not in the table), which also starts the "
              f"worker processes and ships the task function, took {first['wall_s']:.2f} s ({first['workers']} "
              f"workers, K = {first['chunk']}){warm}{init}."]
    overhead_fits = [(f["res"], f["c_s"], f["r_s_per_spp"]) for f in data["overhead_fits"]]
    if len(overhead_fits) >= 2:
        c1, c0 = least_squares([res * res for res, _, _ in overhead_fits], [c for _, c, _ in overhead_fits])
        lines += ["", f"c against the image size (1 worker, {OVERHEAD_SPP} spp in chunks of "
                  f"{', '.join(map(str, OVERHEAD_CHUNKS))}; the same fit on other runs, so c at {res}² differs "
                  "from the one above by the run-to-run noise):", "",
                  "| resolution | c (ms per task) | r (ms per spp) | K for < 5% |", "|---|---|---|---|"]
        lines += [f"| {res}² | {c * 1e3:.0f} | {r * 1e3:.1f} | {19 * c / r:.0f} |" for res, c, r in overhead_fits]
        largest, _, r_largest = overhead_fits[-1]
        r_per_pixel = r_largest / (largest * largest)
        lines += ["", f"c ≈ {c0 * 1e3:.0f} ms + {c1 * 1e6:.2f} µs × pixels (least squares): a fixed part (Ray, "
                  "starting penumbra, loading the scene) and a part per pixel (writing, reading and merging the "
                  f"part), against r = {r_per_pixel * 1e6:.2f} µs per pixel per spp at {largest}². Both grow with "
                  "the pixels, so for large images the chunk that keeps the overhead under 5% tends to "
                  f"19 × {c1 * 1e6:.2f} / {r_per_pixel * 1e6:.2f} ≈ {19 * c1 / r_per_pixel:.0f} samples per pixel for "
                  "this scene, and is smaller for scenes that cost more per sample."]
    if {1, 2} <= set(worker_counts):
        k = max(chunk_sizes, key=lambda c: best[(2, c)]["mpix_samples_per_s"])
        speedup = best[(2, k)]["mpix_samples_per_s"] / best[(1, k)]["mpix_samples_per_s"]
        lines += ["", "## Workers", "",
                  f"2 workers against 1 at K = {k}: **{speedup:.2f}×** the throughput; plain penumbra with 2 threads "
                  f"against 1 in the same rounds: {plain[1] / plain[2]:.2f}×. The other work on this machine (see "
                  "the load average) changes the free CPU from run to run: the rounds of one configuration "
                  f"differed by up to {100 * round_spread(data['runs']):.0f}% in wall time, and these ratios carry "
                  "that noise."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
