#!/usr/bin/env python3
"""The tuning stage's choice per method, by the rule docs/tuning.md wrote before the runs.

    python3 docs/results/tuning/select.py            # rewrites docs/results/tuning/chosen.md
    python3 docs/results/tuning/select.py --check    # exits 1 if chosen.md is not what it computes

Reads the committed tuning sweeps (docs/results/tuning/<sweep>/): each run's metrics.csv and the
deterministic evaluation of its last checkpoint, evaluation.json (the sweep writes it,
`sweep.eval_episodes`; `train eval RUN --episodes 30` writes the same). For each method, the setting with the highest mean over the
tuning seeds of the deterministic return is chosen; ties (equal to 0.1) go to the higher mean
exploring return of the last fit. A setting is scored only with every tuning seed evaluated.
"""

import csv
import glob
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "chosen.md")
SWEEPS = ["tune_arm", "tune_arm_std0"]
SEEDS = [100, 101]
# Member name → (method, setting), the setting as the sweep's `set` keys say it.
PATTERNS = [
    (r"cep_learned_sh0_([0-9_]+?)(?:_std0_([0-9_]+))?", "cep_ppo_learned", "sigma_h0", "std0"),
    (r"cep_fixed_sh_([0-9_]+?)(?:_std0_([0-9_]+))?", "cep_ppo_fixed", "sigma_h", "std0"),
    (r"cep_policy_sigma_fixed_std0_([0-9_]+)()", "cep_ppo_policy_sigma_fixed", "std0", None),
    (r"cep_policy_sigma_std0_([0-9_]+)()", "cep_ppo_policy_sigma", "std0", None),
    (r"residual_std0_([0-9_]+)()", "residual_ppo", "std0", None),
    (r"bc_std0_([0-9_]+)()", "bc_ppo", "std0", None),
    (r"ppo_std0_([0-9_]+)()", "ppo", "std0", None),
]


def number(text):
    return float(text.replace("_", "."))


def setting(member):
    """(method, {key: value}) of a tuning member, or None."""
    for pattern, method, key, second in PATTERNS:
        m = re.fullmatch(pattern, member)
        if m:
            values = {key: number(m.group(1))}
            if second:
                values[second] = number(m.group(2)) if m.group(2) else 1.0
            return method, values
    return None


def last_exploring_return(run_dir):
    with open(os.path.join(run_dir, "metrics.csv"), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]["episodic_return"]), len(rows)


def scores():
    """{(method, setting key): {seed: (deterministic, exploring, fits)}}."""
    out = {}
    for sweep in SWEEPS:
        for run_dir in sorted(glob.glob(os.path.join(HERE, sweep, "*__seed*"))):
            member, rest = os.path.basename(run_dir).split("__seed", 1)
            s = setting(member)
            evaluation = os.path.join(run_dir, "evaluation.json")
            if s is None or not os.path.exists(evaluation):
                continue
            with open(evaluation, encoding="utf-8") as f:
                det = json.load(f)["episodic_return"]
            seed = int(rest.split("__")[0])
            exploring, fits = last_exploring_return(run_dir)
            key = (s[0], tuple(sorted(s[1].items())))
            out.setdefault(key, {})[seed] = (det, exploring, fits)
    return out


def table():
    by_method = {}
    for (method, values), seeds in scores().items():
        if sorted(seeds) != SEEDS:
            continue
        det = sum(v[0] for v in seeds.values()) / len(seeds)
        exp = sum(v[1] for v in seeds.values()) / len(seeds)
        by_method.setdefault(method, []).append((values, det, exp))
    lines = [
        "# The tuning stage's choice",
        "",
        "Made by `python3 docs/results/tuning/select.py` from the committed tuning sweeps and their",
        "checkpoints' evaluation (docs/tuning.md has the protocol). Mean over seeds "
        + ", ".join(map(str, SEEDS))
        + " of the last checkpoint's deterministic return on 30 episodes, and of the last fit's",
        "exploring return; the chosen setting in bold.",
        "",
        "| method | setting | deterministic return | exploring return |",
        "| --- | --- | ---: | ---: |",
    ]
    for method in sorted(by_method):
        rows = sorted(by_method[method], key=lambda r: r[0])
        best = max(rows, key=lambda r: (round(r[1], 1), r[2]))
        for values, det, exp in rows:
            text = ", ".join(f"{k} = {v:g}" for k, v in values)
            cells = [method, text, f"{det:.1f}", f"{exp:.1f}"]
            if (values, det, exp) == best:
                cells = [f"**{c}**" for c in cells]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main():
    text = table()
    if "--check" in sys.argv:
        with open(OUT, encoding="utf-8") as f:
            if f.read() != text:
                sys.exit("chosen.md is not what select.py computes; run it without --check")
        return
    with open(OUT, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
