"""Where the shipped scenarios are, and their names (standard library only).

The simulator loads them (follower_core.sim.scenario_parser); the ``sim`` launcher lists them
in its ``--help`` without importing the simulator (numpy, OpenCV).
"""
from __future__ import annotations

from pathlib import Path

SCENARIO_DIR = Path(__file__).resolve().parent / 'scenarios'


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped with follower_core."""
    return sorted(path.stem for path in SCENARIO_DIR.glob('*.yaml'))
