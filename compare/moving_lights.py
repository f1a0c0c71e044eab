"""The README's moving lights: the lecture's three kinds of light as short
Cornell-box sequences (scenes/moving-lights/), each rendered as one
`penumbra render --frames N` and as one process per frame with that frame's
-D values, interleaved (sequence, processes, processes, sequence, ...), for
the path tracer and for radiosity. Prints the Markdown table of the median
wall time per frame of each and their ratio, checks that the path-traced and
camera-only frames equal their single renders bit for bit (and how far the
incrementally updated radiosity frames are from theirs), and with --docs
copies the path-traced previews to docs/moving-lights-*.gif.

    python3 -m compare.moving_lights [--penumbra BIN] [--frames 8] [--repeats 3] [--docs]
"""

import argparse
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from compare.common import REPO, penumbra_binary

SCENES = REPO / "scenes" / "moving-lights"
# name, scene, what the light does, the animated -D values
KINDS = [
    ("stationary", "stationary.xml", "a stationary light (the ceiling's), the viewpoint moving",
     ["cam_x=-0.8:0.8", "cam_y=0.3:-0.1"]),
    ("moving", "moving.xml", "a point light moving on its own, the viewpoint still",
     ["light_x=-0.6:0.6", "light_z=-0.5:0.5"]),
    ("headlamp", "headlamp.xml", "a headlamp: a point light moving with the viewpoint",
     ["cam_x=-0.8:0.8", "cam_y=0.3:-0.1"]),
]
INTEGRATORS = {"path": ["-D", "integrator=path"], "radiosity": ["-D", "integrator=radiosity"]}


def run(binary: Path, args: list[str]) -> tuple[float, str]:
    start = time.monotonic()
    done = subprocess.run([str(binary), *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"penumbra {' '.join(args)}: {done.stderr}")
    return time.monotonic() - start, done.stdout


def frame_defines(summary: str) -> list[list[str]]:
    """The -D values of each frame line of a sequence's summary."""
    frames = []
    for line in summary.splitlines():
        if line.startswith("frame "):
            words = line.split()
            frames.append([w for a, w in zip(words, words[1:]) if a == "-D"])
    return frames


def compare(binary: Path, a: Path, b: Path) -> str:
    done = subprocess.run([str(binary), "compare", str(a), str(b)], capture_output=True, text=True)
    identical = "bit for bit" in subprocess.run([str(binary), "compare", str(a), str(b), "--expect-identical"],
                                                capture_output=True, text=True).stdout
    return "identical" if identical else "relMSE " + done.stdout.split("relMSE")[1].split()[0].rstrip(",")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--penumbra", help="the penumbra binary (see compare.common.penumbra_binary)")
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved runs of each way (median reported)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--docs", action="store_true", help="copy the path-traced previews to docs/")
    args = parser.parse_args(argv)
    binary = penumbra_binary(args.penumbra)
    common = ["--threads", str(args.threads), "-D", "res=96", "-D", "spp=32"]
    rows = []
    with tempfile.TemporaryDirectory(prefix="penumbra-moving-lights-") as tmp:
        tmp = Path(tmp)
        for integrator, integrator_flags in INTEGRATORS.items():
            for name, scene, what, animated in KINDS:
                scene_path = str(SCENES / scene)
                defines = [f for d in animated for f in ("-D", d)] + integrator_flags + common
                seq_out = tmp / f"{name}-{integrator}.exr"
                sequence_args = ["render", scene_path, "--frames", str(args.frames), *defines, "-o", str(seq_out)]
                _, summary = run(binary, sequence_args)  # also warms the file cache
                frames = frame_defines(summary)
                # "built nothing; reused 7 shapes, BVH; radiosity updated (412 shots)" of each frame
                work = [line[line.index("  built ") + 2:line.index("  load ")] for line in summary.splitlines()
                        if line.startswith("frame ")]

                def sequence() -> float:
                    return run(binary, [*sequence_args, "-q"])[0]

                def processes() -> float:
                    total = 0.0
                    for k, values in enumerate(frames):
                        out = tmp / f"{name}-{integrator}-single.{k:04d}.exr"
                        flags = [f for v in values for f in ("-D", v)]
                        total += run(binary, ["render", scene_path, *flags, *common[:2], "-o", str(out), "-q"])[0]
                    return total

                seq_times, proc_times = [], []
                for r in range(args.repeats):
                    order = (sequence, processes) if r % 2 == 0 else (processes, sequence)
                    for way in order:
                        (seq_times if way is sequence else proc_times).append(way())
                checks = [compare(binary, tmp / f"{name}-{integrator}.{k:04d}.exr",
                                  tmp / f"{name}-{integrator}-single.{k:04d}.exr") for k in range(len(frames))]
                identical = sum(c == "identical" for c in checks)
                others = [float(c.split()[1]) for c in checks if c != "identical"]
                n = len(frames)
                a, b = statistics.median(seq_times) / n, statistics.median(proc_times) / n
                equal = f"{identical}/{n}" + (f"; the others within relMSE {max(others):.1e}" if others else "")
                shots = [int(w.split("(")[1].split()[0]) for w in work if "radiosity" in w]
                shot_text = f"{shots[0]}, then {statistics.median(shots[1:]):.0f}" if len(shots) > 1 else "–"
                rows.append((what, integrator, a, b, b / a, equal, shot_text, work[1] if len(work) > 1 else ""))
                print(f"{name} {integrator}: sequence {a:.3f} s/frame, processes {b:.3f} s/frame, "
                      f"ratio {b / a:.2f}; identical {equal}; shots {shot_text}; frame 1: {rows[-1][-1]}", flush=True)
                if args.docs and integrator == "path":
                    shutil.copy(seq_out.with_suffix(".gif"), REPO / "docs" / f"moving-lights-{name}.gif")
    print()
    print("| light | integrator | sequence, s per frame | one process per frame, s per frame | ratio | frames "
          "bit-identical to their single render | radiosity shots: frame 0, then the median frame | frame 1 of "
          "the sequence |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for what, integrator, a, b, ratio, identical, shots, work in rows:
        print(f"| {what} | {integrator} | {a:.3f} | {b:.3f} | {ratio:.2f}× | {identical} | {shots} | {work} |")


if __name__ == "__main__":
    main()
