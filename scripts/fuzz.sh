#!/usr/bin/env bash
# Fuzz the XML, PLY and OBJ loaders for a fixed time: repeat the mutation
# harness of tests/bad_input.rs with new seeds until SECONDS (default 600) pass.
# Any panic fails and keeps the mutant in $TMPDIR/penumbra-fuzz-*/panic-*.
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${1:-600}
end=$((SECONDS + duration))
round=0
while [ $SECONDS -lt $end ]; do
    round=$((round + 1))
    PENUMBRA_FUZZ_ITERATIONS=2000 PENUMBRA_FUZZ_SEED=$round \
        cargo test --release --quiet --test bad_input mutated -- --nocapture 2>&1 | grep -E "fuzz:|panicked" || true
done
echo "fuzzed for ${duration}s in $round rounds"
