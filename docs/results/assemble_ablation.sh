#!/usr/bin/env bash
# Assembles an ablation_sigma sweep directory from a compare_baselines sweep and an
# ablation_sigma_distinct sweep run on the same commit: the ablation's "learned", "sigma_0_3" and
# "prior" members are compare_baselines' cep_ppo, cep_ppo_fixed_sigma and prior runs (the same
# configs and seeds), copied with `run.name` and `run.out_dir` rewritten to what the ablation
# would have written; "sigma_0_03" and "sigma_3" come from the distinct sweep, `run.out_dir`
# rewritten. sweep.toml is configs/ablation_sigma.toml's resolved form (the one published with
# the first arm's ablation). Checkpoints and event files are left behind, as publish.sh does.
#   bash docs/results/assemble_ablation.sh runs/compare_baselines__<t> runs/ablation_sigma_distinct__<t> runs/ablation_sigma__<t>
# then: bash docs/results/publish.sh runs/ablation_sigma__<t> iiwa/ablation_sigma
set -euo pipefail
compare="$1"; distinct="$2"; out="$3"
root="$(cd "$(dirname "$0")/../.." && pwd)"
[ -e "$out" ] && { echo "assemble: $out exists" >&2; exit 2; }
for d in "$compare" "$distinct"; do
  [ -f "$d/sweep.toml" ] || { echo "assemble: $d has no sweep.toml" >&2; exit 2; }
done
tmp="$out.partial"; rm -rf "$tmp"; mkdir -p "$tmp"
cp "$root/docs/results/iiwa_first/ablation_sigma/sweep.toml" "$tmp/"
outdir="runs/$(basename "$out")"
copy() { # SRC_RUN NEW_NAME
  local src="$1" name="$2" base; base="$(basename "$src")"
  [ -f "$src/summary.json" ] || { echo "assemble: $src is unfinished" >&2; rm -rf "$tmp"; exit 1; }
  local dest="$tmp/${name}__${base#*__}"
  mkdir -p "$dest"
  for f in metrics.csv summary.json bc_loss.csv; do [ -f "$src/$f" ] && cp "$src/$f" "$dest/"; done
  sed -e "0,/^name = .*/s//name = \"$name\"/" -e "0,/^out_dir = .*/s||out_dir = \"$outdir\"|" \
    "$src/config.toml" > "$dest/config.toml"
}
for pair in cep_ppo:learned cep_ppo_fixed_sigma:sigma_0_3 prior:prior; do
  for run in "$compare/${pair%%:*}__seed"*; do copy "$run" "${pair#*:}"; done
done
for name in sigma_0_03 sigma_3; do
  for run in "$distinct/${name}__seed"*; do copy "$run" "$name"; done
done
mv "$tmp" "$out"
echo "assembled $out"
