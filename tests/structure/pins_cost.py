#!/usr/bin/env python3
"""What lifecycle's always-on feature pins save: the third-party units that the viewer build
(`cargo build --release -p train --features viewer`) compiles again after the default build
(`cargo build --release -p train`), with the pins as the checkout has them and with them taken
out (in a scratch worktree of HEAD: lifecycle's always-on crates, its [build-dependencies] and
serde's `rc`). Reads cargo's unit graphs (`--unit-graph`; nothing is compiled).

    python3 tests/structure/pins_cost.py
"""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

here = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(here))
import viewer_reuse as v  # noqa: E402

ROOT = here.parent.parent


def count(tree):
    os.chdir(tree)
    default = v.unit_graph(["build", "--release", "-p", "train"])
    viewer = v.unit_graph(["build", "--release", "-p", "train", "--features", "viewer"])
    reused = set(v.identities(default))
    roles = {v.role(u) for u in default if not v.ours(u)}
    third = [(u, i) for u, i in zip(viewer, v.identities(viewer)) if not v.ours(u)]
    again = sorted({u["pkg_id"].rsplit("#", 1)[-1] for u, i in third if i not in reused and v.role(u) in roles})
    units = sum(1 for u, i in third if i not in reused and v.role(u) in roles)
    only = sum(1 for u, _ in third if v.role(u) not in roles)
    return units, only, again


def main():
    with_pins = count(ROOT)
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="cep-rl-pins-"))
    tree = scratch / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(tree), "HEAD"], check=True)
    try:
        toml = tree / "crates/lifecycle/Cargo.toml"
        text = toml.read_text()
        start, end = text.index("# Always on, unused by our code"), text.index("[features]")
        text = text[:start] + text[end:]
        text = text.replace('serde = { workspace = true, features = ["rc"] }', "serde.workspace = true")
        toml.write_text(text)
        without = count(tree)
    finally:
        os.chdir(ROOT)
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], check=True)
        shutil.rmtree(scratch, ignore_errors=True)
    for label, (units, only, again) in [("with the pins", with_pins), ("without them", without)]:
        named = f": {', '.join(again)}" if len(again) <= 8 else ""
        print(f"{label}: the viewer build compiles {units} third-party units of crates the default "
              f"build also compiles ({len(again)} crates{named}), besides {only} of rerun's own")
    burn = [c for c in without[2] if c.startswith(("burn", "gemm", "cubecl"))]
    print(f"without them, among those compiled again: {', '.join(burn)}")


if __name__ == "__main__":
    main()
