"""A picture for the README: Mitsuba documentation scenes rendered by
penumbra (top row) and by Mitsuba 3.9.1 (bottom row), side by side.

    python3 -m compare.gallery_picture SCENE.xml ... [--spp 256]
                                       [--out compare/results/gallery.png]

Each scene is rendered as it is (with `-D spp=N` where the file expects it)
at N samples per pixel by both renderers; the images are tonemapped alike
(sRGB curve, clipped at 1) and labelled with the scene's name.
"""
import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from compare import common
from compare.gallery import declared_defaults


def srgb(img):
    x = np.clip(np.nan_to_num(img[..., :3], nan=0.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def penumbra_image(scene, spp, defines, tmp):
    out = Path(tmp) / f"{scene.stem}.exr"
    cmd = [common.default_penumbra(), "render", str(scene), "-o", str(out), "-q", "--spp", str(spp)]
    for k, v in defines.items():
        cmd += ["-D", f"{k}={v}"]
    subprocess.run(cmd, check=True, cwd=scene.parent)
    return common.read_exr(out)


def mitsuba_image(scene, spp, defines):
    from compare import mitsuba_run as mr
    mr.setup_variant(None)
    loaded, _ = mr.load_scene(str(scene), params=defines)
    return mr.render_loaded(loaded, spp, 0)[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--out", default=str(common.REPO / "compare" / "results" / "gallery.png"))
    args = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = [Path(s).resolve() for s in args.scenes]
    fig, axes = plt.subplots(2, len(scenes), figsize=(2.2 * len(scenes), 4.0), squeeze=False)
    with tempfile.TemporaryDirectory() as tmp:
        for col, scene in enumerate(scenes):
            text = scene.read_text(errors="replace")
            defines = {"spp": str(args.spp)} if "spp" in declared_defaults(scene) or "$spp" in text else {}
            for row, image in enumerate((penumbra_image(scene, args.spp, defines, tmp),
                                         mitsuba_image(scene, args.spp, defines))):
                ax = axes[row][col]
                ax.imshow(srgb(image), interpolation="nearest")
                ax.set_xticks([])
                ax.set_yticks([])
                if row == 0:
                    ax.set_title(scene.stem.replace("bsdf_", ""), fontsize=7)
                if col == 0:
                    ax.set_ylabel(["penumbra", "Mitsuba 3.9.1"][row], fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=150)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
