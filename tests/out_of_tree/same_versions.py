"""The out-of-tree crate's Cargo.lock holds the workspace's versions: each package it locks
(itself aside) is locked at the same version in the workspace's Cargo.lock, so that CI builds
the shared crates once for both. Exits 1 naming each one that differs."""
import pathlib
import sys
import tomllib

here = pathlib.Path(__file__).resolve().parent


def locked(path):
    return {(p["name"], p["version"]) for p in tomllib.loads(path.read_text())["package"]}


ours = {p for p in locked(here / "Cargo.lock") if p[0] != "pusher"}
workspace = locked(here.parent.parent / "Cargo.lock")
stale = sorted(ours - workspace)
for name, version in stale:
    print(f"tests/out_of_tree/Cargo.lock: {name} {version} is not the workspace's version")
if stale:
    print("refresh it: cp Cargo.lock tests/out_of_tree/ && cargo build --release "
          "--manifest-path tests/out_of_tree/Cargo.toml")
sys.exit(1 if stale else 0)
