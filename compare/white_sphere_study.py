#!/usr/bin/env python3
"""How exact is Mitsuba 3.9.1 on /work/shared/scenes/white-sphere.xml?

Every sample should equal (1 - rho^D) / (1 - rho) exactly (see the scene
header and TESTING.md). This renders the scene at several max_depth D in
both variants and prints the relative error of the image mean (with its
standard error), and the fraction of single samples that are off by more
than 1e-3 relative.

    python3 -m compare.white_sphere_study [--spp 64] [--res 64]
"""
import argparse
import os

import numpy as np

from compare import mitsuba_run as mr
from compare.common import SHARED_SCENES


def study(variant, depths, spp, res, seed=11):
    mr.setup_variant(variant)
    path = os.path.join(SHARED_SCENES, "white-sphere.xml")
    rows = []
    for D in depths:
        expect = (1 - 0.5 ** D) / 0.5
        # one sample per pixel per render, so single-sample values are visible
        sc, _ = mr.load_scene(path, params={"max_depth": D, "res": res, "spp": 1})
        vals = []
        for k in range(spp):
            a, _, _ = mr.render_loaded(sc, 1, seed * 1000 + k)
            vals.append(a[..., 0].astype(np.float64).ravel())
        v = np.concatenate(vals) / expect - 1
        rows.append((variant, D, v.mean(), v.std() / np.sqrt(v.size), np.mean(np.abs(v) > 1e-3),
                     v.min(), v.max(), v.size))
        print(f"{variant:12s} D={D:3d}: mean rel err {v.mean() * 100:+.4f}% +- {v.std() / np.sqrt(v.size) * 100:.4f}%, "
              f"samples off by >1e-3: {np.mean(np.abs(v) > 1e-3) * 100:.1f}%, "
              f"range [{v.min() * 100:+.1f}%, {v.max() * 100:+.1f}%] ({v.size} samples)", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--scalar-spp", type=int, default=8)
    a = ap.parse_args()
    study("llvm_ad_rgb", (2, 3, 4, 8, 16), a.spp, a.res)
    study("scalar_rgb", (2, 16), a.scalar_spp, a.res)


if __name__ == "__main__":
    main()
