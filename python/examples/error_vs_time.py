"""Error against render time: penumbra and Mitsuba 3 on the Cornell box, in
one script (the README's "From Python" example; needs `pip install ./python`,
mitsuba==3.9.1 and matplotlib).

    python3 python/examples/error_vs_time.py [--res 64] [--spp 256] [--out error_vs_time.png]

Both render scenes/cornell-box.xml at res×res pixels (path tracer, max_depth
8, independent sampler) at 1, 2, 4, … spp; the error is relMSE (ε = 0.01)
against reference/cornell-box.exr (Mitsuba 3.9.1, 4096 spp at 256×256,
box-averaged to res×res: with the box filter a pixel's value is the mean of
the 256-pixel image's pixels it covers). penumbra's times are those of
render_progressive (each step adds samples to the last); Mitsuba's are one
mi.render per spp, after a warm-up render that compiles its kernels.
"""
import argparse
import ctypes
import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import penumbra  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenes" / "cornell-box.xml"


def reference(res):
    """The committed 256×256 Mitsuba reference, box-averaged to res×res."""
    full = penumbra.read_exr(REPO / "reference" / "cornell-box.exr").astype(np.float64)
    k = full.shape[0] // res
    return full.reshape(res, k, res, k, 3).mean(axis=(1, 3))


def rel_mse(image, ref):
    return float(np.mean((image - ref) ** 2 / (ref * ref + 0.01)))


def mitsuba_variant():
    """llvm_ad_rgb where Dr.Jit finds LLVM 19, else scalar_rgb."""
    os.environ.setdefault("DRJIT_LIBLLVM_PATH", "libLLVM.so.19.1")
    try:
        ctypes.CDLL(os.environ["DRJIT_LIBLLVM_PATH"])
        return "llvm_ad_rgb"
    except OSError:
        return "scalar_rgb"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--res", type=int, default=64, help="image width and height (divides 256)")
    ap.add_argument("--spp", type=int, default=256, help="the last step's samples per pixel")
    ap.add_argument("--out", default=str(Path(__file__).with_suffix(".png")))
    args = ap.parse_args()
    ref = reference(args.res)

    # penumbra: one progressive render, an image after 1, 2, 4, … spp.
    scene = penumbra.load_file(SCENE, res=args.res)
    penumbra.render(scene, spp=1)  # warm-up (page cache, threads), as for Mitsuba
    ours = [(seconds, spp, rel_mse(image, ref))
            for image, spp, seconds in penumbra.render_progressive(scene, spp=args.spp, seed=1)]

    # Mitsuba 3: one render per spp.
    import mitsuba as mi

    variant = mitsuba_variant()
    mi.set_variant(variant)
    theirs_scene = mi.load_file(str(SCENE), res=str(args.res))
    mi.render(theirs_scene, spp=1)  # compiles the kernels
    theirs = []
    spp = 1
    while spp <= args.spp:
        start = time.perf_counter()
        image = np.array(mi.render(theirs_scene, spp=spp, seed=1))[..., :3]
        theirs.append((time.perf_counter() - start, spp, rel_mse(image, ref)))
        spp *= 2

    print(f"{'spp':>6} {'penumbra s':>11} {'relMSE':>10} {'Mitsuba s':>10} {'relMSE':>10}")
    for (ts, n, e), (tm, _, em) in zip(ours, theirs):
        print(f"{n:>6} {ts:>11.4f} {e:>10.3e} {tm:>10.4f} {em:>10.3e}")

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for rows, label in ((ours, "penumbra"), (theirs, f"Mitsuba 3.9.1 ({variant})")):
        seconds, spps, errors = zip(*rows)
        ax.loglog(seconds, errors, "o-", label=label)
        for s, n, e in rows[::2]:
            ax.annotate(str(n), (s, e), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("render time (s)")
    ax.set_ylabel("relMSE against the reference")
    load = os.getloadavg()[0]
    ax.set_title(f"Cornell box {args.res}×{args.res}, path tracer (labels: spp)\n"
                 f"{os.cpu_count()} cores, load average {load:.1f} at the end", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
