"""Test scheduling over the two pytest-xdist workers of scripts/run_tests.sh.

Tests that run a whole graph of node processes on the wall clock (sim_world at real time) share
one worker and run one after the other, so that two such graphs never compete for the two
cores; the other worker runs the rest meanwhile. The few tests that start a pool of two worker
processes go on the same worker: beside a real-time graph they would make four busy processes
on two cores, and the graph's detector, starved, loses the ball (seen: env2 and env3 failing
on an otherwise idle machine). The grouping is decided here, in the
controller, from the test ids: xdist's own ``xdist_group`` marker does not group anything with
pytest 9.2 (pytest-xdist 3.8 renames ``item._nodeid``, which pytest 9.2 no longer reads).
"""
from __future__ import annotations

from typing import Any

import pytest

WHOLE_GRAPH_MODULES = frozenset({
    'test_follow_scenarios', 'test_ros2_cli', 'test_bags', 'test_hardware_graph',
    'test_namespaces', 'test_odometry_square', 'test_launcher', 'test_foxglove'})
# (file, test) of the tests that start a process pool of two workers
PROCESS_POOL_TESTS = frozenset({
    ('test_benchmark_command.py', 'test_benchmark_writes_json_and_table_and_each_failure_replays'),
    ('test_benchmark_command.py',
     'test_generate_dataset_gives_the_same_rows_for_any_number_of_workers'),
    ('test_evaluation_suite.py', 'test_results_do_not_depend_on_the_number_of_workers')})
WHOLE_GRAPH_SCOPE = 'whole_graph'


def scope_of(nodeid: str) -> str:
    """The unit of work a test belongs to: the whole-graph and process-pool tests one, any
    other test its own."""
    path, _, name = nodeid.partition('::')
    file = path.rsplit('/', 1)[-1]
    if file.removesuffix('.py') in WHOLE_GRAPH_MODULES or (file, name) in PROCESS_POOL_TESTS:
        return WHOLE_GRAPH_SCOPE
    return nodeid


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """A renamed process-pool test must not drop out of PROCESS_POOL_TESTS unnoticed."""
    modules = {item.path.name: item.module for item in items
               if isinstance(item, pytest.Function)}
    stale = [entry for entry in PROCESS_POOL_TESTS
             if entry[0] in modules and not hasattr(modules[entry[0]], entry[1])]
    if stale:
        raise pytest.UsageError(f'test/conftest.py PROCESS_POOL_TESTS names no test: {stale}')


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
