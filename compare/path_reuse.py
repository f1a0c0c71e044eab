"""Path reuse (`path` integrator's `reuse`), block size against block size:
`compare/integrator_option.py --parameter reuse --kind integer --values
1,2,3,4` (its other options apply).

    python3 compare/path_reuse.py [--values 1,2] [--spp 16] [--seeds 3] [--out compare/results/path-reuse.md]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from compare.integrator_option import main  # noqa: E402

if __name__ == "__main__":
    main(defaults={"parameter": "reuse", "kind": "integer", "values": "1,2,3,4"})
