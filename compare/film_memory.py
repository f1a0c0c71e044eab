"""The film's memory and the cost of resolution (issue 18): peak memory of a
render, the time of writing its EXR and PNG, and the cost of a path at high
resolution and low spp against low resolution and high spp.

    python3 -m compare.film_memory [--penumbra BIN] [--baseline BIN] [--out compare/results/film-memory.md]

For each binary (the one under test, and `--baseline` if given, e.g. a build
of `main`), on penumbra's Cornell box (scenes/cornell-box.xml, box filter,
and the same with `<rfilter type="gaussian"/>`, Mitsuba's default filter):

- peak memory: `/usr/bin/time -v`'s maximum resident set size of a whole
  `penumbra render` process at 1024² and 3840×2160, 1 spp, one thread, box
  and gaussian, and the process's bytes per pixel (the slope between the two
  sizes: the film, the image, the 8-bit image);
- writing: the EXR and the PNG of a 1024² image, as instructions (callgrind,
  every thread) of the 1024² process with the `opengl` integrator without
  its passes (`render_pass`, inclusive), minus the same of the 16² process
  (start-up and loading), and as wall time (the process's `total` minus its
  `render` line, median of interleaved runs);
- per path: callgrind instructions of the passes (`render_pass`,
  inclusive), one thread, of 512² × 1 spp and 128² × 16 spp (the same
  262144 paths), and their ratio (the issue's 1024² × 1 against 256² × 16,
  scaled down 4× so that callgrind takes a minute, not ten; the per-pixel
  costs scale the same), and of the whole processes; and wall time of the
  issue's 1024² × 1 against 256² × 16 (interleaved, medians), render only
  (the CLI's `render` line) and whole process (its `total`).

The machine is shared (other builds run at the same time), so wall times are
noise: runs of the two binaries are interleaved and the medians reported,
and the decisions rest on instruction counts and on the peak memory, which
load does not change. Needs valgrind and /usr/bin/time.
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
from pathlib import Path

from compare import common

SCENE = common.REPO / "scenes" / "cornell-box.xml"
RSS_RE = re.compile(r"Maximum resident set size \(kbytes\): (\d+)")
FAULTS_RE = re.compile(r"Minor \(reclaiming a frame\) page faults: (\d+)")
TIME_RE = re.compile(r"render\s+([\d.]+)\s*s\s*\|\s*total\s+([\d.]+)\s*s")
COLLECTED_RE = re.compile(r"Collected : (\d+)")


def scene_of(width, height, directory, rfilter="box"):
    """The Cornell box at width × height (its `res` is square) with
    reconstruction filter `rfilter`, written into `directory`."""
    text = SCENE.read_text()
    text = text.replace('name="width" value="$res"', f'name="width" value="{width}"')
    text = text.replace('name="height" value="$res"', f'name="height" value="{height}"')
    assert '<rfilter type="box"/>' in text
    text = text.replace('<rfilter type="box"/>', f'<rfilter type="{rfilter}"/>')
    path = Path(directory) / f"cornell-{width}x{height}-{rfilter}.xml"
    path.write_text(text)
    return path


def render_args(binary, scene, spp, out, extra=()):
    return [str(binary), "render", str(scene), "--spp", str(spp), "--threads", "1", "-o", str(out), *extra]


def peak_rss_mb(binary, scene, out):
    """Peak resident memory (MB) of one render process, 1 spp."""
    run = subprocess.run(["/usr/bin/time", "-v", *render_args(binary, scene, 1, out, ["-q"])],
                         capture_output=True, text=True, check=True)
    return int(RSS_RE.search(run.stderr).group(1)) / 1024


def faults_and_seconds(binary, scene, spp, out):
    """Minor page faults of a render process (each a fresh page the kernel
    zeroes, which instruction counts do not see) and its `render` and
    `total` seconds."""
    run = subprocess.run(["/usr/bin/time", "-v", *render_args(binary, scene, spp, out)],
                         capture_output=True, text=True, check=True)
    render, total = map(float, TIME_RE.search(run.stdout + run.stderr).groups())
    return int(FAULTS_RE.search(run.stderr).group(1)), render, total


def instructions(binary, scene, spp, out, extra=(), directory=None):
    """Callgrind instructions of a whole render process (every thread) and of
    its passes (`penumbra::render::render_pass`, inclusive): (total, render)."""
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        profile = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile}",
                        *render_args(binary, scene, spp, out, ["-q", *extra])],
                       capture_output=True, text=True, check=True)
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(profile)],
                                   capture_output=True, text=True, check=True).stdout
    total = int(re.search(r"([\d,]+) \(100\.0%\)\s+PROGRAM TOTALS", annotated).group(1).replace(",", ""))
    render = re.search(r"^\s*([\d,]+) \([\d. ]+%\)\s+\S*:penumbra::render::render_pass(?:_in)? ", annotated, re.M)
    return total, int(render.group(1).replace(",", ""))


def write_seconds(binary, scene, out):
    """Seconds between the end of the render and the end of the run (writing the files)."""
    run = subprocess.run(render_args(binary, scene, 1, out, ["--integrator", "opengl"]),
                         capture_output=True, text=True, check=True)
    render, total = map(float, TIME_RE.search(run.stdout + run.stderr).groups())
    return total - render


def write_instructions(binary, big, small, out):
    """Instructions of writing the EXR and PNG of `big`: its `opengl`
    process without its passes, minus the same of `small` (the start-up and
    the scene's loading, which are the same)."""
    big_total, big_render = instructions(binary, big, 1, out, ["--integrator", "opengl"])
    small_total, small_render = instructions(binary, small, 1, out, ["--integrator", "opengl"])
    return (big_total - big_render) - (small_total - small_render)


def measure(binary, tmp, repeats):
    s1024 = scene_of(1024, 1024, tmp)
    s4k = scene_of(3840, 2160, tmp)
    s512 = scene_of(512, 512, tmp)
    s128 = scene_of(128, 128, tmp)
    s16 = scene_of(16, 16, tmp)
    out = Path(tmp) / "out.exr"
    row = {"binary": str(binary)}
    row["rss_1024"] = peak_rss_mb(binary, s1024, out)
    row["rss_4k"] = peak_rss_mb(binary, s4k, out)
    row["rss_1024_gaussian"] = peak_rss_mb(binary, scene_of(1024, 1024, tmp, "gaussian"), out)
    row["rss_4k_gaussian"] = peak_rss_mb(binary, scene_of(3840, 2160, tmp, "gaussian"), out)
    row["write_instructions"] = write_instructions(binary, s1024, s16, out)
    row["write_seconds"] = [write_seconds(binary, s1024, out) for _ in range(repeats)]
    row["paths_512x1"] = instructions(binary, s512, 1, out)
    row["paths_128x16"] = instructions(binary, s128, 16, out)
    row["faults"] = {}
    row["render_seconds"] = {"1024x1": [], "256x16": []}
    row["total_seconds"] = {"1024x1": [], "256x16": []}
    return row


def per_pixel_bytes(small_mb, big_mb):
    """Bytes per pixel of a process: the slope of its peak memory from 1024² to 3840×2160."""
    return (big_mb - small_mb) * 2**20 / (3840 * 2160 - 1024 * 1024)


def wall_ratio(row, key):
    """Median 1024²×1 over median 256²×16 of the wall times `key`."""
    return statistics.median(row[key]["1024x1"]) / statistics.median(row[key]["256x16"])


def report(rows):
    lines = [
        "# The film's memory and the cost of resolution (issue 18)",
        "",
        "`python3 -m compare.film_memory` on penumbra's Cornell box (box filter; for memory also gaussian), one thread. Peak memory:",
        "`/usr/bin/time -v` (load does not change it). Instructions: callgrind, every thread. Writing: the",
        "1024² `opengl` process without its passes minus the 16² one (instructions), and the process's",
        "`total` minus `render` (wall, median of interleaved runs on the shared 2-core machine: noise).",
        "Per path: the passes (`render_pass`) of 512²×1 spp and 128²×16 spp, the same 262144 paths, and",
        "in brackets the whole processes (with their EXR and PNG). Page faults and render wall time (median",
        "of interleaved runs, noise) of the issue's 1024²×1 spp and 256²×16 spp, render only and (in",
        "brackets) the whole process. Bytes per pixel: the slope of the peak memory from 1024² to",
        "3840×2160 (the film, the linear image, the 8-bit image).",
        "",
        "| binary | peak RSS 1024² box / gaussian | peak RSS 3840×2160 box / gaussian "
        "| process bytes per pixel box / gaussian |",
        "|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['rss_1024']:.0f} / {r['rss_1024_gaussian']:.0f} MB "
            f"| {r['rss_4k']:.0f} / {r['rss_4k_gaussian']:.0f} MB "
            f"| {per_pixel_bytes(r['rss_1024'], r['rss_4k']):.0f} / "
            f"{per_pixel_bytes(r['rss_1024_gaussian'], r['rss_4k_gaussian']):.0f} |")
    lines += [
        "",
        "| binary | writing 1024² EXR+PNG "
        "| writing (wall, median) | passes 512²×1 spp | passes 128²×16 spp | ratio (whole processes) "
        "| page faults 1024²×1 / 256²×16 | render wall 1024²×1 / 256²×16 (whole processes) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        (total_a, render_a), (total_b, render_b) = r["paths_512x1"], r["paths_128x16"]
        lines.append(
            f"| {r['name']} | {r['write_instructions'] / 1e9:.3f} G "
            f"| {statistics.median(r['write_seconds']):.2f} s | {render_a / 1e9:.3f} G | {render_b / 1e9:.3f} G "
            f"| {render_a / render_b:.3f} ({total_a / total_b:.3f}) "
            f"| {r['faults']['1024x1']} / {r['faults']['256x16']} "
            f"| {wall_ratio(r, 'render_seconds'):.3f} ({wall_ratio(r, 'total_seconds'):.3f}) |")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--penumbra", help="the binary under test (default: compare.common.penumbra_binary)")
    parser.add_argument("--baseline", help="a second binary (e.g. a build of main), measured interleaved")
    parser.add_argument("--repeats", type=int, default=3, help="wall-time runs of the writing per binary")
    parser.add_argument("--out", type=Path, help="write the Markdown table here (default: print it)")
    args = parser.parse_args()
    binaries = [("this build", common.penumbra_binary(args.penumbra))]
    if args.baseline:
        binaries.insert(0, ("baseline", common.penumbra_binary(args.baseline)))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, binary in binaries:
            row = measure(binary, tmp, 0)
            row["name"] = name
            rows.append(row)
        # Wall times interleaved: A, B, A, B, ...
        out = Path(tmp) / "out.exr"
        shapes = {"1024x1": (scene_of(1024, 1024, tmp), 1), "256x16": (scene_of(256, 256, tmp), 16)}
        for _ in range(args.repeats):
            for row in rows:
                binary = Path(row["binary"])
                row["write_seconds"].append(write_seconds(binary, scene_of(1024, 1024, tmp), out))
                for shape, (scene, spp) in shapes.items():
                    row["faults"][shape], render, total = faults_and_seconds(binary, scene, spp, out)
                    row["render_seconds"][shape].append(render)
                    row["total_seconds"][shape].append(total)
    text = report(rows)
    if args.out:
        args.out.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    os.environ.setdefault("PENUMBRA_IN_PROCESS", "0")
    main()
