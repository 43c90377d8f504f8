"""docs/python.md's SB3 cross-check table is the one ``sb3_compare.py`` computes from the
committed CSVs (docs/python/crosscheck/), and those CSVs are the runs it says: 12 fits of 42 000
steps, 3 seeds per side and method, the train runs' configs those of the docs' commands."""

import importlib.util
import tomllib
from pathlib import Path

ROOT = Path(__file__).parents[3]
DATA = ROOT / "docs/python/crosscheck"


def compare():
    path = ROOT / "crates/python/bench/sb3_compare.py"
    spec = importlib.util.spec_from_file_location("sb3_compare", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_table_is_regenerated_from_the_committed_runs():
    table = compare().table(DATA)
    assert table in (ROOT / "docs/python.md").read_text(), table


def test_every_run_is_a_full_run_of_its_config():
    sb3 = compare()
    for side, clip, _ in sb3.SIDES:
        for method in sb3.METHODS:
            runs = sb3.runs(DATA, side, clip, method)
            assert sorted(runs) == [0, 1, 2], (side, clip, method)
            for run in runs.values():
                assert run["steps"] == [42_000 * (k + 1) for k in range(12)]
    for config in sorted((DATA / "train").glob("*.toml")):
        cfg = tomllib.loads(config.read_text())
        method = config.name.split("__")[0]
        assert cfg["method"]["kind"] == method
        assert cfg["env"]["robot"] == "point"
        assert cfg["run"]["fits"] == 12 and cfg["ppo"]["steps_per_fit"] == 42_000
