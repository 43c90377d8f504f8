#!/usr/bin/env bash
# Extends finished runs of a sweep to more fits and evaluates each one's last checkpoint, two
# at a time (docs/tuning.md, "Does learning move?"):
#
#   bash docs/results/arm_tuned_extended/extend.sh SWEEP_DIR OUT_DIR FITS "SEEDS" MEMBER...
#
# Each run SWEEP_DIR/MEMBER__seedK__* is copied to OUT_DIR (once: a second call resumes the
# copies), continued with `train --resume RUN --fits FITS` (the bits of a run configured with
# FITS fits) and evaluated by `train eval RUN --episodes 30`, which rewrites its
# evaluation.json. The sweep's own runs are left as they are. TRAIN overrides the binary
# (default: cargo's release build).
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
        [ -d "$dst" ] || cp -r "$src" "$dst"
        runs+=("$dst")
    done
done
export train fits
printf '%s\n' "${runs[@]}" | xargs -P 2 -I{} sh -c \
    '"$train" --resume "$1" --fits "$fits" > "$1/extend.log" 2>&1 && "$train" eval "$1" --episodes 30 >> "$1/extend.log" 2>&1 && echo "extended $1"' _ {}
