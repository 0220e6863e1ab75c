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


def test_every_test_the_docs_name_exists() -> None:
    """The README and docs cite tests as evidence (``file.py::test_name``): a renamed or
    removed test must not leave a citation that points nowhere."""
    import re
    defined = set()
    for path in (ROOT / 'test').rglob('test_*.py'):
        defined.update(re.findall(r'^def (test_\w+)', path.read_text(encoding='utf-8'), re.M))
    documents = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md')),
                 *sorted((ROOT / 'bench').rglob('README.md'))]
    cited = {(path.relative_to(ROOT).as_posix(), name) for path in documents
             for name in re.findall(r'::(test_\w+)', path.read_text(encoding='utf-8'))}
    assert cited, 'no citations found: the pattern is wrong'
    assert sorted(c for c in cited if c[1] not in defined) == []
