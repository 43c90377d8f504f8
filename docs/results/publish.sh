#!/usr/bin/env bash
# Copies a finished sweep directory's published part into docs/results/<dest>/ (sweep.toml and,
# per run, config.toml, metrics.csv, summary.json, bc_loss.csv and evaluation.json; no checkpoints or event
# files), regenerates its report there and copies the figures to docs/figures/<dest>_*.png.
#   bash docs/results/publish.sh runs/compare_baselines__<time> iiwa/compare_baselines
set -euo pipefail
src="$1"; dest="$2"
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="$root/docs/results/$dest"
[ -f "$src/sweep.toml" ] || { echo "publish: $src has no sweep.toml" >&2; exit 2; }
rm -rf "$out"; mkdir -p "$out"
cp "$src/sweep.toml" "$out/"
for run in "$src"/*__seed*; do
  [ -f "$run/summary.json" ] || { echo "publish: $run is unfinished" >&2; rm -rf "$out"; exit 1; }
  mkdir -p "$out/$(basename "$run")"
  for f in config.toml metrics.csv summary.json bc_loss.csv evaluation.json; do
    [ -f "$run/$f" ] && cp "$run/$f" "$out/$(basename "$run")/"
  done
done
cd "$root"
train="${TRAIN:-${CARGO_TARGET_DIR:-$root/target}/release/train}"
if [ -x "$train" ]; then "$train" report "$out" > /dev/null
else cargo run --release -q -p train -- report "$out" > /dev/null; fi
for png in "$out"/*.png; do
  cp "$png" "docs/figures/$(echo "$dest" | tr / _)_$(basename "$png")"
done
echo "published $src as docs/results/$dest"
