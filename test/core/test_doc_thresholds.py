"""The thresholds the fault tables quote are the code's: each carries a ``code`` marker naming
its one place (``0.25<!-- code name="follower_core.speed_estimate:STALL_TIME" fmt="{:g}" -->``),
and ``tools/sync_figures.py --check`` fails when a quoted value differs from it."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# document, and how many code-sourced thresholds it quotes at least (a document that lost its
# markers would otherwise pass with nothing checked)
DOCUMENTS = {'README.md': 9, 'docs/control.md': 6, 'docs/hardware.md': 2, 'docs/planner.md': 3}


@pytest.mark.parametrize('document', sorted(DOCUMENTS))
def test_the_fault_tables_quote_their_thresholds_from_the_code(document):
    text = (ROOT / document).read_text(encoding='utf-8')
    markers = re.findall(r'<!--\s*code\b[^>]*-->', text)
    assert len(markers) >= DOCUMENTS[document], f'{document} quotes too few code thresholds'
    assert all(re.fullmatch(r'<!--\s*code\s+name="[^"]+:[^"]+"\s+fmt="[^"]+"\s*-->', marker)
               for marker in markers), f'{document} has a code marker without name and fmt'


def test_every_quoted_figure_and_threshold_matches_its_source():
    """The tool the docs are refreshed with, in its checking mode: nothing to change."""
    result = subprocess.run([sys.executable, str(ROOT / 'tools' / 'sync_figures.py'), '--check'],
                            capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert result.returncode == 0 and not result.stdout, (
        f'{result.stdout}{result.stderr}\nrun `python tools/sync_figures.py --write` and read '
        'the diff')
