#!/usr/bin/env python3
"""Is an `ldsampler` render unbiased? Measures the mean of K independent
`ldsampler` renders (different seeds) of one scene against a long
`independent` render, for penumbra and for Mitsuba 3.9.1, and writes the
table to compare/results/ldsampler-bias.md:

    python3 -m compare.probe_ldsampler [--renders 64] [--spp 16]
                                       [--reference-spp 8192]

The scene (written to a temporary file) is a diffuse sphere resting on a
large checkerboard rectangle under a constant sky, `path` with max_depth 3,
96 x 96, box filter: a public scene (CharlieXiao/mitsuba-examples,
simple/simple.xml) reduced to where the two renderers were seen to differ.

Per 8x8 block and channel the deviation is mean(ldsampler renders) -
reference. A scrambled QMC estimator is unbiased over seeds, so the largest
|deviation| should be of the order of the noise of the mean; a deviation
that repeats with another set of seeds is a bias. Each sampler's noise is
measured too: the standard deviation of a block's mean over the K renders,
divided by sqrt(K). The reference is penumbra's independent render
(penumbra's and Mitsuba's independent renders agree on this scene, block
z-test).
"""
import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

from compare import common
from compare.penumbra_run import render_penumbra

SCENE = """<scene version="3.0.0">
  <default name="sampler" value="ldsampler"/>
  <default name="spp" value="16"/>
  <integrator type="path"><integer name="max_depth" value="3"/></integrator>
  <sensor type="perspective">
    <float name="near_clip" value="1"/>
    <float name="far_clip" value="1000"/>
    <transform name="to_world"><lookat target="0,1,0" origin="0,6,8" up="0,1,0"/></transform>
    <film type="hdrfilm">
      <rfilter type="box"/>
      <integer name="width" value="96"/><integer name="height" value="96"/>
    </film>
    <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
  </sensor>
  <shape type="sphere">
    <float name="radius" value="1"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.50980395, 0.6156863, 0.864706"/></bsdf>
    <transform name="to_world"><translate value="0, 1, 0"/></transform>
  </shape>
  <shape type="rectangle">
    <transform name="to_world">
      <scale value="20"/><rotate x="1" angle="-90"/><rotate y="1" angle="-30"/>
    </transform>
    <bsdf type="diffuse">
      <texture name="reflectance" type="checkerboard">
        <rgb name="color0" value="0.1"/><rgb name="color1" value="0.8"/>
        <transform name="to_uv"><scale x="8" y="8"/></transform>
      </texture>
    </bsdf>
  </shape>
  <emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>
</scene>
"""

BLOCK = 8


def blocks(img):
    """Per-block, per-channel means of an H x W x 3 image."""
    h, w = img.shape[0] // BLOCK, img.shape[1] // BLOCK
    return img[: h * BLOCK, : w * BLOCK, :3].reshape(h, BLOCK, w, BLOCK, 3).mean(axis=(1, 3))


def penumbra_render(scene, sampler, spp, seed):
    """In this process where the penumbra module is installed (compare.penumbra_run.render_penumbra)."""
    return render_penumbra(scene, spp, seed, {"sampler": sampler})


def mitsuba_renders(scene, sampler, spp, seeds):
    import mitsuba as mi

    if "DRJIT_LIBLLVM_PATH" in os.environ:
        mi.set_variant("llvm_ad_rgb")
    else:
        mi.set_variant("scalar_rgb")
    loaded = mi.load_file(str(scene), sampler=sampler, spp=str(spp))
    return [np.array(mi.render(loaded, spp=spp, seed=s))[..., :3] for s in seeds]


def summary(name, renders, reference):
    """(name, max |deviation| of the mean, noise of the mean) over blocks and channels."""
    per_render = np.stack([blocks(r) for r in renders])
    deviation = per_render.mean(axis=0) - reference
    noise = per_render.std(axis=0, ddof=1) / np.sqrt(len(renders))
    worst = np.unravel_index(np.argmax(np.abs(deviation)), deviation.shape)
    return name, float(np.abs(deviation).max()), float(np.median(noise)), float(deviation[worst] / noise[worst])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--renders", type=int, default=64, help="ldsampler renders per seed set")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--reference-spp", type=int, default=8192)
    ap.add_argument("--out", default=str(common.REPO / "compare" / "results" / "ldsampler-bias.md"))
    args = ap.parse_args()
    k = args.renders
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "ldsampler-probe.xml"
        scene.write_text(SCENE)
        reference = blocks(penumbra_render(scene, "independent", args.reference_spp, 0))
        rows = []
        for label, first in [("seeds 0..K-1", 0), ("seeds 5000..", 5000)]:
            pen = [penumbra_render(scene, "ldsampler", args.spp, first + i) for i in range(k)]
            rows.append(summary(f"penumbra ldsampler, {label}", pen, reference))
            rows.append(summary(f"Mitsuba ldsampler, {label}",
                                mitsuba_renders(scene, "ldsampler", args.spp, range(first, first + k)), reference))
        rows.append(summary("Mitsuba independent, seeds 0..K-1",
                            mitsuba_renders(scene, "independent", args.spp, range(k)), reference))
    lines = [
        "# Bias of `ldsampler` renders (penumbra and Mitsuba 3.9.1)",
        "",
        f"Command: `python3 -m compare.probe_ldsampler --renders {k} --spp {args.spp} "
        f"--reference-spp {args.reference_spp}`",
        "",
        f"Reference: penumbra `independent`, {args.reference_spp} spp. Per 8x8 block and channel: the mean of "
        f"{k} renders of {args.spp} spp minus the reference; the noise of that mean (median over blocks); and "
        "the worst block's deviation in units of its own noise.",
        "",
        "| renders | max abs deviation | noise of the mean (median) | worst block / its noise |",
        "|---|---|---|---|",
    ]
    lines += [f"| {n} | {d:.2e} | {s:.2e} | {z:+.1f} |" for n, d, s, z in rows]
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
