"""Test scheduling over the two pytest-xdist workers of scripts/run_tests.sh.

Tests that run a whole graph of node processes on the wall clock (sim_world at real time) share
one worker and run one after the other, so that two such graphs never compete for the two
cores. The other worker runs the rest meanwhile, and while it runs a library test (test/core,
pure CPU work: training, process pools, closed-loop episodes) it runs at a lower scheduling
priority (niceness :data:`CPU_BOUND_NICENESS`, inherited by the pools it starts): a real-time
graph needs about 1.2 of the two cores at 15 fps, and beside a CPU-bound test at equal priority
its detector, starved, lost the ball (seen: env2 and env3 failing on an otherwise idle machine,
and in CI). Integration tests run at normal priority; they are collected before the library
tests so that a worker that cannot raise its priority again (only root can) has run them before
it is lowered. The grouping is decided here, in the controller, from the test ids: xdist's own
``xdist_group`` marker does not group anything with pytest 9.2 (pytest-xdist 3.8 renames
``item._nodeid``, which pytest 9.2 no longer reads).
"""
from __future__ import annotations

import os
from typing import Any

import pytest

WHOLE_GRAPH_MODULES = frozenset({
    'test_follow_scenarios', 'test_ros2_cli', 'test_bags', 'test_hardware_graph',
    'test_namespaces', 'test_odometry_square', 'test_launcher', 'test_foxglove'})
WHOLE_GRAPH_SCOPE = 'whole_graph'
CPU_BOUND_NICENESS = 10     # CFS weight about a tenth of a normal process's


def scope_of(nodeid: str) -> str:
    """The unit of work a test belongs to: the whole-graph tests one, any other test its own."""
    path = nodeid.partition('::')[0]
    if path.rsplit('/', 1)[-1].removesuffix('.py') in WHOLE_GRAPH_MODULES:
        return WHOLE_GRAPH_SCOPE
    return nodeid


def is_library_test(item: pytest.Item) -> bool:
    """A test of the ROS-free library (test/core): CPU work that no real-time graph waits for."""
    return item.path.parent.name == 'core'


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Integration tests first (stable otherwise), see the module docstring."""
    items.sort(key=is_library_test)


def set_niceness(value: int) -> None:
    """Set this process's niceness; lowering it needs privileges, without them it stays."""
    try:
        os.setpriority(os.PRIO_PROCESS, 0, value)
    except PermissionError:
        pass


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Library tests run at a lower priority than the real-time graphs beside them."""
    set_niceness(CPU_BOUND_NICENESS if is_library_test(item) else 0)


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
