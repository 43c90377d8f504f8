#!/usr/bin/env bash
# README's two viewer screenshots, docs/figures/viewer_puck_hit.png and viewer_reactive.png: the
# rerun viewer of the pinned version (rerun-sdk==0.36.3) under Xvfb, rendering with Mesa's
# software Vulkan (lavapipe), on
#   - the first evaluation episode of RUN_DIR (`train eval --rerun`), and
#   - CEP's episode from start 0 in "3 Obstacles" (`train reactive --rerun`).
#
#   bash docs/figures/viewer_screenshots.sh RUN_DIR
#
# RUN_DIR: a PuckHit run with a checkpoint; the committed pictures are of
# runs/ten_seeds_arm__<time>/cep_ppo__seed0__<time> (`train sweep --config ten_seeds_arm.toml`).
# Needs xvfb and mesa-vulkan-drivers (Debian: apt-get install xvfb mesa-vulkan-drivers) and
# python3; makes a virtualenv with rerun-sdk (and its pillow) in a temporary directory.
set -euo pipefail
cd "$(dirname "$0")/../.."
run_dir="${1:?usage: viewer_screenshots.sh RUN_DIR}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

cargo build --release -p train --features viewer
train="${CARGO_TARGET_DIR:-target}/release/train"
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q rerun-sdk==0.36.3
"$work/venv/bin/rerun" analytics disable > /dev/null

"$train" eval "$run_dir" --episodes 1 --rerun "$work/puck_hit.rrd"
"$train" reactive --config reactive_3d.toml --out "$work/bench" --quiet \
  --set reactive.starts=1 --set 'reactive.methods=["cep"]' \
  --set 'reactive.environments=["three_obstacles"]' --rerun "$work/reactive"

# The screen is larger than the window so that the pointer (at its centre) shows no tooltip.
shoot() {
  xvfb-run -a -s "-screen 0 6600x3800x24" "$work/venv/bin/rerun" "$1" \
    --screenshot-to "$2" --window-size 1600x900 > "$work/viewer.log" 2>&1 || true
  grep -q "Screenshot saved" "$work/viewer.log" || { cat "$work/viewer.log"; exit 1; }
}
shoot "$work/puck_hit.rrd" "$work/puck_hit.png"
shoot "$work/reactive/cep__3_obstacles.rrd" "$work/reactive.png"

"$work/venv/bin/python" - "$work" <<'PY'
import sys
from PIL import Image
work = sys.argv[1]
for name, out in [("puck_hit", "viewer_puck_hit"), ("reactive", "viewer_reactive")]:
    im = Image.open(f"{work}/{name}.png").convert("RGB").resize((1600, 900), Image.LANCZOS)
    im.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(f"docs/figures/{out}.png", optimize=True)
    print(f"docs/figures/{out}.png")
PY
