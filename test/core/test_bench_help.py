"""`python bench/<name>.py --help` prints the usage and measures nothing: these benches took no
arguments and ran in full on --help, overwriting their saved figures in bench/results/."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / 'bench' / 'results'


@pytest.mark.parametrize('name', ['bench_sim', 'bench_calibration_rule', 'bench_tracker_sim'])
def test_help_prints_the_usage_and_writes_no_result(name: str) -> None:
    before = {path: path.stat().st_mtime_ns for path in RESULTS.rglob('*') if path.is_file()}
    done = subprocess.run([sys.executable, str(ROOT / 'bench' / f'{name}.py'), '--help'],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f'usage: {name}.py'), done.stdout
    after = {path: path.stat().st_mtime_ns for path in RESULTS.rglob('*') if path.is_file()}
    assert after == before


def test_the_real_photo_bench_without_its_photos_says_where_they_are(tmp_path: Path) -> None:
    """Without the real photos (a user's clone has none of them): one line naming the folder,
    not a traceback (the benches that share its photo loader, bench_detector_dropped and
    _fallback, say the same). The folder given is an empty one of the test's own, so the test
    needs no photos and no data outside the repository."""
    done = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_detector_real.py'),
                           '--stills', str(tmp_path), '--output', str(tmp_path / 'out.json')],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 1, done.stderr
    assert f'no real_stills folder at {tmp_path}' in done.stderr
    assert 'Traceback' not in done.stderr and not (tmp_path / 'out.json').exists()
