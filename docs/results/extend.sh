#!/usr/bin/env bash
# Extends finished runs of a sweep to more fits and evaluates each one's last checkpoint, two
# at a time (docs/tuning.md, "Does learning move?"):
#
#   bash docs/results/extend.sh SWEEP_DIR OUT_DIR FITS "SEEDS" MEMBER...
#
# Each run SWEEP_DIR/MEMBER__seedK__* is copied to OUT_DIR (once: a second call resumes the
# copies), continued with `train --resume RUN --fits FITS` (the bits of a run configured with
# FITS fits) and evaluated by `train eval RUN` on the source sweep's `eval_episodes`, which
# writes its evaluation.json (the copy's, of the shorter run, is dropped); OUT_DIR/sweep.toml makes them a sweep for `train report` and publish.sh. The
# sweep's own runs are left as they are. TRAIN overrides the binary (default: cargo's release
# build).
set -euo pipefail
if [ $# -lt 5 ]; then
    echo "usage: $0 SWEEP_DIR OUT_DIR FITS \"SEEDS\" MEMBER..." >&2
    exit 2
fi
sweep=$1 out=$2 fits=$3 seeds=$4
shift 4
train=${TRAIN:-}
if [ -z "$train" ]; then
    cargo build --release -q -p train
    train="${CARGO_TARGET_DIR:-target}/release/train"
fi
mkdir -p "$out"
runs=()
for member in "$@"; do
    for seed in $seeds; do
        src=$(find "$sweep" -maxdepth 1 -type d -name "${member}__seed${seed}__*" | sort | head -n 1)
        if [ -z "$src" ] || [ ! -f "$src/summary.json" ]; then
            echo "$0: no finished run of $member seed $seed in $sweep" >&2
            exit 1
        fi
        dst="$out/$(basename "$src")"
        if [ ! -d "$dst" ]; then
            # Whole or not at all; the source's evaluation is of its shorter run.
            rm -rf "$dst.part"
            cp -r "$src" "$dst.part"
            rm -f "$dst.part/evaluation.json"
            mv "$dst.part" "$dst"
        fi
        runs+=("$dst")
    done
done
# The extended runs as a sweep of their own (the source's members, these seeds, `run.fits`
# set to FITS), so that `train report OUT_DIR` and publish.sh read them like any sweep.
python3 - "$sweep/sweep.toml" "$out" "$fits" "$seeds" "$@" <<'PY'
import json, os, sys, tomllib
src, out, fits, seeds, members = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
with open(src, "rb") as f:
    sweep = tomllib.load(f)
def q(v):
    return json.dumps(v, ensure_ascii=False)
lines = ["[sweep]", f"name = {q(os.path.basename(os.path.abspath(out)))}",
         f"seeds = [{', '.join(seeds.split())}]", "parallel = 2", 'out_dir = "runs"',
         f"set = {q(sweep['sweep'].get('set', []) + [f'run.fits={fits}'])}",
         f"eval_episodes = {sweep['sweep'].get('eval_episodes', 30)}"]
for m in sweep["member"]:
    if m["name"] in members:
        lines += ["", "[[member]]"] + [f"{k} = {q(v)}" for k, v in m.items()]
with open(os.path.join(out, "sweep.toml"), "w") as f:
    f.write("\n".join(lines) + "\n")
PY
episodes=$(python3 -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["sweep"].get("eval_episodes", 30))' "$sweep/sweep.toml")
export train fits episodes
printf '%s\0' "${runs[@]}" | xargs -0 -n 1 -P 2 sh -c \
    '"$train" --resume "$1" --fits "$fits" > "$1/extend.log" 2>&1 && "$train" eval "$1" --episodes "$episodes" >> "$1/extend.log" 2>&1 && echo "extended $1"' _
