#!/usr/bin/env bash
# The last checkpoints of a sweep's learners, deterministic: `train eval RUN --episodes 30` (a_H =
# μ_θ(s) on seeds 1 000 000 + k, the same for every run) for every run but the prior's, one CSV row
# each. Checkpoints are not committed, so this runs on the sweep directory under runs/:
#   bash docs/results/eval_checkpoints.sh runs/ten_seeds_arm__<time> > docs/results/arm/ten_seeds_eval.csv
set -euo pipefail
sweep="$1"
root="$(cd "$(dirname "$0")/../.." && pwd)"
train="${TRAIN:-${CARGO_TARGET_DIR:-$root/target}/release/train}"
[ -x "$train" ] || { echo "eval_checkpoints: no $train; build with cargo build --release -p train" >&2; exit 2; }
name="$(basename "$sweep")"; name="${name%__*}"
echo "sweep,member,seed,episodes,return,collisions_per_episode,final_distance"
for run in "$sweep"/*__seed*; do
  run_name="$(basename "$run")"
  member="${run_name%%__seed*}"
  [ "$member" = prior ] && continue
  seed="${run_name#*__seed}"; seed="${seed%%__*}"
  line="$("$train" eval "$run" --episodes 30)"
  # "<dir>: 30 episode(s), return R, collisions/episode C, final distance D m"
  read -r episodes ret col dist < <(echo "$line" | sed -E 's/.*: ([0-9]+) episode\(s\), return ([-0-9.]+), collisions\/episode ([0-9.]+), final distance ([0-9.]+) m/\1 \2 \3 \4/')
  echo "$name,$member,$seed,$episodes,$ret,$col,$dist"
done
