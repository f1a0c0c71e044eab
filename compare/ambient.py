#!/usr/bin/env python3
"""Error against run time of the path tracer's ambient approximation.

Renders the Cornell box with max_depth 2, 3, 4, 6, 8 with and without
`ambient = auto`, and with max_depth = -1, and measures each render's time
and relMSE against the Mitsuba reference (unlimited depth, 4096 spp).
Timing: penumbra's own render time (the `render` figure of its summary; the
ambient pre-pass is in `load`), plus the whole-process wall time.

    python3 -m compare.ambient [--spp 64] [--out compare/results/ambient.md]

Needs only penumbra (compare.common.penumbra_binary()), not Mitsuba.
"""
import argparse
import os
import re
import subprocess
import tempfile
import time

from compare import common
from compare.penumbra_run import TIME_RE

ROOT = str(common.REPO)
SCENE = os.path.join(ROOT, "scenes", "cornell-box.xml")
REFERENCE = os.path.join(ROOT, "reference", "cornell-box-unlimited.exr")


def render(scene_text, max_depth, spp, seed, workdir):
    path = os.path.join(workdir, "scene.xml")
    with open(path, "w") as f:
        f.write(scene_text)
    out = os.path.join(workdir, "out.exr")
    cmd = [common.default_penumbra(), "render", path, "-o", out, "--spp", str(spp), "--seed", str(seed),
           "-D", f"max_depth={max_depth}", "--reference", REFERENCE]
    start = time.perf_counter()
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - start
    timing = TIME_RE.search(text)
    error = re.search(r"relMSE ([0-9.eE+-]+)", text)
    return {"load": float(timing.group(1)), "render": float(timing.group(3)), "wall": wall,
            "rel_mse": float(error.group(1))}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=os.path.join(ROOT, "compare", "results", "ambient.md"))
    args = parser.parse_args()
    common.default_penumbra()  # stops with a message if there is no binary
    base = open(SCENE).read()
    anchor = '<integer name="max_depth" value="$max_depth"/>'
    with_auto = base.replace(anchor, anchor + '<string name="ambient" value="auto"/>')
    rows = []
    with tempfile.TemporaryDirectory() as workdir:
        for depth in [2, 3, 4, 6, 8]:
            plain = render(base, depth, args.spp, args.seed, workdir)
            auto = render(with_auto, depth, args.spp, args.seed, workdir)
            rows.append((depth, plain, auto))
            print(f"max_depth {depth}: plain relMSE {plain['rel_mse']:.3e} in {plain['render']:.2f} s, "
                  f"ambient=auto {auto['rel_mse']:.3e} in {auto['render']:.2f} s (+{auto['load']:.3f} s pre-pass)")
        unlimited = render(base, -1, args.spp, args.seed, workdir)
        print(f"max_depth -1: relMSE {unlimited['rel_mse']:.3e} in {unlimited['render']:.2f} s")
    lines = [
        f"Cornell box, 256×256, {args.spp} spp, seed {args.seed}; relMSE against the Mitsuba reference "
        "(unlimited depth, 4096 spp); render time on this 2-core machine (pre-pass time for `auto` in parentheses).",
        "",
        "| max_depth | relMSE, ambient 0 | time (s) | relMSE, ambient auto | time (s) |",
        "|---|---|---|---|---|",
    ]
    for depth, plain, auto in rows:
        lines.append(f"| {depth} | {plain['rel_mse']:.3e} | {plain['render']:.2f} | {auto['rel_mse']:.3e} | "
                     f"{auto['render']:.2f} (+{auto['load']:.3f}) |")
    lines.append(f"| −1 (unlimited) | {unlimited['rel_mse']:.3e} | {unlimited['render']:.2f} | — | — |")
    lines.append("")
    lines.append(f"Reproduce: `python3 -m compare.ambient --spp {args.spp}`")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
