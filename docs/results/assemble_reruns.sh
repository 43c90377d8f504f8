#!/usr/bin/env bash
# Assembles a sweep directory from a finished sweep and a folder of re-runs of some of its runs
# (`train run --config <sweep run>/config.toml --out RERUNS`, on a later commit): every run of
# SWEEP is copied, except that a finished re-run of the same member and seed (`<name>__seed<k>`)
# takes its place, under its own directory name and with `run.out_dir` rewritten to the
# assembled sweep's. Checkpoints come along (for `train eval`), event files do not.
# sweep.toml is SWEEP's.
#   bash docs/results/assemble_reruns.sh runs/compare_baselines__<t> runs/contact_reruns runs/compare_baselines_material__<t>
# then: bash docs/results/publish.sh runs/compare_baselines_material__<t> iiwa/compare_baselines
set -euo pipefail
sweep="$1"; reruns="$2"; out="$3"
[ -e "$out" ] && { echo "assemble: $out exists" >&2; exit 2; }
[ -f "$sweep/sweep.toml" ] || { echo "assemble: $sweep has no sweep.toml" >&2; exit 2; }
tmp="$out.partial"; rm -rf "$tmp"; mkdir -p "$tmp"
outdir="runs/$(basename "$out")"
cp "$sweep/sweep.toml" "$tmp/"
replaced=0
for run in "$sweep"/*__seed*__*; do
  key="$(basename "$run" | sed -E 's/^(.*__seed[0-9]+)__.*$/\1/')"
  src="$run"
  for re in "$reruns/${key}__"*; do
    [ -f "$re/summary.json" ] && { src="$re"; replaced=$((replaced + 1)); }
  done
  [ -f "$src/summary.json" ] || { echo "assemble: $src is unfinished" >&2; rm -rf "$tmp"; exit 1; }
  dest="$tmp/$(basename "$src")"
  mkdir -p "$dest"
  for f in metrics.csv summary.json bc_loss.csv; do [ -f "$src/$f" ] && cp "$src/$f" "$dest/"; done
  [ -d "$src/checkpoints" ] && cp -r "$src/checkpoints" "$dest/"
  sed -e "0,/^out_dir = .*/s||out_dir = \"$outdir\"|" "$src/config.toml" > "$dest/config.toml"
done
mv "$tmp" "$out"
echo "assembled $out ($replaced runs replaced by re-runs)"
