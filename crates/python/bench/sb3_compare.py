"""The SB3 cross-check set beside train's runs: from the per-fit CSVs of
``sb3_crosscheck.py`` and the metrics.csv of ``train run``, copied under docs/python/crosscheck/,
the table of docs/python.md (final returns with intervals, wall times) and, with ``--figure``,
the learning curves (needs matplotlib).

    python crates/python/bench/sb3_compare.py [--data docs/python/crosscheck] [--figure PNG]
    python crates/python/bench/sb3_compare.py --collect runs/xcheck   # copies a new set of runs

The final return of a run is the mean episodic return of its last 3 fits (126 000 steps, 90
episodes); over the 3 seeds the table gives the mean and its 95 % Student-t interval (t = 4.30
at 2 degrees of freedom), and the seeds' range. The two sides draw different episode starts (SB3
seeds its envs itself), so the table also gives each run's untouched return on the same
episodes (the return had the puck been left at rest, ``untouched_return``) and the gain over it,
return − untouched, which compares the learners on equal terms, and the first fit in which it
is above −100 (fewer than 3 table contacts, at −1000 each, in the fit's 30 episodes): how fast
the learner stops touching the table, mean over the seeds.
"""

import argparse
import csv
import math
import re
import shutil
from pathlib import Path

DATA = Path(__file__).parents[3] / "docs/python/crosscheck"
LAST = 3
T_975_DF2 = 4.302652729911275
SIDES = [
    ("train", "per-tensor", "train (burn), per-tensor clip"),
    ("sb3", "global", "SB3, global clip"),
    ("sb3", "per-tensor", "SB3, per-tensor clip"),
]
METHODS = ["ppo", "residual_ppo"]


def read(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {
        "steps": [int(r["env_steps"]) for r in rows],
        "return": [float(r["episodic_return"]) for r in rows],
        "untouched": [float(r["untouched_return"]) for r in rows],
        "distance": [float(r["final_distance"]) for r in rows],
        "wall": float(rows[-1]["wall_seconds"]),
    }


def runs(data: Path, side: str, clip: str, method: str):
    """{seed: run} of one side, clip mode and method."""
    out = {}
    for p in sorted((data / side).glob(f"{method}__{clip}__seed*.csv")):
        out[int(re.search(r"seed(\d+)", p.name).group(1))] = read(p)
    return out


def interval(values):
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = T_975_DF2 * sd / math.sqrt(n) if n == 3 else math.nan
    return mean, mean - half, mean + half


def final(run, key="return"):
    return sum(run[key][-LAST:]) / LAST


def first_within(run, within=100.0):
    """The first fit whose return − untouched is above −``within`` (the fit count if none)."""
    gains = [r - u for r, u in zip(run["return"], run["untouched"])]
    return next((k for k, g in enumerate(gains) if g > -within), len(gains))


def table(data: Path = DATA) -> str:
    lines = [
        "| method | PPO | seeds | final return [95 % CI] | seeds' range | untouched return | "
        "return − untouched [95 % CI] | first fit within 100 | final distance | wall time per run |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for method in METHODS:
        for side, clip, label in SIDES:
            rs = runs(data, side, clip, method)
            if not rs:
                continue
            finals = [final(r) for r in rs.values()]
            untouched = [final(r, "untouched") for r in rs.values()]
            mean, lo, hi = interval(finals)
            gain, glo, ghi = interval([f - u for f, u in zip(finals, untouched)])
            dist = sum(final(r, "distance") for r in rs.values()) / len(rs)
            wall = sum(r["wall"] for r in rs.values()) / len(rs)
            lines.append(
                f"| {method} | {label} | {len(rs)} | {mean:.0f} [{lo:.0f}, {hi:.0f}] | "
                f"{min(finals):.0f} … {max(finals):.0f} | {sum(untouched) / len(rs):.0f} | "
                f"{gain:.3f} [{glo:.3f}, {ghi:.3f}] | "
                f"{sum(first_within(r) for r in rs.values()) / len(rs):.1f} | {dist:.3f} m | "
                f"{wall:.0f} s |"
            )
    return "\n".join(lines) + "\n"


def figure(data: Path, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(METHODS), figsize=(11, 4.2), sharey=True)
    colours = dict(zip([label for *_, label in SIDES], ["tab:blue", "tab:orange", "tab:green"]))
    for ax, method in zip(axes, METHODS):
        for side, clip, label in SIDES:
            for k, r in enumerate(runs(data, side, clip, method).values()):
                gain = [a - b for a, b in zip(r["return"], r["untouched"])]
                ax.plot(r["steps"], gain, color=colours[label], alpha=0.8, marker=".",
                        label=label if k == 0 else None)
        ax.set_title(f"{method}, PuckHit point robot")
        ax.set_xlabel("env steps")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("return − untouched return (3 seeds each)")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def collect(src: Path, data: Path):
    """Copies train's metrics.csv (runs/…/train/<method>_point__seed<k>__<time>/) and SB3's CSVs
    into ``data`` under the names ``table`` reads."""
    (data / "train").mkdir(parents=True, exist_ok=True)
    (data / "sb3").mkdir(parents=True, exist_ok=True)
    for d in sorted((src / "train").iterdir()):
        m = re.match(r"(.+)_point__seed(\d+)__", d.name)
        name = f"{m[1]}__per-tensor__seed{m[2]}"
        shutil.copy(d / "metrics.csv", data / "train" / f"{name}.csv")
        shutil.copy(d / "config.toml", data / "train" / f"{name}.toml")
    for p in sorted((src / "sb3").glob("*.csv")):
        shutil.copy(p, data / "sb3" / p.name)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--figure", type=Path)
    ap.add_argument("--collect", type=Path, help="a folder with train/ and sb3/ runs")
    args = ap.parse_args()
    if args.collect:
        collect(args.collect, args.data)
    print(table(args.data), end="")
    if args.figure:
        figure(args.data, args.figure)


if __name__ == "__main__":
    main()
