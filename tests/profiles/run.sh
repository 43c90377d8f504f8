#!/usr/bin/env bash
# Dev and release builds give the same numbers: the same 2-fit CEP-PPO run (the tiny learner of
# crates/train/tests/common) with `cargo run -p train` (dev profile, README's command) and
# `cargo run --release -p train`, and every metrics.csv column but the timings compared as
# text, which is every bit of every f64. Fails naming the first column and fit that differ.
#
#   bash tests/profiles/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/cep-rl/target}"
work="$(mktemp -d /tmp/cep-rl-profiles.XXXXXX)"
trap 'rm -rf "$work"' EXIT

cat > "$work/tiny.toml" <<'TOML'
[run]
name = "tiny"
fits = 2
checkpoint_every = 0

[method]
kind = "cep_ppo_learned"

[env]
episode_steps = 100

[ppo]
steps_per_fit = 400
num_envs = 2
actor_hidden = [16]
critic_hidden = [16]
batch_actor = 64
batch_critic = 64

[prior.optimizer]
samples = 64
iterations = 2
reuse_noise = true
TOML

# The dev binary as README's `cargo run -p train` builds it; the release binary as README's test
# command (`cargo test --release --workspace`) builds it, so that CI, which has just run that
# command, compiles nothing more for it.
cargo build -q -p train
cargo test -q --release --workspace --no-run
for profile in dev release; do
  dir="$CARGO_TARGET_DIR/$([ "$profile" = release ] && echo release || echo debug)"
  "$dir/train" --quiet --config "$work/tiny.toml" --out "$work/$profile" >/dev/null
done

timing="steps_per_second env_seconds composer_cpu_seconds physics_cpu_seconds inference_seconds update_seconds wall_seconds"
strip() {
  awk -F, -v drop="$timing" '
    NR == 1 { n = split(drop, d, " "); for (i = 1; i <= NF; i++) { keep[i] = 1; name[i] = $i
              for (j = 1; j <= n; j++) if ($i == d[j]) keep[i] = 0 } }
    { line = ""; for (i = 1; i <= NF; i++) if (keep[i]) line = line name[i] "=" $i " "; print line }' "$1"
}
dev_csv=$(ls "$work"/dev/*/metrics.csv)
rel_csv=$(ls "$work"/release/*/metrics.csv)
if ! diff <(strip "$dev_csv") <(strip "$rel_csv") >"$work/diff"; then
  echo "profiles: dev and release runs differ:" >&2
  head -n 8 "$work/diff" >&2
  exit 1
fi
rows=$(($(wc -l <"$rel_csv") - 1))
[ "$rows" -eq 2 ] || { echo "profiles: expected 2 fits, got $rows" >&2; exit 1; }
echo "profiles: dev and release give the same bits over $rows fits ($(head -1 "$rel_csv" | tr , '\n' | wc -l) columns, timings aside)"
