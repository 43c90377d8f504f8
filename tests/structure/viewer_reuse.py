#!/usr/bin/env python3
"""The viewer build reuses the default build: cargo's unit graphs of the two, compared.

rerun (train's `viewer` feature) turns on features of crates that burn also uses, and a crate
built with other features is another unit to cargo, so every crate above it is compiled twice.
lifecycle's Cargo.toml holds those crates at rerun's features, always on. This check fails when
one drifts (a version bump, a new dependency): it names each crate the viewer build would
compile again and the features it would add, which is what lifecycle's Cargo.toml must name.

Two pairs are compared, each by the units both builds need (same package, target, mode and
profile), with every dependency below them:
- `cargo test --release --workspace --no-run` (README's test command) and the same with
  `--features train/viewer --test viewer` (.ci/run's viewer tests);
- `cargo build --release -p train` and the same with `--features viewer` (README's commands).
Only our own crates (path packages) may differ. It reads the graphs through
`--unit-graph -Z unstable-options` (RUSTC_BOOTSTRAP=1: cargo resolves, nothing is compiled),
after checking itself on a probe: a copy of the default graph with one crate's features
changed, which it must report.

    python3 tests/structure/viewer_reuse.py
"""
import copy
import hashlib
import json
import os
import subprocess
import sys

PAIRS = [
    (
        ["test", "--release", "--workspace", "--no-run"],
        ["test", "--release", "--workspace", "--no-run", "--features", "train/viewer", "--test", "viewer"],
    ),
    (
        ["build", "--release", "-p", "train"],
        ["build", "--release", "-p", "train", "--features", "viewer"],
    ),
]


def unit_graph(args):
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    out = subprocess.run(
        ["cargo", *args, "--unit-graph", "-Z", "unstable-options"],
        env=env, check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)["units"]


def ours(unit):
    return unit["pkg_id"].startswith("path+")


def role(unit):
    """What a unit is, features aside: the package, its target, mode and profile."""
    profile = {k: v for k, v in unit["profile"].items() if k != "name"}
    target = unit["target"]
    return json.dumps([unit["pkg_id"], target["name"], target["kind"], unit["mode"], profile], sort_keys=True)


def identities(units):
    """Each unit's identity: its role, its features and, recursively, its dependencies'."""
    memo = {}

    def ident(i):
        if i not in memo:
            u = units[i]
            deps = "".join(sorted(ident(d["index"]) for d in u["dependencies"]))
            key = role(u) + json.dumps(sorted(u["features"])) + deps
            memo[i] = hashlib.sha1(key.encode()).hexdigest()
        return memo[i]

    return [ident(i) for i in range(len(units))]


def variants(units):
    """role -> the feature sets its third-party units are built with."""
    out = {}
    for u in units:
        if not ours(u):
            out.setdefault(role(u), set()).add(frozenset(u["features"]))
    return out


def drift(default, viewer):
    """The third-party crates that the viewer build needs in a role the default build has, but
    not at any of the default build's features (so it compiles them, and all above them, again):
    [(package, target, features added, features dropped)]. A role the viewer build needs at more
    feature sets than the default one (serde as a build script's dependency besides the
    library's) is another unit, built once, and not drift. When none drifted, the units that
    would still be compiled again for their dependencies (a version that differs, say)."""
    a, b = variants(default), variants(viewer)
    # Proc macros, build scripts and their dependencies come in cargo's build-override profile
    # (opt-level 0 here): lifecycle's [build-dependencies] must name those.
    names = {
        role(u): (
            u["pkg_id"].rsplit("#", 1)[-1]
            + (" (compile-time)" if u["profile"]["opt_level"] == "0" else ""),
            u["target"]["name"],
        )
        for u in viewer
    }
    found = set()
    for r in a.keys() & b.keys():
        lost = a[r] - b[r]
        if lost:
            new = set().union(*(b[r] - a[r]))
            old = set().union(*lost)
            found.add((*names[r], ", ".join(sorted(new - old)) or "-", ", ".join(sorted(old - new)) or "-"))
    if not found:
        reused = set(identities(default))
        for u, ident in zip(viewer, identities(viewer)):
            if not ours(u) and ident not in reused and frozenset(u["features"]) in a.get(role(u), ()):
                found.add((*names[role(u)], "- (a dependency differs)", "-"))
    return sorted(found)


def probe(default):
    """The default graph with one third-party library's features changed: drift must see it."""
    changed = copy.deepcopy(default)
    lib = next(u for u in changed if not ours(u) and u["mode"] == "build" and "lib" in u["target"]["kind"])
    lib["features"] = sorted(lib["features"] + ["probe-feature"])
    report = drift(default, changed)
    name = lib["pkg_id"].rsplit("#", 1)[-1]
    if not any(r[0] == name and "probe-feature" in r[2] for r in report):
        print(f"viewer_reuse: the probe's changed crate ({name}) was not reported: {report}")
        sys.exit(2)


def main():
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    problems = 0
    for i, (default_args, viewer_args) in enumerate(PAIRS):
        default, viewer = unit_graph(default_args), unit_graph(viewer_args)
        if i == 0:
            probe(default)
        report = drift(default, viewer)
        what = f"cargo {' '.join(viewer_args)} against cargo {' '.join(default_args)}"
        for name, target, added, removed in report:
            print(f"{what}: {name} ({target}) built again, features added: {added}; dropped: {removed}")
        problems += len(report)
        if not report:
            shared = len(set(identities(default)) & set(identities(viewer)))
            print(f"viewer_reuse: {what}: every third-party unit both need is shared ({shared} units)")
    if problems:
        print(f"viewer_reuse: {problems} crate(s) drifted: name them in crates/lifecycle/Cargo.toml "
              "at the features added, the compile-time ones in its [build-dependencies]")
        sys.exit(1)


if __name__ == "__main__":
    main()
