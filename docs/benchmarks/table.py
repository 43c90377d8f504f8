"""The table of docs/benchmarks.md from the raw output of bench_all.sh: every figure beside its
anchor or its limit, as measured in that one run.

    python3 docs/benchmarks/table.py OUTPUT.txt   (bench_all.sh appends what it prints)
"""

import re
import sys


def num(pattern, text, group=1):
    m = re.search(pattern, text)
    if not m:
        sys.exit(f"table.py: no match for {pattern!r} in the bench output")
    return float(m.group(group).replace("\u202f", "").replace(",", ""))


def part(text, title):
    """The section of the output under '== <time> <title>' up to the next '=='."""
    m = re.search(r"^== \S+ " + re.escape(title) + r".*?$(.*?)(?=^== |\Z)", text, re.M | re.S)
    if not m:
        sys.exit(f"table.py: no section {title!r}")
    return m.group(1)


def block(section, head, busy):
    """The figures of one bench case: its header line, then up to the next header."""
    cases = re.split(r"^(?=\S)", section, flags=re.M)
    for c in cases:
        first = c.splitlines()[0] if c else ""
        if first.startswith(head) and ("CPU-bound" in first) == busy:
            return c
    sys.exit(f"table.py: no case {head!r} (busy={busy})")


def threads(case):
    one = num(r"VecEnv 32 envs, 1 thread:\s+(\d+)", case)
    two = num(r"VecEnv 32 envs, 2 threads:\s+(\d+)", case)
    return two / one


def grouped(x):
    return f"{x:,.0f}".replace(",", " ")


def main():
    text = open(sys.argv[1]).read()
    steps, rollout, update = (part(text, f"cargo bench -p {b}") for b in
                              ("env --bench steps", "rl --bench rollout", "rl --bench update"))
    rows = []
    arm = num(r"single env, 1 thread:\s+(\d+)", block(steps, "PuckHit, robot = Iiwa", False))
    bullet = num(r"anchor: pybullet iiwa puck scene: (\d+) env steps/s", steps)
    rows.append(("arm env, one env alone, env steps/s", grouped(arm),
                 f"PyBullet's iiwa scene: {grouped(bullet)}", f"{arm / bullet:.2f}×"))
    conc = num(r"update, concurrent \(actor ∥ critic\): ([\d.]+) s", update)
    torch = num(r"update / PyTorch 2-thread update \(([\d.]+) s\)", update)
    rows.append(("PPO update, s a fit", f"{conc:.2f}", f"Mushroom-RL on PyTorch, 2 threads: {torch:.2f}",
                 f"{conc / torch:.2f}"))
    floor = num(r"so the critic alone needs ([\d.]+) s", update)
    gflops = num(r"on one core ([\d.]+) GFLOP/s", update)
    # The bench's own ratios, of its unrounded figures.
    over_floor = num(r"\(update / limit ([\d.]+)\)", update)
    rows.append(("PPO update, s a fit", f"{conc:.2f}",
                 f"FLOP floor (critic at {gflops:.1f} GFLOP/s): {floor:.2f}", f"{over_floor:.2f}"))
    fit = num(r"rollout during the last update\): ([\d.]+) s a fit", update)
    bound = num(r"over 2 cores: ([\d.]+) s \(fit / limit", update)
    over_bound = num(r"\(fit / limit ([\d.]+)\)", update)
    rows.append(("CEP-PPO fit, s a fit", f"{fit:.2f}", f"two-core bound: {bound:.2f}",
                 f"{over_bound:.2f}"))
    for what, head in (("composed rollout", "CEP-PPO rollout"), ("arm env", "PuckHit, robot = Iiwa")):
        section = rollout if what == "composed rollout" else steps
        idle = threads(block(section, head, False))
        busy = threads(block(section, head, True))
        rows.append((f"{what}, VecEnv 2 threads / 1 thread, idle", f"{idle:.2f}×", "target: 1.80×",
                     f"{idle / 1.8:.2f}"))
        rows.append((f"{what}, VecEnv 2 threads / 1 thread, other core busy", f"{busy:.2f}×",
                     "one thread: 1.00×", f"{busy:.2f}"))
    plain = num(r"in plain Rust \(train eval, the viewer\): actor \+ critic ([\d.]+) µs", update)
    inf_floor = num(r"actor \+ critic of 30 observations at that rate on one core: ([\d.]+) µs", update)
    rows.append(("inference, actor + critic of 30 observations (plain Rust), µs", f"{plain:.1f}",
                 "target: 60.0", f"{plain / 60:.2f}"))
    rows.append(("inference, actor + critic of 30 observations (plain Rust), µs", f"{plain:.1f}",
                 f"FLOP floor at {gflops:.1f} GFLOP/s: {inf_floor:.1f}", f"{plain / inf_floor:.2f}"))
    wall = num(r"default run .*?: wall ([\d.]+) s", text)
    rss = num(r"peak RSS (\d+) MiB", text)
    rows.append(("default run (configs/cep_ppo.toml), wall s", f"{wall:.1f}", "", ""))
    rows.append(("default run (configs/cep_ppo.toml), peak RSS MiB", f"{rss:.0f}", "", ""))
    for busy in (False, True):
        py = part(text, "python crates/python/bench/throughput.py --steps 20000" + (" --busy" if busy else ""))
        if not busy:
            py = py.split("== ")[0]
        one = num(r"\| cep_rl/PuckHit-v0 \(iiwa\), one env \| ([\d\u202f,]+) \|", py)
        vec = num(r"\| CepRlVectorEnv \(iiwa\), 8 envs on Rust threads \| ([\d\u202f,]+) \|", py)
        beside = ", other core busy" if busy else ", idle"
        rows.append((f"Python vector env (iiwa, 8 envs), env steps/s{beside}", grouped(vec),
                     f"one env from Python: {grouped(one)}", f"{vec / one:.2f}×"))
    print("| figure | cep-rl | anchor or limit | ratio |")
    print("|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
