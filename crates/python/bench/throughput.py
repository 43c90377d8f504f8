"""Env steps/s from Python, cargo-free: cep_rl's single env, its vector env on Rust
threads, Gymnasium's SyncVectorEnv over the single env, and the PyBullet puck scenes of the
anchors (../shared/anchors/bullet_puck.py, bullet_iiwa_puck.py) run by the same interpreter in
the same session. Each loop draws uniform random actions and resets finished episodes.

    python crates/python/bench/throughput.py [--steps N] [--envs N] [--anchors DIR] [--busy]

The vector env runs twice, on as many Rust threads as cores and on one, so its gain is read in
one run. `--busy` keeps the other core busy with a CPU-bound process for the whole run, as on
a shared machine or a Slurm node that packs tasks onto cores.

Needs the cep_rl package (README, "Python"); the PyBullet rows need pybullet in the same
virtualenv and are left out with a note without it.
"""

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np

import cep_rl


def single(robot, steps):
    env = gymnasium.make("cep_rl/PuckHit-v0", robot=robot)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-2.0, 2.0, (steps, 3))
    t = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t)


def vector(make, n, steps):
    env = make()
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-2.0, 2.0, (steps // n, n, 3))
    t = time.perf_counter()
    for a in actions:
        env.step(a)  # both reset finished envs themselves
    return len(actions) * n / (time.perf_counter() - t)


def anchor(script, steps):
    out = subprocess.run(
        [sys.executable, str(script), str(steps)], capture_output=True, text=True, check=True
    ).stdout
    m = re.search(r"(\d+) env steps/s", out) or re.search(r"steps/s=(\d+)", out)
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--anchors", type=Path, default=Path(__file__).parents[4] / "shared/anchors")
    ap.add_argument("--busy", action="store_true", help="a CPU-bound process beside the run")
    args = ap.parse_args()
    n, steps = args.envs, args.steps
    spinner = None
    if args.busy:
        spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        print("(a CPU-bound process runs beside the loops)")
    try:
        rows = measure(args, n, steps)
    finally:
        if spinner is not None:
            spinner.kill()
            spinner.wait()
    print("| loop | env steps/s |\n|---|---|")
    for label, sps in rows:
        grouped = f"{sps:,.0f}".replace(",", "\u202f")
        print(f"| {label} | {grouped} |")


def measure(args, n, steps):
    rows = []
    for robot in ["point", "iiwa"]:
        rows.append((f"cep_rl/PuckHit-v0 ({robot}), one env", single(robot, steps)))
        rows.append(
            (
                f"CepRlVectorEnv ({robot}), {n} envs on Rust threads",
                vector(lambda: cep_rl.CepRlVectorEnv("puck_hit", n, robot=robot), n, steps),
            )
        )
        rows.append(
            (
                f"CepRlVectorEnv ({robot}), {n} envs on 1 Rust thread",
                vector(
                    lambda: cep_rl.CepRlVectorEnv("puck_hit", n, threads=1, robot=robot), n, steps
                ),
            )
        )
        rows.append(
            (
                f"SyncVectorEnv over cep_rl/PuckHit-v0 ({robot}), {n} envs",
                vector(
                    lambda: gymnasium.vector.SyncVectorEnv(
                        [lambda: gymnasium.make("cep_rl/PuckHit-v0", robot=robot)] * n,
                        autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP,
                    ),
                    n,
                    steps,
                ),
            )
        )
    try:
        import pybullet  # noqa: F401

        for name, script in [("point", "bullet_puck.py"), ("iiwa", "bullet_iiwa_puck.py")]:
            path = args.anchors / script
            if path.exists():
                rows.append((f"PyBullet anchor {script} ({name})", anchor(path, steps)))
    except ImportError:
        print("(no pybullet in this virtualenv: the anchor rows are left out)")
    return rows


if __name__ == "__main__":
    main()
