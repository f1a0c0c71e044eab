"""penumbra's Python tools: comparisons with Mitsuba 3.9.1, studies, and the
helpers that reference/ and distributed/ share.

Run the tools as modules from the checkout's root, e.g.
``python3 -m compare.all --quick`` (compare/README.md lists them all).

Shared modules:
    compare.common       checkout paths, the penumbra binary, EXR I/O, series labels
    compare.metrics      MSE, relMSE, SMAPE, block-mean z-test
    compare.penumbra_run one `penumbra render` process, timed and parsed
    compare.mitsuba_run  one Mitsuba render, timed (needs Mitsuba)
    compare.comparison   the equal-time comparison behind equal_time and all

Importing the package sets DRJIT_LIBLLVM_PATH=libLLVM.so.19.1 if it is unset:
with Debian's default LLVM 15, Mitsuba's llvm_ad_rgb aborts in LLVM
instruction selection.
"""

import os

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "libLLVM.so.19.1")
