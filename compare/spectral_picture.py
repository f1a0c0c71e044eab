#!/usr/bin/env python3
"""A picture for the README (issue 20): the narrow-band Cornell box as
penumbra's spectral mode, penumbra's RGB mode, Mitsuba 3.9.1's spectral
variant and its RGB variant render it, side by side and labelled.

    python3 -m compare.spectral_picture [--scene scenes/cornell-box-narrowband.xml]
        [--spp 1024] [--seed 1] [--exposure 1] [--no-penumbra-spectral]
        [--out compare/results/spectral-narrowband.png]

penumbra renders the scene twice, `penumbra render --mode spectral` and
without `--mode` (RGB), at --spp; a penumbra without `--mode` stops the
script with a message unless --no-penumbra-spectral leaves that panel out.
The Mitsuba panels are the committed references reference/NAME.exr
(`llvm_ad_spectral`) and reference/NAME-rgb.exr (`llvm_ad_rgb`), whose
JSONs also give the scene parameters (the gallery's mesh folder) used for
penumbra. Every panel gets the same exposure and the sRGB curve, clipped at
1 (compare/gallery_picture.py's), and a label with the renderer, mode and
spp.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from compare import common
from compare.gallery_picture import srgb
from compare.penumbra_run import render_penumbra, require_mode

DEFAULT_SCENE = common.REPO / "scenes" / "cornell-box-narrowband.xml"


def reference(name):
    """(image, its JSON) of reference/NAME.exr."""
    base = common.REPO / "reference" / name
    if not base.with_suffix(".exr").exists():
        raise SystemExit(f"error: no reference {base}.exr (python3 -m reference.render, see reference/README.md)")
    return common.read_exr(base.with_suffix(".exr"))[..., :3], json.loads(base.with_suffix(".json").read_text())


def panels(scene, spp, seed, penumbra_spectral=True):
    """[(label, image)]: penumbra spectral (if asked), penumbra RGB, Mitsuba spectral, Mitsuba RGB."""
    stem = scene.stem
    mi_spectral, meta = reference(stem)
    mi_rgb, meta_rgb = reference(f"{stem}-rgb")
    params = {k: v for k, v in meta.get("params", {}).items() if k != "spp"}
    if penumbra_spectral:
        require_mode("spectral", common.default_penumbra())  # before rendering anything
    out = []
    if penumbra_spectral:
        out.append((f"penumbra spectral\n{spp} spp", render_penumbra(scene, spp, seed, params, mode="spectral")))
    out.append((f"penumbra RGB\n{spp} spp", render_penumbra(scene, spp, seed, params)))
    out.append((f"Mitsuba 3.9.1 {meta['variant']}\n{meta['spp']} spp", mi_spectral))
    out.append((f"Mitsuba 3.9.1 {meta_rgb['variant']}\n{meta_rgb['spp']} spp", mi_rgb))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--scene", default=str(DEFAULT_SCENE))
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--exposure", type=float, default=1.0, help="factor applied to every panel before the sRGB curve")
    ap.add_argument("--no-penumbra-spectral", action="store_true",
                    help="leave out the penumbra spectral panel (for a penumbra without --mode)")
    ap.add_argument("--out", default=str(common.REPO / "compare" / "results" / "spectral-narrowband.png"))
    a = ap.parse_args(argv)
    shown = panels(Path(a.scene).resolve(), a.spp, a.seed, not a.no_penumbra_spectral)
    save_panels(shown, a.exposure, a.out)


def save_panels(shown, exposure, out, height=2.6):
    """Writes the [(label, image)] panels side by side to `out` (PNG): the
    same exposure for all, the sRGB curve, the label above each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    aspect = np.asarray(shown[0][1]).shape[1] / np.asarray(shown[0][1]).shape[0]
    fig, axes = plt.subplots(1, len(shown), figsize=(2.2 * len(shown), height * max(1.0, 1.0 / aspect)),
                             squeeze=False)
    for ax, (label, image) in zip(axes[0], shown):
        ax.imshow(srgb(np.asarray(image) * exposure), interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(label, fontsize=7)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
