#!/bin/bash
# The layout passes' equality check: 2-fit runs of every configs/*.toml that trains one
# run, by a given `train` binary, into OUT/<config>/. Run it with the binary before a change and
# after, then compare the metrics.csv files outside their timing columns:
#
#   cp "$CARGO_TARGET_DIR"/release/train /tmp/train_before      # at the commit before
#   bash tests/structure/two_fits.sh /tmp/train_before /tmp/two_fits/before
#   cargo build --release -p train
#   bash tests/structure/two_fits.sh "$CARGO_TARGET_DIR"/release/train /tmp/two_fits/after
#   python3 tests/structure/same_metrics.py /tmp/two_fits/before /tmp/two_fits/after
set -euo pipefail
BIN=$1
OUT=$2
cd "$(dirname "$0")/../.."
mkdir -p "$OUT"
for c in bc_ppo cep_ppo cep_ppo_experts cep_ppo_fixed_sigma ppo prior residual_ppo env_demo \
    reach_cep_ppo reach_ppo reach_prior reach_residual_ppo; do
    "$BIN" --config "$c" --set run.fits=2 --set run.name="$c" --out "$OUT/$c" --quiet \
        >"$OUT/$c.log" 2>&1 || { echo "$c failed: $OUT/$c.log"; exit 1; }
done
echo "$OUT: 12 configs, 2 fits each"
