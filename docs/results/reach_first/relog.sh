#!/usr/bin/env bash
# Re-runs every CEP-PPO and residual PPO run of the first reach sweeps (the paper's rule, 2 s
# episodes) from its recorded config.toml with `run.log_collisions = true`, checks that the
# re-run's metrics.csv equals the published one in every column but the timings, and copies its
# collisions.csv (every collision step: the deepest capsule–obstacle pair, its gap over the last
# three steps, the approach speed, the prior's fallbacks) next to the published metrics.
#   bash docs/results/reach_first/relog.sh            # both sweeps, 2 runs at a time
# The recorded configs predate `env.cep.discrete_barrier`, whose default is now the barrier:
# `--set env.cep.discrete_barrier=false` restores the paper's rule they ran under.
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$root"
train="${TRAIN:-${CARGO_TARGET_DIR:-$root/target}/release/train}"
[ -x "$train" ] || cargo build --release -q -p train
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
relog() {
  local run="$1" out="$tmp/$(basename "$(dirname "$1")")/$(basename "$1")"
  mkdir -p "$out"
  "$train" --config "$run/config.toml" --set env.cep.discrete_barrier=false \
    --set run.log_collisions=true --set "run.out_dir=\"$out\"" > "$out/log.txt" 2>&1
  local again; again="$(ls -d "$out"/*__seed*)"
  python3 - "$run/metrics.csv" "$again/metrics.csv" <<'PY'
import csv, sys
timing = {"steps_per_second", "env_seconds", "composer_cpu_seconds", "physics_cpu_seconds",
          "inference_seconds", "update_seconds", "wall_seconds"}
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
bad = [(x["fit"], k) for x, y in zip(a, b) for k in x if k not in timing and x[k] != y.get(k)]
if len(a) != len(b) or bad:
    sys.exit(f"{sys.argv[1]}: the re-run differs ({len(a)} vs {len(b)} rows; {bad[:5]})")
PY
  cp "$again/collisions.csv" "$run/collisions.csv"
  echo "$run: same metrics, $(($(wc -l < "$run/collisions.csv") - 1)) collision steps logged"
}
export -f relog
export train tmp
ls -d docs/results/reach_first/{compare,compare_bounded}/{cep_ppo,residual_ppo}_*__seed* \
  | xargs -P 2 -I{} bash -c 'relog {}'
