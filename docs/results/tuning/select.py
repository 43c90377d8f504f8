#!/usr/bin/env python3
"""The tuning stage's choice per method, by the rule docs/tuning.md wrote before the runs.

    python3 docs/results/tuning/select.py            # rewrites docs/results/tuning/chosen.md
    python3 docs/results/tuning/select.py --check    # exits 1 if chosen.md is not what it computes
    python3 docs/results/tuning/select.py --check FILE   # the same against another copy
    python3 docs/results/tuning/select.py --final > configs/compare_arm_tuned.toml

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


def chosen():
    """{method: (settings, deterministic, exploring)} of the chosen setting per method, and the
    table's rows by method."""
    by_method = {}
    for (method, values), seeds in scores().items():
        if sorted(seeds) != SEEDS:
            continue
        det = sum(v[0] for v in seeds.values()) / len(seeds)
        exp = sum(v[1] for v in seeds.values()) / len(seeds)
        by_method.setdefault(method, []).append((values, det, exp))
    best = {
        m: max(rows, key=lambda r: (round(r[1], 1), r[2])) for m, rows in by_method.items()
    }
    return best, by_method


def table():
    best_of, by_method = chosen()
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
        best = best_of[method]
        for values, det, exp in rows:
            text = ", ".join(f"{k} = {v:g}" for k, v in values)
            cells = [method, text, f"{det:.1f}", f"{exp:.1f}"]
            if (values, det, exp) == best:
                cells = [f"**{c}**" for c in cells]
            lines.append("| " + " | ".join(cells) + " |")
    lines += ceiling()
    return "\n".join(lines) + "\n"


def ceiling():
    """The ceiling's summary from ceiling.csv (crates/train/examples/ceiling.rs)."""
    path = os.path.join(HERE, "ceiling.csv")
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    n = len(rows)
    prior = sum(float(r["prior_return"]) for r in rows) / n
    best = sum(float(r["best_return"]) for r in rows) / n
    contacts = sum(float(r["best_collisions"]) for r in rows)
    better = sum(float(r["best_return"]) > float(r["prior_return"]) for r in rows)
    return [
        "",
        "## The ceiling",
        "",
        "The best return the search over the prior's strike parameters found on each of the "
        "evaluation episodes (ceiling.csv), against the prior's own on the same episodes.",
        "",
        "| episodes | prior's mean return | ceiling's mean return | episodes the search improved | ceiling's table contacts |",
        "| ---: | ---: | ---: | ---: | ---: |",
        f"| {n} | {prior:.1f} | {best:.1f} | {better} | {contacts:.0f} |",
    ]


# The final sweep's members: (name, label, config, method, its setting's `--set` keys). The
# learned Σ_H of each reading gets the fixed member from the same start beside it.
CONFIGS = {
    "cep_ppo_learned": ("cep_ppo.toml", "CEP-PPO, learned Σ_H head"),
    "cep_ppo_fixed": ("cep_ppo_fixed_sigma.toml", "CEP-PPO, fixed σ_H"),
    "cep_ppo_policy_sigma": ("cep_ppo_policy_sigma.toml", "CEP-PPO, Σ_H the policy's learned σ"),
    "cep_ppo_policy_sigma_fixed": (
        "cep_ppo_policy_sigma_fixed.toml",
        "CEP-PPO, Σ_H the policy's fixed σ",
    ),
    "residual_ppo": ("residual_ppo.toml", "Residual PPO"),
    "bc_ppo": ("bc_ppo.toml", "BC + PPO (KL)"),
    "ppo": ("ppo.toml", "PPO"),
}
KEYS = {"sigma_h0": "method.sigma_h0", "sigma_h": "method.sigma_h", "std0": "ppo.std0"}


def final_sweep():
    """The final sweep's TOML: every method's chosen setting on seeds 0–9, the fixed member
    from each learned one's start, and the prior."""
    best, _ = chosen()
    members = []
    for method, (config, label) in CONFIGS.items():
        if method not in best:
            sys.exit(f"no complete tuning result for {method}")
        values = dict(best[method][0])
        members.append((method, label, config, values))
    same_start = [
        ("cep_ppo_learned", "cep_ppo_fixed", lambda v: {"sigma_h": v["sigma_h0"], "std0": v["std0"]}),
        ("cep_ppo_policy_sigma", "cep_ppo_policy_sigma_fixed", lambda v: dict(v)),
    ]
    for learned, fixed, start in same_start:
        v = start(dict(best[learned][0]))
        if v != dict(best[fixed][0]):
            config, label = CONFIGS[fixed]
            members.append((f"{fixed}_same_start", f"{label}, from {learned}'s start", config, v))
    out = [
        "# Sweep: the arm comparison's reported runs (docs/tuning.md): every method at the setting",
        "# its tuning chose (docs/results/tuning/chosen.md), on seeds 0–9, which tuning did not use;",
        "# each learned Σ_H with the fixed member from the same start beside it; the prior alone.",
        "# Generated from the choice by `python3 docs/results/tuning/select.py --final`.",
        "#   cargo run --release -p train -- --config compare_arm_tuned.toml",
        "",
        "[sweep]",
        "seeds = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]",
        "parallel = 0        # runs at once; 0 = the machine's cores",
        'out_dir = "runs"',
        "set = []",
        "eval_episodes = 30  # each run's last checkpoint, deterministic (evaluation.json)",
    ]
    for name, label, config, values in members:
        text = ", ".join(f"{k} = {v:g}" for k, v in sorted(values.items()))
        sets = ", ".join(f'"{KEYS[k]}={v}"' for k, v in sorted(values.items()))
        out += ["", "[[member]]", f'name = "{name}"', f'label = "{label} ({text})"']
        out += [f'config = "{config}"', f"set = [{sets}]"]
    out += ["", "[[member]]", 'name = "prior"', 'label = "prior a* (no learning)"']
    out += ['config = "prior.toml"']
    return "\n".join(out) + "\n"


def main():
    if "--final" in sys.argv:
        sys.stdout.write(final_sweep())
        return
    text = table()
    if "--check" in sys.argv:
        i = sys.argv.index("--check")
        against = sys.argv[i + 1] if len(sys.argv) > i + 1 else OUT
        with open(against, encoding="utf-8") as f:
            if f.read() != text:
                sys.exit("chosen.md is not what select.py computes; run it without --check")
        return
    with open(OUT, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
