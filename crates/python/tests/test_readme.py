"""README.md's Python example runs as written, and its results tables are what
docs/results/headline.py computes from the committed runs."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[3]


def test_the_readme_python_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert blocks, "README.md has no Python example"
    exec(compile(blocks[0], "README.md", "exec"), {})
    assert capsys.readouterr().out.strip(), "the example printed nothing"


def test_the_results_tables_are_regenerated_from_the_committed_runs():
    script = ROOT / "docs/results/headline.py"
    done = subprocess.run([sys.executable, script, "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_tuning_choice_is_regenerated_from_the_committed_runs():
    script = ROOT / "docs/results/tuning/select.py"
    done = subprocess.run([sys.executable, script, "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_tuning_choice_check_catches_a_changed_cell(tmp_path):
    """select.py --check fails on a copy of chosen.md with one cell changed."""
    text = (ROOT / "docs/results/tuning/chosen.md").read_text()
    probe = text.replace("| 30 |", "| 31 |", 1)
    assert probe != text, "chosen.md has no ceiling row to probe"
    copy = tmp_path / "chosen.md"
    copy.write_text(probe)
    script = ROOT / "docs/results/tuning/select.py"
    done = subprocess.run(
        [sys.executable, script, "--check", copy], capture_output=True, text=True
    )
    assert done.returncode != 0
