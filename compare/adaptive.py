#!/usr/bin/env python3
"""Does adaptive sample allocation pay? The `path` integrator's `adaptive`
option on and off at equal total samples, per benchmark scene and sampler.

For each scene (a copy of ../shared/scenes/NAME.xml whose `path`
integrator gets `adaptive = $adaptive`, mesh paths made absolute), sampler
and seed, penumbra renders SPP samples per pixel with adaptive off and on;
relMSE against reference/NAME.exr (compare/metrics.py, ε = 0.01) is
averaged over the seeds. The cost is the rays traced (from the summary
line), or with --callgrind callgrind's instruction count of one `penumbra
render` process (one thread) at COST_SPP samples per pixel, seed 1, off and
on (the same binary, so the ratio is what adaptive sampling adds or saves:
the pilot's bookkeeping, and which pixels get the paths).
Efficiency = 1/(relMSE × cost); the gain is efficiency on / off.

The script also prints the most any allocation within cells of a given size
could gain with exact per-pixel variances (Neyman, n_i ∝ √m_i): the bound
of compare/variance_budget.py computed per cell instead of over the whole
image (from a 64-spp `--aov variance` render, seed 5).

    python3 -m compare.adaptive [--spp 64] [--seeds 1,2,3] [--cost-spp 8] [--scenes cornell-box,bunny,veach-mis]

Writes compare/results/adaptive.md. Needs ../shared/scenes, the references
in reference/ and valgrind; about 20 minutes on 2 busy cores.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

from compare import common
from compare.common import read_exr
from compare.metrics import relmse

REPO = str(common.REPO)
SHARED = os.path.dirname(str(common.SHARED_SCENES))


def adaptive_scene(name, out_dir):
    """The shared scene with `adaptive` as a define (default off), mesh paths absolute."""
    text = open(os.path.join(str(common.SHARED_SCENES), name + ".xml")).read()
    text = text.replace('value="../', 'value="' + SHARED + "/")
    text = text.replace('<integrator type="path">',
                        '<integrator type="path"><boolean name="adaptive" value="$adaptive"/>', 1)
    text = text.replace('<default name="spp"', '<default name="adaptive" value="false"/><default name="spp"', 1)
    path = os.path.join(out_dir, name + ".xml")
    open(path, "w").write(text)
    return path


def cmd(exe, scene, spp, seed, sampler, adaptive, out, extra=()):
    return [exe, "render", scene, "--spp", str(spp), "--seed", str(seed), "--sampler", sampler,
            "-D", f"adaptive={'true' if adaptive else 'false'}", "-q", "-o", out, *extra]


def render(exe, scene, spp, seed, sampler, adaptive, tmp, extra=()):
    """(image, rays traced: Mrays/s × render seconds from the summary)."""
    out = os.path.join(tmp, "render.exr")
    args = [a for a in cmd(exe, scene, spp, seed, sampler, adaptive, out, extra) if a != "-q"]
    run = subprocess.run(args, check=True, capture_output=True, text=True)
    seconds = float(re.search(r"render\s+([\d.eE+-]+)\s*s", run.stdout + run.stderr).group(1))
    mrays = float(re.search(r"([\d.]+) Mrays/s", run.stdout + run.stderr).group(1))
    return read_exr(out)[..., :3], mrays * 1e6 * seconds


def instructions(exe, scene, spp, sampler, adaptive, tmp):
    out = os.path.join(tmp, "cost.exr")
    run = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                          *cmd(exe, scene, spp, 1, sampler, adaptive, out, ["--threads", "1"])],
                         capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", run.stderr).group(1))


def cell_bounds(exe, scene, reference, tmp):
    """Neyman's bound within cells of 16, 64 and the whole image, exact variances."""
    out = os.path.join(tmp, "var.exr")
    subprocess.run(cmd(exe, scene, 64, 5, "independent", False, out, ["--aov", "variance"]), check=True)
    var = read_exr(os.path.join(tmp, "var.variance.exr"))[..., :3].astype(np.float64)
    m = np.mean(var / (reference * reference + 0.01), axis=2)
    h, w = m.shape
    bounds = {}
    for c in (16, 64, max(h, w)):
        per_cell = sum(np.sum(np.sqrt(m[y:y + c, x:x + c])) ** 2 / m[y:y + c, x:x + c].size
                       for y in range(0, h, c) for x in range(0, w, c))
        bounds[c] = float(m.sum() / per_cell)
    return bounds


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--cost-spp", type=int, default=8)
    ap.add_argument("--scenes", default="cornell-box,bunny,veach-mis")
    ap.add_argument("--samplers", default="independent,ldsampler")
    ap.add_argument("--callgrind", action="store_true",
                    help="cost as callgrind instructions (slow) instead of rays traced")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    exe = common.default_penumbra()
    rows, bound_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes.split(","):
            scene = adaptive_scene(name, tmp)
            reference = read_exr(os.path.join(REPO, "reference", name + ".exr"))[..., :3].astype(np.float64)
            b = cell_bounds(exe, scene, reference, tmp)
            bound_rows.append(f"| {name} | " + " | ".join(f"{v:.2f}×" for v in b.values()) + " |")
            print(bound_rows[-1], flush=True)
            for sampler in args.samplers.split(","):
                runs = {a: [render(exe, scene, args.spp, s, sampler, a, tmp) for s in seeds] for a in (False, True)}
                err = {a: [relmse(image, reference) for image, _ in runs[a]] for a in runs}
                if args.callgrind:
                    cost = {a: instructions(exe, scene, args.cost_spp, sampler, a, tmp) for a in (False, True)}
                else:
                    cost = {a: float(np.mean([rays for _, rays in runs[a]])) for a in runs}
                off, on = float(np.mean(err[False])), float(np.mean(err[True]))
                gain = (off * cost[False]) / (on * cost[True])
                rows.append(f"| {name} | {sampler} | {off:.4g} | {on:.4g} | {off / on:.3f}× | "
                            f"{cost[False] / 1e9:.3f} | {cost[True] / 1e9:.3f} | {cost[False] / cost[True]:.3f}× | "
                            f"**{gain:.3f}×** |")
                print(rows[-1], flush=True)
    cost_what = (f"callgrind instructions (10⁹) of one whole `penumbra render` process, one thread, {args.cost_spp} spp, "
                 "seed 1" if args.callgrind else
                 "rays traced (10⁹; camera, bounce and shadow rays, Mrays/s × render seconds of the summary line, "
                 "mean over the seeds): at equal samples the camera paths are the same in number, and the rays "
                 "say what the paths of the pixels that got them cost")
    text = f"""# Adaptive sample allocation on and off (compare/adaptive.py)

Command: `python3 -m compare.adaptive --spp {args.spp} --seeds {args.seeds} --scenes {args.scenes} --samplers {args.samplers}{" --callgrind --cost-spp " + str(args.cost_spp) if args.callgrind else ""}`.
The `path` integrator's `adaptive` (defaults: pilot share 0.125, the whole image as the cell, relative variances
smoothed over 5×5 pixels, counts clamped to [1/8, 8]× uniform) against the same integrator without it, at equal
total samples ({args.spp} spp). relMSE: mean over seeds {args.seeds} against reference/NAME.exr. Cost:
{cost_what}.
Efficiency gain = (relMSE·cost) off / on.

| scene | sampler | relMSE off | relMSE on | relMSE gain | cost off | cost on | cost gain | efficiency gain |
|---|---|---|---|---|---|---|---|---|
""" + "\n".join(rows) + """

The most any allocation could gain (Neyman, exact per-pixel variances from a 64-spp `--aov variance` render,
seed 5), normalised within cells of 16², 64², and over the whole image:

| scene | 16² cells | 64² cells | whole image |
|---|---|---|---|
""" + "\n".join(bound_rows) + "\n"
    os.makedirs(os.path.join(REPO, "compare", "results"), exist_ok=True)
    with open(os.path.join(REPO, "compare", "results", "adaptive.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    sys.exit(main())
