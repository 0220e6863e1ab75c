"""PEP 8 at 99 columns over the whole code base (flake8: pycodestyle + pyflakes)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CODE = ['src', 'follower_bringup', 'follower_perception', 'follower_planner',
        'follower_control', 'follower_drivers', 'test', 'bench', 'tools']


def test_code_base_is_pep8_at_99_columns_with_no_unused_names() -> None:
    result = subprocess.run([sys.executable, '-m', 'flake8', *CODE], cwd=ROOT,
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, f'flake8 found problems:\n{result.stdout}{result.stderr}'
