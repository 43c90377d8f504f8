#!/usr/bin/env python3
"""README's results tables, one per task, computed from the committed sweeps and benchmark CSVs.

    python3 docs/results/headline.py            # rewrites docs/results/headline.md
    python3 docs/results/headline.py --check    # exits 1 if headline.md is not what it computes

Every number comes from a committed file: a sweep's summary.md (its member table: the final
fit's return over seeds, training contacts), its statistics.csv (the probability of improvement
with its bootstrap interval, as `train report` computes it), the evaluation CSV of the last
checkpoints and the reactive benchmark's results.csv. README.md copies these tables, and
crates/train/tests/docs_tables.rs checks README's rows against this file.
"""

import csv
import os
import sys
import tomllib

DOCS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
OUT = os.path.join(DOCS, "results", "headline.md")

# The arm: the ten-seed sweep on today's arm, and its last checkpoints' evaluation.
ARM = "results/arm/ten_seeds"
ARM_EVAL = "results/arm/ten_seeds_eval.csv"
ARM_REFERENCE = "CEP-PPO (learned Σ_H)"
# Reaching: the four methods in both scenes (600 000 steps), and CEP-PPO's long runs.
REACH = "results/reach/compare"
REACH_LONG = ["results/reach/long", "results/reach/long_cross"]
# The reactive benchmark on the calibrated scenes, and the barrier variant on the same scenes.
REACTIVE = [
    ("3-D", "reactive/calibrated_3d/results.csv"),
    ("6-D", "reactive/calibrated_6d/results.csv"),
]
REACTIVE_BARRIER = ("3-D", "reactive/barrier_calibrated_3d/results.csv")
METHODS = {
    "rmp": "Riemannian Motion Policies",
    "apf": "Artificial Potential Fields",
    "cep": "Composable Energy Policies",
    "cep_exact": "CEP, exact argmax (ours)",
    "cep_slow_approach": "CEP + slow approach (ours)",
    "cep_barrier": "CEP + discrete barrier (ours)",
}


def read(rel):
    with open(os.path.join(DOCS, rel), encoding="utf-8") as f:
        return f.read()


def member_table(sweep):
    """The member table of a sweep's summary.md, as dicts by header."""
    lines = [l for l in read(f"{sweep}/summary.md").splitlines() if l.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = []
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) != len(header):
            break  # the next table (per run) starts
        rows.append(dict(zip(header, cells)))
    return rows


def improvement(sweep, x, y):
    """P(x better than y) on the final fit's return, with its interval, from statistics.csv."""
    with open(os.path.join(DOCS, sweep, "statistics.csv"), encoding="utf-8") as f:
        for r in csv.DictReader(f):
            if (
                r["score"] == "final_return"
                and r["statistic"] == "probability_of_improvement"
                and (r["member"], r["versus"]) == (x, y)
            ):
                return f"{float(r['estimate']):.2f} [{float(r['ci_low']):.2f}, {float(r['ci_high']):.2f}]"
    raise SystemExit(f"{sweep}/statistics.csv has no P({x} > {y})")


def labels(sweep):
    """Member name → label, from sweep.toml (a label defaults to the name). Labels key the rows
    of summary.md and statistics.csv, so they must be unique."""
    with open(os.path.join(DOCS, sweep, "sweep.toml"), "rb") as f:
        members = tomllib.load(f)["member"]
    out = {m["name"]: m.get("label") or m["name"] for m in members}
    if len(set(out.values())) != len(out):
        raise SystemExit(f"{sweep}/sweep.toml: two members share a label")
    return out


def checkpoint_range(member):
    """The last checkpoints' deterministic returns of a member, min to max over seeds, and their
    most table contacts per episode."""
    with open(os.path.join(DOCS, ARM_EVAL), encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["member"] == member]
    if not rows:
        return "—", "—"
    returns = [float(r["return"]) for r in rows]
    contacts = max(float(r["collisions_per_episode"]) for r in rows)
    return f"{min(returns):.1f} to {max(returns):.1f}", f"{contacts:.2f}"


def arm():
    rows = member_table(ARM)
    names = {v: k for k, v in labels(ARM).items()}
    out = [
        "## Arm",
        "",
        "| method | runs | final return | P(CEP-PPO better) | training table contacts | last checkpoints' returns | their most contacts / episode |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r["member"]
        p = "—" if m == ARM_REFERENCE else improvement(ARM, ARM_REFERENCE, m)
        ckpt, most = ("—", "—") if r["method"].startswith("prior") else checkpoint_range(names[m])
        out.append(
            f"| {m} | {r['seeds']} | {r['final return']} | {p} | {r['training collisions']} "
            f"| {ckpt} | {most} |"
        )
    return out


ARM_TUNED = "results/arm_tuned"
ARM_TUNED_REFERENCE = "cep_ppo_learned"
CEILING = "results/tuning/ceiling.csv"


def stat(sweep, score, statistic, member, versus=""):
    """(estimate, low, high) of a statistics.csv row."""
    with open(os.path.join(DOCS, sweep, "statistics.csv"), encoding="utf-8") as f:
        for r in csv.DictReader(f):
            if (r["score"], r["statistic"], r["member"], r["versus"]) == (
                score,
                statistic,
                member,
                versus,
            ):
                return float(r["estimate"]), float(r["ci_low"]), float(r["ci_high"])
    raise SystemExit(f"{sweep}/statistics.csv has no {score} {statistic} of {member} {versus}")


def iqm(xs):
    v = sorted(xs)
    cut = len(v) // 4 if len(v) >= 4 else 0
    kept = v[cut : len(v) - cut]
    return sum(kept) / len(kept)


def bootstrap_iqm(xs, seed, resamples=2000):
    """The IQM of `xs` with a 95 % percentile interval from `resamples` resamples (seeded)."""
    import random

    rng = random.Random(seed)
    draws = sorted(iqm([rng.choice(xs) for _ in xs]) for _ in range(resamples))
    return iqm(xs), draws[int(0.025 * resamples)], draws[int(0.975 * resamples) - 1]


def evaluations(sweep, key="episodic_return"):
    """Member name → `key` of its runs' evaluation.json (the deterministic return), by seed
    order."""
    out = {}
    import glob
    import json

    for d in sorted(glob.glob(os.path.join(DOCS, sweep, "*__seed*"))):
        name, rest = os.path.basename(d).split("__seed", 1)
        path = os.path.join(d, "evaluation.json")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                out.setdefault(name, []).append(json.load(f)[key])
    return out


def ceiling_return():
    with open(os.path.join(DOCS, CEILING), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return sum(float(r["best_return"]) for r in rows) / len(rows)


def show(t, digits=1):
    return f"{t[0]:.{digits}f} [{t[1]:.{digits}f}, {t[2]:.{digits}f}]"


# The paper's three claims, as the pairs of members that test them (X, Y): CEP-PPO (either
# reading of Σ_H, learned) against residual RL and BC + RL; learned against fixed Σ_H, from the
# same start and against the tuned fixed one.
ARM_TUNED_CLAIMS = [
    ("CEP-PPO beats residual RL and BC + RL", [
        ("cep_ppo_learned", "residual_ppo"),
        ("cep_ppo_learned", "bc_ppo"),
        ("cep_ppo_policy_sigma", "residual_ppo"),
        ("cep_ppo_policy_sigma", "bc_ppo"),
    ]),
    ("learned Σ_H beats fixed", [
        ("cep_ppo_learned", "cep_ppo_fixed_same_start"),
        ("cep_ppo_learned", "cep_ppo_fixed"),
        ("cep_ppo_policy_sigma", "cep_ppo_policy_sigma_fixed"),
    ]),
]
SCORES = [
    ("exploring, final fit", "final_return"),
    ("exploring, last quarter", "last_quarter_return"),
    ("deterministic", "deterministic_return"),
]


def arm_tuned_claims():
    """Each claim's pairs, on each score: P(X better than Y) with its interval, from the sweep's
    statistics.csv, and whether the interval excludes one half ("separated")."""
    names = labels(ARM_TUNED)
    out = [
        "## Arm, tuned: the paper's claims",
        "",
        "| claim | X | Y | score | P(X better than Y) | separated |",
        "|---|---|---|---|---|---|",
    ]
    for claim, pairs in ARM_TUNED_CLAIMS:
        for x, y in pairs:
            for score, key in SCORES:
                est, lo, hi = stat(ARM_TUNED, key, "probability_of_improvement", names[x], names[y])
                sep = f"yes, {names[x]}" if lo > 0.5 else f"yes, {names[y]}" if hi < 0.5 else "no"
                out.append(f"| {claim} | {names[x]} | {names[y]} | {score} | {est:.2f} [{lo:.2f}, {hi:.2f}] | {sep} |")
    return out


ARM_EXTENDED = "results/arm_tuned_extended"


def arm_tuned_extended():
    """The extended runs beside the same runs at the sweep's length: per member and seed, the
    final fit's exploring return and the last checkpoint's deterministic return at both
    lengths, and each member's mean; once the extension is published."""
    import glob
    import json

    if not os.path.exists(os.path.join(DOCS, ARM_EXTENDED, "summary.md")):
        return []
    names = labels(ARM_EXTENDED)
    out = [
        "## Arm, tuned, extended",
        "",
        "| method | seed | fits | exploring return, final fit | deterministic return | fits, extended | exploring return, final fit, extended | deterministic return, extended |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def scores(d):
        with open(os.path.join(d, "metrics.csv"), encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        with open(os.path.join(d, "evaluation.json"), encoding="utf-8") as f:
            det = json.load(f)["episodic_return"]
        return len(rows), float(rows[-1]["episodic_return"]), det

    for name, label in names.items():
        totals = []
        for d in sorted(glob.glob(os.path.join(DOCS, ARM_EXTENDED, f"{name}__seed*"))):
            run = os.path.basename(d)
            seed = run.split("__seed", 1)[1].split("__")[0]
            short = scores(os.path.join(DOCS, ARM_TUNED, run))
            long = scores(d)
            totals.append(short[1:] + long[1:])
            out.append(
                f"| {label} | {seed} | {short[0]} | {short[1]:.1f} | {short[2]:.1f} "
                f"| {long[0]} | {long[1]:.1f} | {long[2]:.1f} |"
            )
        mean = [sum(t[k] for t in totals) / len(totals) for k in range(4)]
        out.append(
            f"| {label} | mean | {short[0]} | {mean[0]:.1f} | {mean[1]:.1f} "
            f"| {long[0]} | {mean[2]:.1f} | {mean[3]:.1f} |"
        )
    return out


def arm_tuned():
    """README's tuned arm table, once the reported sweep is complete (its summary.md exists)."""
    if not os.path.exists(os.path.join(DOCS, ARM_TUNED, "summary.md")):
        return []
    names = labels(ARM_TUNED)
    ref = names[ARM_TUNED_REFERENCE]
    rows = {r["member"]: r for r in member_table(ARM_TUNED)}
    evals = evaluations(ARM_TUNED)
    prior = sum(evals["prior"]) / len(evals["prior"])
    gap = ceiling_return() - prior
    out = [
        "## Arm, tuned",
        "",
        "| method | runs | exploring return, final fit | exploring return, last quarter | deterministic return | P(CEP-PPO better), deterministic | P(CEP-PPO better), exploring | share of the prior–ceiling gap | training table contacts | evaluation table contacts / episode, most |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    contacts = {m: max(v) for m, v in evaluations(ARM_TUNED, "collisions_per_episode").items()}
    for k, (name, label) in enumerate(names.items()):
        final = stat(ARM_TUNED, "final_return", "iqm", label)
        quarter = stat(ARM_TUNED, "last_quarter_return", "iqm", label)
        det = stat(ARM_TUNED, "deterministic_return", "iqm", label)
        if name == ARM_TUNED_REFERENCE or name == "prior":
            p_det = p_exp = "—"
        else:
            p_det = show(stat(ARM_TUNED, "deterministic_return", "probability_of_improvement", ref, label), 2)
            p_exp = show(stat(ARM_TUNED, "final_return", "probability_of_improvement", ref, label), 2)
        share = "—" if name == "prior" else show(
            bootstrap_iqm([(r - prior) / gap for r in evals[name]], 1000 + k), 2
        )
        out.append(
            f"| {label} | {rows[label]['seeds']} | {show(final)} | {show(quarter)} | {show(det)} "
            f"| {p_det} | {p_exp} | {share} | {rows[label]['training collisions']} | {contacts[name]:.2f} |"
        )
    return out


def reach():
    out = [
        "## Reaching",
        "",
        "| method | scene | runs | env steps | final return | final success rate | P(CEP-PPO better) | training collisions |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sweep in [REACH] + REACH_LONG:
        for r in member_table(sweep):
            method, _, scene = r["member"].partition(", ")
            scene = scene.split(",")[0]
            reference = f"CEP-PPO, {scene}"
            if sweep == REACH and r["member"] != reference:
                p = improvement(REACH, reference, r["member"])
            else:
                p = "—"
            out.append(
                f"| {method} | {scene} | {r['seeds']} | {r['env steps']} | {r['final return']} "
                f"| {r['final success rate']} | {p} | {r['training collisions']} |"
            )
    return out


def reactive():
    totals = {}
    for task, rel in REACTIVE + [REACTIVE_BARRIER]:
        with open(os.path.join(DOCS, rel), encoding="utf-8") as f:
            for r in csv.DictReader(f):
                t = totals.setdefault((r["method"], task), [0, 0, 0])
                t[0] += int(r["starts"])
                t[1] += int(r["success"])
                t[2] += int(r["collide"])
    out = [
        "## Reactive",
        "",
        "| method | 3-D success | 3-D collide | 6-D success | 6-D collide |",
        "|---|---|---|---|---|",
    ]
    for key, name in METHODS.items():
        cells = []
        for task in ("3-D", "6-D"):
            n, s, c = totals.get((key, task), (0, 0, 0))
            cells += [f"{s}/{n}", f"{c}/{n}"] if n else ["—", "—"]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return out


def main():
    text = "\n".join(
        ["# The results tables of README", "", "Generated by `python3 docs/results/headline.py`; do not edit.", ""]
        + arm()
        + [""]
        + (arm_tuned() + [""] + arm_tuned_claims() + [""] if arm_tuned() else [])
        + (arm_tuned_extended() + [""] if arm_tuned_extended() else [])
        + reach()
        + [""]
        + reactive()
    ) + "\n"
    if "--check" in sys.argv:
        with open(OUT, encoding="utf-8") as f:
            if f.read() != text:
                print("docs/results/headline.md differs from what headline.py computes", file=sys.stderr)
                sys.exit(1)
        return
    with open(OUT, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
