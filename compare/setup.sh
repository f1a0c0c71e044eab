#!/usr/bin/env bash
# Installs what compare/ and reference/ need on a fresh Debian 12 machine.
# Idempotent: re-running only checks that everything is present.
#   bash compare/setup.sh
# Afterwards use  export DRJIT_LIBLLVM_PATH=libLLVM.so.19.1  (the scripts in
# compare/ and reference/ set it themselves when it is unset).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

# 1. LLVM 19 for Dr.Jit's LLVM backend (LLVM 15, Debian 12's default, aborts
#    in instruction selection on Mitsuba 3.9.1 kernels).
if ! ldconfig -p | grep -q 'libLLVM.so.19.1'; then
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update
    $SUDO apt-get install -y libllvm19
fi

# 2. Python packages, pinned.
PY="${PYTHON:-python3}"
if ! "$PY" -m pip install --quiet --disable-pip-version-check --root-user-action=ignore -r "$here/requirements.txt"; then
    echo "pip install failed" >&2; exit 1
fi

# 3. Check: both variants render a tiny scene.
DRJIT_LIBLLVM_PATH="${DRJIT_LIBLLVM_PATH:-libLLVM.so.19.1}" "$PY" - <<'PYEOF'
import mitsuba as mi, numpy as np
for v in ("scalar_rgb", "llvm_ad_rgb"):
    mi.set_variant(v)
    d = mi.cornell_box(); d["sensor"]["film"]["width"] = d["sensor"]["film"]["height"] = 16
    img = np.array(mi.render(mi.load_dict(d), spp=4))
    assert np.isfinite(img).all() and img.mean() > 0, v
    print(f"setup.sh: mitsuba {mi.__version__} {v} ok (mean {img.mean():.4f})")
import ray, matplotlib
print(f"setup.sh: ray {ray.__version__}, matplotlib {matplotlib.__version__}, numpy {np.__version__}")
PYEOF
