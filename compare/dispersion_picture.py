#!/usr/bin/env python3
"""A picture for the README (issue 20): dispersion. The SF11 prism of
scenes/prism.xml seen against three thin white bars, as penumbra's spectral
mode (each wavelength refracted with its own index: the bars' edges spread
into spectra), penumbra's RGB mode (one index, n_d) and Mitsuba 3.9.1's
spectral variant (which has no dispersion: the constant n_d) render it,
side by side and labelled.

    python3 -m compare.dispersion_picture [--spp 1024] [--seed 1]
        [--exposure 1] [--out compare/results/dispersion.png]

penumbra renders `-D glass=dispersive` (the default: int_ior is SF11's
n(λ), scenes/spectra/ior/SF11.spd) with `--mode spectral` and without
(RGB), both with the binary (an installed penumbra module may predate
dispersion); the Mitsuba panel is the committed reference
reference/prism-spectral.exr (`llvm_ad_spectral`, `-D glass=constant`,
int_ior 1.78472). Panels as compare/spectral_picture.py draws them.
"""
import argparse

from compare import common
from compare.penumbra_run import render_penumbra, require_mode
from compare.spectral_picture import reference, save_panels

SCENE = common.REPO / "scenes" / "prism.xml"


def panels(spp, seed):
    """[(label, image)]: penumbra spectral and RGB (dispersive SF11), Mitsuba spectral (n_d)."""
    mitsuba, meta = reference("prism-spectral")
    require_mode("spectral", common.default_penumbra())
    return [
        (f"penumbra spectral\ndispersive SF11, {spp} spp",
         render_penumbra(SCENE, spp, seed, {"glass": "dispersive"}, mode="spectral")),
        (f"penumbra RGB\nn_d = 1.78472, {spp} spp", render_penumbra(SCENE, spp, seed, {"glass": "dispersive"}, in_process=False)),
        (f"Mitsuba 3.9.1 {meta['variant']}\nn_d = 1.78472, {meta['spp']} spp", mitsuba),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--exposure", type=float, default=1.0, help="factor applied to every panel before the sRGB curve")
    ap.add_argument("--out", default=str(common.REPO / "compare" / "results" / "dispersion.png"))
    a = ap.parse_args(argv)
    save_panels(panels(a.spp, a.seed), a.exposure, a.out, height=1.9)


if __name__ == "__main__":
    main()
