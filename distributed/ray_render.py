#!/usr/bin/env python3
"""Render a penumbra scene with Ray: one task per sample range, merged exactly.

    python3 -m distributed.ray_render SCENE.xml --spp N --chunk K [-o OUT.exr]
        [--address ADDR] [--workers W] [--time-budget S] [-D name=value ...]
        [--seed S] [--sampler independent|ldsampler] [--threads-per-task T]
        [--ship [--assets DIR]] [--max-retries R] [--aov variance]
        [--frames F]

The render's N samples per pixel are cut into chunks [0, K), [K, 2K), ... and
each chunk is one Ray task that runs `penumbra render SCENE --samples A..B`
and returns the part file it wrote (an EXR with the exact per-pixel sums).
Parts are merged as they arrive with `penumbra merge`, whose integer sums
make the result independent of the order and grouping of the parts: the
final image equals the one-machine `penumbra render SCENE --spp N` bit for
bit (same seed, sampler, -D values).

With --frames F (and -D name=A:B, as for `penumbra render --frames`), every
frame's chunks are tasks too (frame k's run `penumbra render --frames F
--frame-range k..k+1 --samples A..B`, which interpolates the -D values
itself), all submitted at once and merged per frame into OUT.000k.exr: frame
k equals frame k of the one-machine `penumbra render --frames F` (and its
single render) bit for bit. No animated preview is made here.

Where the tasks find penumbra and the scene:
  * shared filesystem (default): the binary and the scene are used at the
    absolute paths given here, so they must exist at those paths on every
    node (the same machine, or NFS / a shared volume mounted alike);
  * --ship: the binary and the scene's asset folder (--assets, default the
    scene's folder; give the folder that holds the scene and everything it
    references, e.g. ../shared for its scenes/ and meshes/) are packed into
    Ray's runtime_env working_dir, uploaded once to the cluster (at most
    512 MiB zipped) and unpacked on each node; the binary must run on the
    nodes (same OS and CPU architecture).

Failed tasks are retried (--max-retries, default 3): a worker or node that
dies mid-task, or a penumbra killed by a signal, is run again; a penumbra
that rejects its input is not (the error would repeat), and the render stops
with its message. With --time-budget S every task renders only until S
seconds after the tasks were submitted (penumbra's own --time-budget), tasks that would
start later return at once, and the image of the samples done is written:
each pixel is the mean of the samples it has (an unbiased estimate).

A private local Ray instance by default (`ray.init(address="local")`, with
--workers W CPUs, default all); --address ADDR joins a running cluster (`ray start --head` on one node, `ray start --address
HEAD:6379` on the others; see the README). Prints a line per finished task
and, at the end, the throughput and the per-task overhead.

For tests, --fail-once I makes the first attempt of chunk I kill its worker
process (as a crashed machine would), to exercise the retry.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ray

from compare.common import penumbra_binary

# penumbra's summary line with the render time: "time load X s | BVH Y s (...) | render Z s | total T s".
RENDER_SECONDS = re.compile(r"\| render ([0-9.]+) s \| total ([0-9.]+) s")


class RenderError(Exception):
    """penumbra refused its input or failed for good: retrying cannot help."""


class TransientRenderError(Exception):
    """penumbra was killed (by a signal, e.g. the out-of-memory killer): worth retrying."""


@ray.remote(num_cpus=0)
class Ledger:
    """Counts the attempts of each chunk (so retries can be reported) and
    injects the test failure: lives in its own process, so it survives the
    workers it tells to die."""

    def __init__(self, fail_once: int | None):
        self.fail_once = fail_once
        self.attempts: dict[int, int] = {}

    def begin(self, index: int) -> tuple[int, bool]:
        """Registers an attempt at chunk `index`; returns (attempt number, whether it must fail)."""
        self.attempts[index] = self.attempts.get(index, 0) + 1
        attempt = self.attempts[index]
        return attempt, index == self.fail_once and attempt == 1

    def retries(self) -> int:
        return sum(n - 1 for n in self.attempts.values())


def _die_with_parent() -> None:
    """Linux: kill penumbra if the worker running it dies (a cancelled or crashed task leaves no orphan)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def render_chunk(spec: dict, ledger) -> dict:
    """The body of one Ray task: renders samples [start, end) and returns the part's bytes."""
    import socket

    task_start = time.time()
    attempt, must_fail = ray.get(ledger.begin.remote(spec["index"]))
    if must_fail:
        os._exit(17)  # the worker process dies, as on a crashed node: Ray retries the task
    binary = os.path.abspath(spec["binary"])
    if not os.access(binary, os.X_OK):
        os.chmod(binary, 0o755)  # runtime_env packages may not keep the executable bit
    result = {"index": spec["index"], "start": spec["start"], "end": spec["end"], "attempt": attempt}
    result.update(node=ray.get_runtime_context().get_node_id(), host=socket.gethostname(), pid=os.getpid())
    budget = None
    if spec["deadline"] is not None:
        budget = spec["deadline"] - time.time()
        if budget <= 0:
            return {**result, "part": None, "task_seconds": time.time() - task_start, "render_seconds": 0.0}
    with tempfile.TemporaryDirectory(prefix="penumbra-chunk-") as workdir:
        command = [binary, "render", os.path.abspath(spec["scene"]), *spec["flags"]]
        command += ["--samples", f"{spec['start']}..{spec['end']}", "-o", os.path.join(workdir, "part.exr")]
        # A frame of a sequence is written as part.000k.exr (penumbra names the frames).
        part_path = os.path.join(workdir, frame_name("part.exr", spec["frame"], spec["frames"]))
        command += ["--threads", str(spec["threads"])]
        if budget is not None:
            command += ["--time-budget", f"{budget:.3f}"]
        process_start = time.time()
        process = subprocess.run(command, capture_output=True, text=True, preexec_fn=_die_with_parent)
        process_seconds = time.time() - process_start
        if process.returncode != 0:
            message = f"chunk {spec['start']}..{spec['end']} on {socket.gethostname()}: penumbra exited with " \
                f"{process.returncode}: {process.stderr.strip()}"
            if process.returncode < 0 or process.returncode == 130:
                raise TransientRenderError(message)
            raise RenderError(message)
        with open(part_path, "rb") as f:
            part = f.read()
    timing = RENDER_SECONDS.search(process.stdout)
    render_seconds = float(timing.group(1)) if timing else float("nan")
    samples = re.search(r"samples (\d+)\.\.(\d+)", process.stdout)
    done_end = int(samples.group(2)) if samples else spec["end"]
    size = re.search(r"resolution +(\d+)×(\d+)", process.stdout)
    pixels = int(size.group(1)) * int(size.group(2)) if size else 0
    return {**result, "part": part, "done_end": done_end, "pixels": pixels, "render_seconds": render_seconds,
            "process_seconds": process_seconds, "task_seconds": time.time() - task_start}


def frame_name(name: str | Path, frame: int | None, frames: int | None) -> str:
    """penumbra's name of frame `frame` of `frames` for output `name`: OUT.exr -> OUT.000k.exr (4 digits, more
    for 10^4 frames or more); `name` itself outside a sequence."""
    if frame is None:
        return str(name)
    stem, dot, ext = str(name).rpartition(".")
    digits = max(4, len(str(frames - 1)))
    return f"{stem}.{frame:0{digits}d}.{ext}" if dot else f"{name}.{frame:0{digits}d}"


def sample_chunks(spp: int, chunk: int) -> list[tuple[int, int]]:
    """[0, K), [K, 2K), ..., the last one shorter if K does not divide N."""
    return [(a, min(a + chunk, spp)) for a in range(0, spp, chunk)]


def find_penumbra(given: str | None) -> Path:
    """--penumbra, $PENUMBRA, or this checkout's release or ci build (compare.common.penumbra_binary);
    stops with a message if there is none."""
    return penumbra_binary(given)


def stage_assets(binary: Path, scene: Path, assets: Path, staging: Path) -> tuple[dict, str, str]:
    """Packs the binary and the asset folder into `staging` for Ray's
    runtime_env working_dir; returns (runtime_env, binary and scene paths
    relative to it, which the tasks resolve in their working directory)."""
    try:
        scene_inside = scene.relative_to(assets)
    except ValueError:
        sys.exit(f"error: the scene {scene} is not inside --assets {assets}")
    staging.mkdir(parents=True, exist_ok=True)
    shutil.copy2(binary, staging / "penumbra")
    shutil.copytree(assets, staging / "assets", dirs_exist_ok=True)
    return {"working_dir": str(staging)}, "penumbra", str(Path("assets") / scene_inside)


class IncrementalMerge:
    """Merges arriving parts into a running merged part (`penumbra merge
    RUNNING NEW... --part RUNNING`), which also refreshes OUT.exr/.png as a
    preview. The parts that arrived since the last merge go in one call, at
    most every --merge-every seconds, so merging keeps up however fast parts
    come and costs about one part read per part. Exact: the running merge
    equals the merge of all parts at once, in any order."""

    def __init__(self, binary: Path, parts_dir: Path, output: Path, keep_parts: bool):
        self.binary, self.parts_dir, self.output, self.keep_parts = binary, parts_dir, output, keep_parts
        self.running = parts_dir / "merged.part.exr"
        self.count = 0
        self.seconds = 0.0

    def merge(self, inputs: list[Path], extra: list[str]) -> subprocess.CompletedProcess:
        start = time.monotonic()
        command = [str(self.binary), "merge", *map(str, inputs), "-o", str(self.output), "--quiet", *extra]
        process = subprocess.run(command, capture_output=True, text=True)
        self.seconds += time.monotonic() - start
        return process

    def add(self, parts: list[Path]) -> None:
        inputs = ([self.running] if self.count else []) + parts
        staged = self.parts_dir / "merged.next.part.exr"
        process = self.merge(inputs, ["--allow-gaps", "--part", str(staged)])
        if process.returncode != 0:
            raise RenderError(f"merging {', '.join(map(str, parts))}: {process.stderr.strip()}")
        os.replace(staged, self.running)
        if not self.keep_parts:
            for part in parts:
                part.unlink()
        self.count += len(parts)

    def finish(self, spp: int | None, aov: list[str]) -> str:
        """The final image: complete over 0..spp (spp None: of the samples done)."""
        extra = ["--spp", str(spp)] if spp is not None else ["--allow-gaps"]
        for name in aov:
            extra += ["--aov", name]
        process = self.merge([self.running], extra)
        if process.returncode != 0:
            raise RenderError(f"final merge: {process.stderr.strip()}")
        return process.stderr


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="See the module docstring and README.md, 'Rendering on many machines'.")
    parser.add_argument("scene", type=Path, help="the scene (Mitsuba 3 XML)")
    parser.add_argument("--spp", type=int, required=True, help="samples per pixel of the whole render")
    parser.add_argument("--chunk", type=int, required=True, help="samples per pixel of one task")
    parser.add_argument("-o", "--output", type=Path, help="output EXR (PNG beside it); default SCENE.exr here")
    parser.add_argument("--address", help="Ray cluster address (e.g. HEAD:6379 or auto); default: a local instance")
    parser.add_argument("--workers", type=int, help="local instance only: CPUs Ray may use (default: all)")
    parser.add_argument("--time-budget", type=float, help="stop after this many seconds and write the samples done")
    parser.add_argument("-D", dest="define", action="append", default=[], metavar="NAME=VALUE",
                        help="scene parameter, as for penumbra render")
    parser.add_argument("--seed", type=int, help="sampler seed (default: the scene's)")
    parser.add_argument("--sampler", choices=["independent", "ldsampler"], help="sampler (default: the scene's)")
    parser.add_argument("--integrator", help="integrator override, as for penumbra render")
    parser.add_argument("--threads-per-task", type=int, default=1,
                        help="penumbra threads (and Ray CPUs) per task (default 1)")
    parser.add_argument("--penumbra", help="the penumbra binary (default $PENUMBRA, else target/release/penumbra, "
                                           "else target/ci/penumbra)")
    parser.add_argument("--ship", action="store_true",
                        help="ship the binary and --assets to the nodes in Ray's runtime_env (no shared filesystem)")
    parser.add_argument("--assets", type=Path, help="with --ship: the folder to ship (default: the scene's folder)")
    parser.add_argument("--max-retries", type=int, default=3, help="retries of a failed task (default 3)")
    parser.add_argument("--max-in-flight", type=int, metavar="M",
                        help="submit at most M tasks at a time (default: all at once, Ray queues them)")
    parser.add_argument("--merge-every", type=float, default=2.0, metavar="SECONDS",
                        help="merge the parts that arrived (and refresh OUT.exr) at most this often (default 2; "
                             "0: each as it arrives)")
    parser.add_argument("--aov", action="append", default=[], choices=["variance"],
                        help="also write OUT.variance.exr")
    parser.add_argument("--parts-dir", type=Path,
                        help="keep the parts and the running merge (merged.part.exr) here (default: a temporary "
                             "folder, parts deleted once merged)")
    parser.add_argument("--fail-once", type=int, metavar="CHUNK", help=argparse.SUPPRESS)
    parser.add_argument("--frames", type=int, metavar="F",
                        help="render F frames of a sequence (-D name=A:B, as for penumbra render --frames), each "
                             "merged into OUT.000k.exr")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    if args.spp < 1 or args.chunk < 1:
        parser.error("--spp and --chunk must be at least 1")
    if args.frames is not None and args.frames < 1:
        parser.error(f"--frames must be at least 1, got {args.frames}")
    if args.time_budget is not None and not args.time_budget > 0:
        parser.error("--time-budget must be a positive number of seconds")
    if args.threads_per_task < 1:
        parser.error("--threads-per-task must be at least 1")
    if args.max_in_flight is not None and args.max_in_flight < 1:
        parser.error("--max-in-flight must be at least 1")
    if args.assets and not args.ship:
        parser.error("--assets goes with --ship")
    if args.address and args.workers:
        parser.error("--workers sets up a local instance; a cluster given by --address has its own")
    return args


def main(argv: list[str] | None = None) -> dict:
    """Runs the render; returns its summary (also printed). Uses the running
    Ray instance if there is one (tests), else starts or joins one."""
    args = parse_args(argv)
    binary = find_penumbra(args.penumbra)
    scene = args.scene.resolve()
    if not scene.is_file():
        sys.exit(f"error: the scene {args.scene} does not exist")
    output = (args.output or Path(scene.stem + ".exr")).resolve()
    flags = [f for d in args.define for f in ("-D", d)]
    for name in ("seed", "sampler", "integrator"):
        if getattr(args, name) is not None:
            flags += [f"--{name}", str(getattr(args, name))]

    if __name__ != "__main__":
        # Imported (e.g. by a test): Ray must pickle the task by value, as workers cannot import this module.
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    started_ray = not ray.is_initialized()
    if args.ship and not started_ray:
        sys.exit("error: --ship packs a runtime_env for the whole Ray job, so the driver must start or join Ray "
                 "itself (call it before ray.init, or run it as a script)")
    with tempfile.TemporaryDirectory(prefix="penumbra-ray-") as temporary:
        parts_dir = args.parts_dir or Path(temporary) / "parts"
        parts_dir.mkdir(parents=True, exist_ok=True)
        runtime_env, task_binary, task_scene = None, str(binary), str(scene)
        if args.ship:
            runtime_env, task_binary, task_scene = stage_assets(
                binary, scene, (args.assets or scene.parent).resolve(), Path(temporary) / "ship")
        if started_ray:
            # Without --address: a private local instance (address="local"), even if `ray start` runs here.
            ray.init(address=args.address or "local", num_cpus=None if args.address else args.workers,
                     runtime_env=runtime_env, include_dashboard=False, log_to_driver=False)
        try:
            workers = max(1, int(ray.cluster_resources().get("CPU", 1)) // args.threads_per_task)
            workers = min(workers, args.max_in_flight or workers)
            summary = run(args, binary, task_binary, task_scene, flags, parts_dir, output, workers)
        finally:
            if started_ray:
                ray.shutdown()
    return summary


def run(args, binary: Path, task_binary: str, task_scene: str, flags: list[str], parts_dir: Path, output: Path,
        workers: int) -> dict:
    """Submits the chunks, merges the parts as they arrive, writes the image; returns the summary."""
    frames = list(range(args.frames)) if args.frames else [None]
    chunks = [(frame, a, b) for frame in frames for a, b in sample_chunks(args.spp, args.chunk)]
    ledger = Ledger.remote(args.fail_once)
    ray.get(ledger.retries.remote())  # its process is up: its start-up is the job's, not the first task's
    task = ray.remote(render_chunk).options(
        num_cpus=args.threads_per_task, max_retries=args.max_retries, retry_exceptions=[TransientRenderError])
    start = time.monotonic()
    deadline = time.time() + args.time_budget if args.time_budget else None
    def frame_flags(frame: int | None) -> list[str]:
        return [] if frame is None else ["--frames", str(args.frames), "--frame-range", f"{frame}..{frame + 1}"]

    waiting = [{"index": index, "start": a, "end": b, "binary": task_binary, "scene": task_scene,
                "flags": flags + frame_flags(frame), "frame": frame, "frames": args.frames,
                "threads": args.threads_per_task, "deadline": deadline} for index, (frame, a, b) in enumerate(chunks)]
    waiting.reverse()
    pending = {}

    def submit() -> None:
        """Keeps --max-in-flight tasks submitted (all, by default); none after the deadline."""
        if deadline is not None and time.time() >= deadline:
            waiting.clear()
        while waiting and (args.max_in_flight is None or len(pending) < args.max_in_flight):
            spec = waiting.pop()
            pending[task.remote(spec, ledger)] = (spec["frame"], spec["start"], spec["end"])

    submit()
    def merger_of(frame: int | None) -> IncrementalMerge:
        directory = parts_dir if frame is None else parts_dir / f"frame-{frame}"
        directory.mkdir(parents=True, exist_ok=True)
        out = Path(frame_name(output, frame, args.frames))
        return IncrementalMerge(binary, directory, out, keep_parts=args.parts_dir is not None)

    mergers = {frame: merger_of(frame) for frame in frames}
    results, failure = [], None
    samples_done, merged_parts = {frame: 0 for frame in frames}, 0
    arrived, last_merge = [], time.monotonic()
    while (pending or arrived) and failure is None:
        ready = []
        if pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
            if ready:  # and whatever else is done by now
                ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0)
        for ref in ready:
            frame, a, b = pending.pop(ref)
            try:
                result = ray.get(ref)
            except Exception as e:  # a RenderError, or a worker that died more often than --max-retries
                failure = f"chunk {a}..{b} failed: {getattr(e, 'cause', None) or e}"
                break
            result["frame"] = frame
            results.append(result)
            if result["part"] is None:
                continue
            part_path = mergers[frame].parts_dir / f"part-{a}-{b}.exr"
            part_path.write_bytes(result["part"])
            result["part"] = None  # the bytes are on disk now
            arrived.append((part_path, result))
        if failure is None:
            submit()
        if arrived and (not pending or failure or time.monotonic() - last_merge >= args.merge_every):
            try:
                for frame in frames:
                    parts = [path for path, result in arrived if result["frame"] == frame]
                    if parts:
                        mergers[frame].add(parts)
            except RenderError as e:
                failure = str(e)
                break
            last_merge = time.monotonic()
            for _, result in arrived:
                frame, a, b = result["frame"], result["start"], result["end"]
                samples_done[frame] += result["done_end"] - a
                merged_parts += 1
                if not args.quiet:
                    note = "" if result["done_end"] == b else f" (stopped at {result['done_end']}: time budget)"
                    what = f"samples {a}..{b}" if frame is None else f"frame {frame} samples {a}..{b}"
                    print(f"[{merged_parts:>{len(str(len(chunks)))}}/{len(chunks)}] {what}{note} on "
                          f"{result['host']} pid {result['pid']} attempt {result['attempt']}: task "
                          f"{result['task_seconds']:.2f} s, render {result['render_seconds']:.2f} s; "
                          f"{samples_done[frame]}/{args.spp} spp merged after {last_merge - start:.1f} s", flush=True)
            arrived = []
    for ref in pending:
        ray.cancel(ref, force=True)
    complete = failure is None and all(done == args.spp for done in samples_done.values())
    if all(m.count for m in mergers.values()):
        try:
            for merger in mergers.values():
                merger.finish(args.spp if complete else None, args.aov)
        except RenderError as e:
            failure, complete = str(e), False
    elif failure is None:
        failure = "no samples were rendered (a time budget shorter than the start of the first task?)"
    total_samples = sum(samples_done.values())
    merge_seconds = sum(m.seconds for m in mergers.values())
    written = str(output) if args.frames is None else \
        f"{frame_name(output, 0, args.frames)} .. {frame_name(output, args.frames - 1, args.frames)}"
    wall = time.monotonic() - start
    retries = ray.get(ledger.retries.remote())
    rendered = [r for r in results if r.get("done_end", r["start"]) > r["start"]]
    task_seconds = sum(r["task_seconds"] for r in rendered)
    render_seconds = sum(r["render_seconds"] for r in rendered)
    process_seconds = sum(r["process_seconds"] for r in rendered)
    pixel_count = max((r["pixels"] for r in rendered), default=0)
    summary = {
        "output": str(output), "spp": args.spp, "chunk": args.chunk, "chunks": len(chunks),
        "chunks_rendered": len(rendered), "samples_done": total_samples, "complete": complete, "retries": retries,
        "workers": workers, "wall_seconds": wall, "task_seconds": task_seconds, "render_seconds": render_seconds,
        "process_seconds": process_seconds, "merge_seconds": merge_seconds, "frames": args.frames,
        "overhead_per_task_seconds": (task_seconds - render_seconds) / len(rendered) if rendered else 0.0,
        "pixel_samples_per_second": pixel_count * total_samples / wall if wall > 0 else 0.0,
        "failure": failure,
    }
    if any(m.count for m in mergers.values()) and (not args.quiet or failure):
        spp = args.spp * len(frames)
        print(f"wrote       {written} ({'complete' if complete else 'INCOMPLETE'}: {total_samples} of {spp} spp "
              f"in {len(rendered)} tasks, {retries} retried attempts)")
        print(f"time        {wall:.2f} s wall on {workers} workers; tasks {task_seconds:.2f} s, of which penumbra "
              f"rendering {render_seconds:.2f} s; merging {merge_seconds:.2f} s")
        print(f"throughput  {summary['pixel_samples_per_second'] / 1e6:.3f} M pixel samples/s; overhead "
              f"{summary['overhead_per_task_seconds'] * 1e3:.0f} ms per task (start, load, write, outside render)")
        if not complete and failure is None:
            print("note        stopped at the time budget: each pixel is the mean of the samples it has")
    if failure:
        print(f"error: {failure}", file=sys.stderr)
    return summary


if __name__ == "__main__":
    sys.exit(1 if main()["failure"] else 0)
