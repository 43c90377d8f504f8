#!/usr/bin/env bash
# Assembles a sweep directory on today's arm from runs of other sweeps on the same code, as if
# the sweep of SWEEP_TOML (a resolved sweep.toml, the one copied into OUT) had run them: member
# NAME's runs of the given seeds are SRC_SWEEP's SRC_MEMBER runs (the same config and seed),
# copied with `run.name` and `run.out_dir` rewritten to what that sweep would have written.
# Checkpoints and event files are left behind, as publish.sh does.
#   bash docs/results/assemble_arm.sh OUT SWEEP_TOML "0 1 2" NAME=SRC_SWEEP/SRC_MEMBER ...
# compare_baselines and ablation_sigma on today's arm (docs/arm.md) are ten_seeds_arm's seeds 0–2
# with arm_rest's:
#   bash docs/results/assemble_arm.sh runs/compare_baselines__arm docs/results/iiwa/compare_baselines/sweep.toml "0 1 2" \
#     cep_ppo=runs/ten_seeds_arm__<t>/cep_ppo cep_ppo_fixed_sigma=runs/arm_rest__<t>/cep_ppo_fixed_sigma \
#     residual_ppo=runs/arm_rest__<t>/residual_ppo bc_ppo=runs/arm_rest__<t>/bc_ppo ppo=runs/arm_rest__<t>/ppo \
#     residual_ppo_std0_0_1=runs/ten_seeds_arm__<t>/residual_ppo_std0_0_1 \
#     bc_ppo_std0_0_1=runs/arm_rest__<t>/bc_ppo_std0_0_1 prior=runs/ten_seeds_arm__<t>/prior
#   bash docs/results/assemble_arm.sh runs/ablation_sigma__arm docs/results/iiwa/ablation_sigma/sweep.toml "0 1 2" \
#     learned=runs/ten_seeds_arm__<t>/cep_ppo sigma_0_03=runs/arm_rest__<t>/sigma_0_03 \
#     sigma_0_3=runs/arm_rest__<t>/cep_ppo_fixed_sigma sigma_3=runs/ten_seeds_arm__<t>/sigma_3 \
#     prior=runs/ten_seeds_arm__<t>/prior
# then: bash docs/results/publish.sh runs/compare_baselines__arm arm/compare_baselines
set -euo pipefail
out="$1"; sweep_toml="$2"; seeds="$3"; shift 3
[ -e "$out" ] && { echo "assemble: $out exists" >&2; exit 2; }
[ -f "$sweep_toml" ] || { echo "assemble: no $sweep_toml" >&2; exit 2; }
tmp="$out.partial"; rm -rf "$tmp"; mkdir -p "$tmp"
cp "$sweep_toml" "$tmp/sweep.toml"
outdir="runs/$(basename "$out")"
fail() { echo "assemble: $*" >&2; rm -rf "$tmp"; exit 1; }
for pair in "$@"; do
  name="${pair%%=*}"; src="${pair#*=}"; sweep="$(dirname "$src")"; member="$(basename "$src")"
  grep -q "^name = \"$name\"" "$sweep_toml" || fail "$sweep_toml has no member $name"
  for seed in $seeds; do
    runs=("$sweep/${member}__seed${seed}__"*)
    [ -f "${runs[0]}/summary.json" ] || fail "no finished run ${member}__seed${seed} in $sweep"
    base="$(basename "${runs[0]}")"
    dest="$tmp/${name}__${base#*__}"
    mkdir -p "$dest"
    for f in metrics.csv summary.json bc_loss.csv; do
      [ -f "${runs[0]}/$f" ] && cp "${runs[0]}/$f" "$dest/"
    done
    sed -e "0,/^name = .*/s//name = \"$name\"/" -e "0,/^out_dir = .*/s||out_dir = \"$outdir\"|" \
      "${runs[0]}/config.toml" > "$dest/config.toml"
  done
done
members="$(grep -c '^\[\[member\]\]' "$sweep_toml")"
[ "$#" -eq "$members" ] || fail "$sweep_toml has $members members, $# given"
mv "$tmp" "$out"
echo "assembled $out"
