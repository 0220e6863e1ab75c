"""Test scheduling over the two pytest-xdist workers of scripts/run_tests.sh.

Tests that run a whole graph of node processes on the wall clock (sim_world at real time) share
one worker and run one after the other, so that two such graphs never compete for the two
cores; the other worker runs the rest meanwhile. The grouping is decided here, in the
controller, from the test ids: xdist's own ``xdist_group`` marker does not group anything with
pytest 9.2 (pytest-xdist 3.8 renames ``item._nodeid``, which pytest 9.2 no longer reads).
"""
from __future__ import annotations

from typing import Any

import pytest

WHOLE_GRAPH_MODULES = frozenset({
    'test_follow_scenarios', 'test_ros2_cli', 'test_bags', 'test_hardware_graph',
    'test_namespaces', 'test_odometry_square', 'test_launcher', 'test_foxglove'})
WHOLE_GRAPH_SCOPE = 'whole_graph'


def scope_of(nodeid: str) -> str:
    """The unit of work a test belongs to: all whole-graph tests one, any other test its own."""
    module = nodeid.split('::', 1)[0].rsplit('/', 1)[-1].removesuffix('.py')
    return WHOLE_GRAPH_SCOPE if module in WHOLE_GRAPH_MODULES else nodeid


def pytest_xdist_make_scheduler(config: pytest.Config, log: Any) -> Any:
    """With ``--dist loadgroup``: xdist's scope scheduler with :func:`scope_of` as the scope
    (the largest scope, the whole-graph tests, goes out first)."""
    if config.getvalue('dist') != 'loadgroup':
        return None
    from xdist.scheduler import LoadScopeScheduling

    class WholeGraphScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return scope_of(nodeid)

    return WholeGraphScheduling(config, log)
