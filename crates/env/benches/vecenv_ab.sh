#!/usr/bin/env bash
# Two VecEnvs against each other: the rollout and steps benches of two commits, run in turn,
# two passes each, then each case's VecEnv 2-thread / 1-thread ratio.
#   bash crates/env/benches/vecenv_ab.sh OLD_COMMIT NEW_COMMIT > docs/benchmarks/DATE-vecenv.txt
set -euo pipefail
old_commit=$1 new_commit=$2
cd "$(dirname "$0")/../../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/cep-rl/target}"
bins="$(mktemp -d)"
trap 'git worktree remove --force "$bins/tree" 2>/dev/null || true; rm -rf "$bins"' EXIT
for commit in "$old_commit" "$new_commit"; do
  git worktree add -q --detach "$bins/tree" "$commit"
  mkdir -p "$bins/$commit"
  for bench in rl:rollout env:steps; do
    exe=$(cd "$bins/tree" && cargo bench -q -p "${bench%:*}" --bench "${bench#*:}" --no-run --message-format=json 2>/dev/null \
      | python3 -c 'import json,sys; print([m["executable"] for m in map(json.loads, sys.stdin) if m.get("executable")][-1])')
    cp "$exe" "$bins/$commit/${bench#*:}"
  done
  git worktree remove --force "$bins/tree"
done
echo "# VecEnv A/B, $(date -u +%F), $(lscpu | grep -m1 'Model name' | sed 's/.*: *//'), $(nproc) cores; old = $old_commit, new = $new_commit"
export ANCHORS_VENV=/nonexistent
out="$bins/out.txt"
for pass in 1 2; do
  for v in old new; do
    commit=$([ "$v" = old ] && echo "$old_commit" || echo "$new_commit")
    for b in rollout steps; do
      echo "== $(date -u +%FT%TZ) $v $b pass $pass"
      "$bins/$commit/$b"
    done
  done
done | tee "$out"
echo "== VecEnv 2 threads / 1 thread, by case and runner, pass 1 and pass 2"
python3 - "$out" <<'PY'
import collections, re, sys
rows, cur, case, v = collections.defaultdict(list), None, None, {}
for line in open(sys.argv[1]):
    m = re.match(r"== \S+ (old|new) (rollout|steps) pass \d", line)
    if m:
        cur = m[1]
    elif line.startswith(("CEP-PPO rollout", "PuckHit")):
        what = "composed" if line.startswith("CEP") else ("point" if "Point" in line else "arm")
        case, v = (what, "busy" if "CPU-bound" in line else "idle"), {}
    elif m := re.match(r"\s+VecEnv 32 envs, (\d) threads?:\s+(\d+)", line):
        v[m[1]] = int(m[2])
        if m[1] == "2":
            rows[case + (cur,)].append(v["2"] / v["1"])
for k in sorted(rows):
    print(" ".join(k), " ".join(f"{r:.2f}" for r in rows[k]))
PY
