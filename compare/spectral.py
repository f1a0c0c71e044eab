#!/usr/bin/env python3
"""Error against time of penumbra's spectral mode against Mitsuba 3.9.1's
spectral variant (issue 20), on the spectral Cornell boxes:

    python3 -m compare.spectral [--quick] [--scenes cornell-box-spectral,cornell-box-narrowband]
        [--out-dir compare/results/spectral] [any other option of compare.all]

It is compare/all.py (see its docstring and compare/equal_time.py's for
what is run, timed and fitted) with `--penumbra-mode spectral` (every
penumbra run is `penumbra render --mode spectral`), `--variant
llvm_ad_spectral` and the project's scenes scenes/NAME.xml, each against its
committed `llvm_ad_spectral` reference reference/NAME.exr (whose JSON gives
the scene parameters, e.g. the gallery's mesh folder). It writes
OUT_DIR/summary.md, OUT_DIR/log.txt and OUT_DIR/NAME/{results.csv,
fit.json, convergence.png}. A penumbra without `render --mode` stops it
with a message before anything is rendered. DRJIT_LIBLLVM_PATH defaults to
libLLVM.so.19.1 (the LLVM that Dr.Jit's llvm variants need here).
"""
import argparse
import os
import sys

from compare import common

SCENES = ("cornell-box-spectral", "cornell-box-narrowband")
MODE = "spectral"
VARIANT = "llvm_ad_spectral"


def all_argv(scenes, out_dir, quick, rest):
    """The compare.all command line for the scenes (names in scenes/, or paths)."""
    paths = [s if s.endswith(".xml") else str(common.REPO / "scenes" / f"{s}.xml") for s in scenes]
    missing = [p for p in paths if not os.path.exists(p)]
    if missing:
        raise SystemExit(f"error: no such scene: {', '.join(missing)}")
    argv = ["--scenes", ",".join(paths), "--penumbra-mode", MODE, "--variant", VARIANT]
    if out_dir or not quick:
        argv += ["--out-dir", out_dir or str(common.REPO / "compare" / "results" / "spectral")]
    return argv + (["--quick"] if quick else []) + list(rest)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--scenes", default=",".join(SCENES), help="names in scenes/ or paths (default %(default)s)")
    ap.add_argument("--out-dir", default=None, help="default compare/results/spectral (--quick: compare.all's)")
    ap.add_argument("--quick", action="store_true", help="compare.all --quick (spp 1,4, one repeat)")
    a, rest = ap.parse_known_args(argv)
    forwarded = all_argv([s for s in a.scenes.split(",") if s], a.out_dir, a.quick, rest)
    from compare.penumbra_run import require_mode
    require_mode(MODE, common.default_penumbra())  # before importing Mitsuba: stops without --mode
    os.environ.setdefault("DRJIT_LIBLLVM_PATH", "libLLVM.so.19.1")
    from compare import all as compare_all
    return compare_all.main(forwarded)


if __name__ == "__main__":
    sys.exit(main())
