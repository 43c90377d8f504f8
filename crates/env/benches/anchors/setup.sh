#!/bin/bash
# A Python virtualenv with the reference implementations the benchmarks compare against
# (PyBullet, Mushroom-RL on PyTorch, Stable-Baselines3, TensorBoard). Not a dependency of cep-rl.
set -e
dir=${ANCHORS_VENV:-/tmp/anchors/venv}
[ -x "$dir/bin/python" ] || python3 -m venv "$dir"
"$dir/bin/pip" install -q stable-baselines3 gymnasium tensorboard pybullet mushroom-rl
echo "anchors venv ready: $dir (run e.g. $dir/bin/python crates/env/benches/anchors/bullet_iiwa_puck.py)"
