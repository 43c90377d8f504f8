#!/usr/bin/env bash
# Every figure of docs/benchmarks.md's table, in one run on this machine, each beside its anchor or
# its limit, into docs/benchmarks/<date>.txt (or the file given):
#
#   bash docs/benchmarks/bench_all.sh [OUT]
#
# The anchors' virtualenv (PyBullet, Mushroom-RL on PyTorch; $ANCHORS_VENV, default
# /tmp/anchors/venv) is made by crates/env/benches/anchors/setup.sh when missing, and the Python
# package is installed into it from crates/python (maturin, against the target dir below).
# Run it on an otherwise idle machine: the busy cases start their own CPU-bound process.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/cep-rl/target}"
export ANCHORS_VENV="${ANCHORS_VENV:-/tmp/anchors/venv}"
out="${1:-docs/benchmarks/$(date -u +%F).txt}"

[ -x "$ANCHORS_VENV/bin/python" ] || bash crates/env/benches/anchors/setup.sh
"$ANCHORS_VENV/bin/pip" install -q "./crates/python"
cargo build -q --release -p train
for bench in env:steps rl:rollout rl:update; do
  cargo bench -q -p "${bench%:*}" --bench "${bench#*:}" --no-run
done

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
{
  echo "# bash docs/benchmarks/bench_all.sh, $(date -u +%FT%TZ)"
  echo "# host: $(lscpu | grep -m1 'Model name' | sed 's/.*: *//'), $(nproc) cores, L2 $(lscpu | grep -m1 'L2' | sed 's/.*: *//'), $(uname -r); $(rustc --version); commit $(git rev-parse --short HEAD)$(git diff --quiet HEAD || echo ' (with uncommitted changes)')"
  echo "== $(date -u +%FT%TZ) cargo bench -p env --bench steps"
  cargo bench -q -p env --bench steps
  echo "== $(date -u +%FT%TZ) cargo bench -p rl --bench rollout"
  cargo bench -q -p rl --bench rollout
  echo "== $(date -u +%FT%TZ) cargo bench -p rl --bench update"
  cargo bench -q -p rl --bench update
  echo "== $(date -u +%FT%TZ) the default run: train --config configs/cep_ppo.toml (release build)"
  "$ANCHORS_VENV/bin/python" - "$CARGO_TARGET_DIR/release/train" "$tmp" <<'PY'
import resource, subprocess, sys, time
start = time.perf_counter()
subprocess.run([sys.argv[1], "--config", "configs/cep_ppo.toml", "--out", sys.argv[2], "--quiet"],
               check=True, stdout=subprocess.DEVNULL)
wall = time.perf_counter() - start
rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(f"  default run (48 fits, 2 016 000 env steps): wall {wall:.1f} s, peak RSS {rss:.0f} MiB")
PY
  echo "== $(date -u +%FT%TZ) python crates/python/bench/throughput.py --steps 20000"
  "$ANCHORS_VENV/bin/python" crates/python/bench/throughput.py --steps 20000
  echo "== $(date -u +%FT%TZ) python crates/python/bench/throughput.py --steps 20000 --busy"
  "$ANCHORS_VENV/bin/python" crates/python/bench/throughput.py --steps 20000 --busy
} | tee "$tmp/out.txt"
{ echo "== the table (python3 docs/benchmarks/table.py on the output above)"; python3 docs/benchmarks/table.py "$tmp/out.txt"; } | tee -a "$tmp/out.txt"
mv "$tmp/out.txt" "$out"
echo "written: $out"
