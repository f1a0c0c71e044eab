#!/usr/bin/env python3
"""Where penumbra's error comes from, per benchmark scene: the evidence for
choosing a variance reduction (or ruling one out) before building it.

For each scene, penumbra renders with `--aov variance` (independent sampler)
at max_depth 2 (emission + direct light at the first hit), 3 and the scene's
own depth. With r the Mitsuba reference and v the per-sample variance of a
pixel, m = mean over channels of v / (r^2 + 0.01) is that pixel's share of
relMSE·spp (the metric of compare/equal_time.py). The script reports

  * relvar(d)       = mean of m over the image at max_depth d: relMSE·spp of
                      an independent-sampler render;
  * direct share    = relvar(2) / relvar(full), depth <= 3 share likewise:
                      how much of the error light sampling at the first
                      vertices can touch;
  * top 10% share   = the part of relvar(full) in the 10% worst pixels;
  * adaptive bound  = mean(m) / mean(sqrt(m))^2: the most any per-pixel
                      sample allocation could gain (n_i proportional to
                      sqrt(m_i), Neyman allocation, variances known exactly
                      and free) at equal total samples;
  * ldsampler direct share: with the low-discrepancy sampler a render's
                      per-sample variance says nothing about its error, so
                      this is the direct-only render's error (its spread
                      over SEEDS seeds, weighted 1/(r^2 + 0.01) by the full
                      reference) over the full render's relMSE.

    python3 -m compare.variance_budget [--spp 64] [--seeds 4] [--scenes cornell-box,bunny,veach-mis]

Writes compare/results/variance-budget.md. Needs ../shared/scenes and the
references in reference/, not Mitsuba. About 1 minute on 2 cores.
"""
import argparse
import os
import sys

import numpy as np

from compare import common
from compare.common import read_exr
from compare.metrics import relmse
from compare.penumbra_run import render_penumbra

REPO = str(common.REPO)
SCENES = str(common.SHARED_SCENES)


def render(scene, spp, depth=None, sampler="independent", seed=None, variance=False):
    """In this process where the penumbra module is installed (compare.penumbra_run.render_penumbra)."""
    params = {} if depth is None else {"max_depth": depth}
    return render_penumbra(os.path.join(SCENES, scene + ".xml"), spp, seed, params, sampler=sampler, variance=variance)


def budget(scene, spp, seeds):
    ref = read_exr(os.path.join(REPO, "reference", scene + ".exr"))[..., :3].astype(np.float64)
    weight = 1.0 / (ref * ref + 0.01)
    relvar = {}
    pixel_share = None
    for depth in (2, 3, None):
        var = render(scene, spp, depth=depth, variance=True)[1].astype(np.float64)
        m = np.mean(var * weight, axis=2)
        relvar[depth] = float(m.mean())
        if depth is None:
            pixel_share = m.ravel()
    pixel_share.sort()
    top10 = float(pixel_share[-len(pixel_share) // 10:].sum() / pixel_share.sum())
    adaptive = float(pixel_share.mean() / np.mean(np.sqrt(pixel_share)) ** 2)
    direct = [render(scene, spp, depth=2, sampler="ldsampler", seed=s)
              for s in range(1, seeds + 1)]
    full = [render(scene, spp, sampler="ldsampler", seed=s)
            for s in range(1, seeds + 1)]
    direct_mean = np.mean(direct, axis=0)
    # The direct part's error in a full render: its spread across seeds (times
    # n/(n-1), unbiased), weighted by the full reference as relMSE weights it.
    ld_direct = float(np.mean([np.mean((d - direct_mean) ** 2 * weight) for d in direct]) * seeds / (seeds - 1))
    ld_full = float(np.mean([relmse(f, ref) for f in full]))
    return {
        "relvar2": relvar[2], "relvar3": relvar[3], "relvar": relvar[None],
        "direct": relvar[2] / relvar[None], "depth3": relvar[3] / relvar[None],
        "top10": top10, "adaptive": adaptive, "ld_direct": ld_direct / ld_full, "ld_full": ld_full,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--scenes", default="cornell-box,bunny,veach-mis")
    ap.add_argument("--out", default=os.path.join(REPO, "compare", "results", "variance-budget.md"))
    args = ap.parse_args()
    if not os.path.isdir(SCENES):
        sys.exit(f"variance_budget.py: {SCENES} not found (the benchmark scenes live in ../shared)")
    rows = []
    for scene in args.scenes.split(","):
        b = budget(scene, args.spp, args.seeds)
        rows.append((scene, b))
        print(scene, " ".join(f"{k}={v:.4g}" for k, v in b.items()), flush=True)
    lines = [
        "# Where the error comes from (compare/variance_budget.py)",
        "",
        f"Command: `python3 -m compare.variance_budget --spp {args.spp} --seeds {args.seeds} --scenes {args.scenes}`."
        " relvar = relMSE·spp of an independent-sampler render (mean over pixels of per-sample variance / (r² + 0.01));"
        " shares are of the full-depth relvar. See the script's docstring for each column.",
        "",
        "| scene | relvar, max_depth 2 / 3 / full | direct share | depth ≤ 3 share | top 10% pixels' share"
        " | adaptive-sampling bound | ldsampler: direct share of relMSE (relMSE at this spp) |",
        "|---|---|---|---|---|---|---|",
    ]
    for scene, b in rows:
        lines.append(
            f"| {scene} | {b['relvar2']:.3g} / {b['relvar3']:.3g} / {b['relvar']:.3g} | {b['direct']:.2f} |"
            f" {b['depth3']:.2f} | {b['top10']:.2f} | {b['adaptive']:.2f}× | {b['ld_direct']:.2f} ({b['ld_full']:.3g}) |"
        )
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", os.path.relpath(args.out, REPO))


if __name__ == "__main__":
    main()
