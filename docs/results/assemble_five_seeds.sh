#!/usr/bin/env bash
# Assembles the five_seeds_arm sweep directory (configs/five_seeds_arm.toml) from a
# compare_baselines sweep (its cep_ppo and residual_ppo_std0_0_1 runs, seeds 0–2) and a folder
# with the same two members' seeds 3 and 4, run alone on the same commit:
#   for m in cep_ppo residual_ppo_std0_0_1; do for s in 3 4; do
#     cargo run --release -p train -- run --config runs/compare_baselines__<t>/${m}__seed0__<t>/config.toml --seed $s --out runs/five_seeds --quiet
#   done; done
#   bash docs/results/assemble_five_seeds.sh runs/compare_baselines__<t> runs/five_seeds runs/five_seeds_arm__<t>
# then: bash docs/results/publish.sh runs/five_seeds_arm__<t> iiwa/five_seeds
# The runs keep their names; `run.out_dir` is rewritten to the sweep directory's, as the sweep
# would have written it. sweep.toml is configs/five_seeds_arm.toml's resolved form.
set -euo pipefail
compare="$1"; extra="$2"; out="$3"
root="$(cd "$(dirname "$0")/../.." && pwd)"
[ -e "$out" ] && { echo "assemble: $out exists" >&2; exit 2; }
[ -f "$compare/sweep.toml" ] || { echo "assemble: $compare has no sweep.toml" >&2; exit 2; }
tmp="$out.partial"; rm -rf "$tmp"; mkdir -p "$tmp"
outdir="runs/$(basename "$out")"
cat > "$tmp/sweep.toml" <<'TOML'
[sweep]
name = "five_seeds_arm"
seeds = [
    0,
    1,
    2,
    3,
    4,
]
parallel = 0
out_dir = "runs"
set = []

[[member]]
name = "cep_ppo"
label = "CEP-PPO (learned Σ_H)"
config = "configs/cep_ppo.toml"
set = []

[[member]]
name = "residual_ppo_std0_0_1"
label = "Residual PPO (std0 = 0.1)"
config = "configs/residual_ppo.toml"
set = ["ppo.std0=0.1"]
[slurm]
cpus_per_task = 2
mem = "4G"
time = "04:00:00"
partition = ""
max_parallel = 0
extra = []
train = ""
TOML
copy() { # SRC_RUN
  local src="$1" dest="$tmp/$(basename "$1")"
  [ -f "$src/summary.json" ] || { echo "assemble: $src is unfinished" >&2; rm -rf "$tmp"; exit 1; }
  mkdir -p "$dest"
  for f in metrics.csv summary.json bc_loss.csv; do [ -f "$src/$f" ] && cp "$src/$f" "$dest/"; done
  sed -e "0,/^out_dir = .*/s||out_dir = \"$outdir\"|" "$src/config.toml" > "$dest/config.toml"
}
for m in cep_ppo residual_ppo_std0_0_1; do
  for s in 0 1 2; do for run in "$compare/${m}__seed${s}__"*; do copy "$run"; done; done
  for s in 3 4; do for run in "$extra/${m}__seed${s}__"*; do copy "$run"; done; done
done
mv "$tmp" "$out"
echo "assembled $out"
