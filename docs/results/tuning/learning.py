#!/usr/bin/env python3
"""Does learning move? Per member of a sweep: PPO's approx-KL and clip fraction per fit, and
the policy's σ and its deterministic σ_H at the first and the last fit, over its runs.

    python3 docs/results/tuning/learning.py SWEEP_DIR [SWEEP_DIR ...] > table.md
    python3 docs/results/tuning/learning.py --check TABLE.md SWEEP_DIR ...   # exit 1 on a mismatch

approx-KL and clip fraction are metrics.csv's (the mean over the fit's minibatches of
E[ratio − 1 − log ratio] and of |ratio − 1| > ε); σ is `mean_std` (the policy's std after the
fit's update, mean over action dimensions); σ_H is the named column `policy_sigma_h` (the
deterministic policy's σ_H over the fit's visited states), where the method has one.
"""

import csv
import glob
import os
import sys


def runs(sweep):
    by_member = {}
    for d in sorted(glob.glob(os.path.join(sweep, "*__seed*"))):
        member = os.path.basename(d).split("__seed")[0]
        path = os.path.join(d, "metrics.csv")
        if not os.path.exists(path):
            continue
        with open(path, encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        if rows:
            by_member.setdefault(member, []).append(rows)
    return by_member


def mean(xs):
    xs = [x for x in xs if x == x]
    return sum(xs) / len(xs) if xs else float("nan")


def col(rows, name):
    return [float(r[name]) if r.get(name) not in (None, "") else float("nan") for r in rows]


def fmt(v, digits):
    return "—" if v != v else f"{v:.{digits}f}"


def table(sweeps):
    lines = [
        "| sweep | member | runs | fits | approx-KL per fit | clip fraction | σ first → last | σ_H first → last |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for sweep in sweeps:
        name = os.path.basename(os.path.normpath(sweep)).split("__")[0]
        for member, all_rows in runs(sweep).items():
            if "approx_kl" not in all_rows[0][0] or all(
                r["approx_kl"] in ("NaN", "nan") for r in all_rows[0]
            ):
                continue  # the prior: no learning
            kl = mean([mean(col(r, "approx_kl")) for r in all_rows])
            clip = mean([mean(col(r, "clip_fraction")) for r in all_rows])
            std = [col(r, "mean_std") for r in all_rows]
            sh = [col(r, "policy_sigma_h") for r in all_rows]
            fits = min(len(r) for r in all_rows)
            first_last = lambda series: (mean([s[0] for s in series]), mean([s[-1] for s in series]))
            s0, s1 = first_last(std)
            h0, h1 = first_last(sh)
            sh_text = "—" if h0 != h0 else f"{h0:.3f} → {h1:.3f}"
            lines.append(
                f"| {name} | {member} | {len(all_rows)} | {fits} | {fmt(kl, 4)} | {fmt(clip, 3)} | "
                f"{s0:.3f} → {s1:.3f} | {sh_text} |"
            )
    return "\n".join(lines) + "\n"


def main():
    args = sys.argv[1:]
    if args and args[0] == "--check":
        want, sweeps = args[1], args[2:]
        with open(want, encoding="utf-8") as f:
            text = f.read()
        got = table(sweeps)
        if got not in text:
            sys.exit(f"{want} does not hold the table learning.py computes from {sweeps}")
        return
    sys.stdout.write(table(args))


if __name__ == "__main__":
    main()
