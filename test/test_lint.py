"""The lint gate: ruff with the ament-like rules of ruff.toml finds nothing in the tree."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_the_tree_is_lint_clean():
    p = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--no-cache', str(ROOT)],
                       capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]
