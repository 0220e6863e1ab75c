"""Fixtures for the ROS 2 integration tests.

Every test gets its own ROS domain (``ROS_DOMAIN_ID``), an in-process probe node in its own
rclpy context on that domain, and a way to start the workspace's built executables as separate
processes on the same domain. Started processes are interrupted (SIGINT, as Ctrl-C) and reaped
at the end of the test, and their output is kept for the failure message.

Discovery of a new participant takes up to ~3 s here: wait for matched publishers and
subscriptions (``wait_for_subscribers``, ``wait_for_publishers``), never a bare sleep.
"""
from __future__ import annotations

import itertools
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

ROOT = Path(__file__).resolve().parents[2]
INSTALL = ROOT / 'install'
ROBOT_YAML = ROOT / 'follower_bringup' / 'config' / 'robot.yaml'
REAL_VIDEO = ROOT / 'test' / 'data' / 'real_video' / 'yellow_ball_rolling.mp4'  # committed copy

pytestmark = pytest.mark.ros

_test_counter = itertools.count()
# Domains 1..230 are valid for Fast DDS. The base comes from the test command (one per run) or,
# when pytest is started by hand, from the process id, so concurrent runs rarely collide.
_BASE_DOMAIN = int(os.environ.get('ROS_DOMAIN_ID', str(os.getpid() % 200)))
# Parallel test workers (pytest-xdist: gw0, gw1, ...) each get a disjoint band of domains, so
# two tests running at the same time never share one.
_WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0').lstrip('gw') or 0)
_WORKERS = max(1, int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1')))
_BAND = 230 // _WORKERS


def _next_domain() -> int:
    """A domain id (1..230) of this test's own: this worker's band, in turn."""
    return 1 + _WORKER * _BAND + (_BASE_DOMAIN + 13 * next(_test_counter)) % _BAND


def executable_path(package: str, executable: str) -> Path:
    """Path of a console script of a built workspace package (``lib/<package>/<exe>``)."""
    path = INSTALL / package / 'lib' / package / executable
    if not path.exists():
        raise FileNotFoundError(f'{path} does not exist: build the workspace with '
                                f'"bash scripts/setup.sh" (or the package lacks {executable!r})')
    return path


def package_config(package: str, file_name: str) -> Path:
    """A package's parameter file in the source tree (installed copies are the same files)."""
    return ROOT / package / 'config' / file_name


class ManagedProcess:
    """A started node process whose output goes to a log file; interrupted at teardown."""

    def __init__(self, argv: list[str], env: dict[str, str], log_path: Path) -> None:
        self.argv = argv
        self.log_path = log_path
        self._log = log_path.open('wb')
        self.popen = subprocess.Popen(argv, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, start_new_session=True)

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(encoding='utf-8', errors='replace')

    def wait(self, timeout: float) -> int:
        """Wait for the process to end by itself; return its exit status."""
        return self.popen.wait(timeout=timeout)

    def interrupt(self, timeout: float = 10.0) -> int:
        """Send SIGINT (Ctrl-C) and wait; escalate to SIGKILL of the group if it hangs."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(timeout=5.0)
        self._log.close()
        return self.popen.returncode


class RosHarness:
    """An in-process probe node on the test's domain, plus started processes."""

    def __init__(self, domain_id: int, tmp_path: Path) -> None:
        self.domain_id = domain_id
        self.tmp_path = tmp_path
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node: Node = rclpy.create_node(f'test_probe_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.processes: list[ManagedProcess] = []
        self.subscriptions: list[Any] = []
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
                        RCUTILS_COLORIZED_OUTPUT='0')

    # -- spinning -------------------------------------------------------------------------
    def spin_for(self, seconds: float) -> None:
        """Process callbacks for a span of wall time (to collect messages, not for discovery)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until predicate() is true or timeout (s) passes; return predicate()."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() >= end:
                return predicate()
            self.executor.spin_once(timeout_sec=0.05)
        return True

    # -- topics ---------------------------------------------------------------------------
    def subscribe(self, topic: str, msg_type: Any, qos: QoSProfile | int = 10) -> list:
        """Subscribe and return the list that collects the received messages in order."""
        received: list = []
        self.subscriptions.append(
            self.node.create_subscription(msg_type, topic, received.append, qos))
        return received

    def publisher(self, topic: str, msg_type: Any, qos: QoSProfile | int = 10):
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscribers(self, publisher, count: int = 1, timeout: float = 15.0) -> None:
        """Block until `count` subscriptions matched the publisher (DDS discovery)."""
        ok = self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout)
        assert ok, (f'no subscriber on {publisher.topic_name} after {timeout} s\n'
                    + self.process_outputs())

    def wait_for_publishers(self, topic: str, count: int = 1, timeout: float = 15.0) -> None:
        """Block until `count` publishers of `topic` are known to the graph and matched every
        subscription this probe holds on it (a publisher the graph knows of may not have
        matched yet: what it sends meanwhile is lost). Matching is found on each side on its
        own: the publisher may still match this subscription a little later, so a message
        sent only once (a status on change) is waited for, not assumed."""
        name = '/' + topic.lstrip('/')
        ours = [s for s in self.subscriptions if s.topic_name == name]

        def matched() -> bool:
            return self.node.count_publishers(topic) >= count and all(
                s.get_publisher_count() >= count for s in ours)
        ok = self.spin_until(matched, timeout)
        assert ok, f'no publisher of {topic} after {timeout} s\n' + self.process_outputs()

    def wait_for_messages(self, received: list, count: int = 1, timeout: float = 15.0) -> list:
        """Spin until `received` holds `count` messages; return it."""
        ok = self.spin_until(lambda: len(received) >= count, timeout)
        assert ok, (f'got {len(received)} of {count} messages in {timeout} s\n'
                    + self.process_outputs())
        return received

    # -- processes ------------------------------------------------------------------------
    def start(self, package: str, executable: str, *, params: dict[str, Any] | None = None,
              param_files: tuple[str | Path, ...] = (), ros_args: tuple[str, ...] = (),
              args: tuple[str, ...] = (), with_robot_yaml: bool = False,
              node_name: str = '') -> ManagedProcess:
        """Start a built executable on this domain with parameter files and overrides.

        ``params`` apply to the node ``node_name`` (default: the executable's name).
        """
        argv = [str(executable_path(package, executable)), *args]
        files = ([ROBOT_YAML] if with_robot_yaml else []) + [Path(p) for p in param_files]
        ros_argv: list[str] = []
        for path in files:
            ros_argv += ['--params-file', str(path)]
        if params:
            # A node-keyed file entry beats a command-line -p in rcl, whatever the order, so
            # the overrides go in a node-keyed file given after the package's own YAML.
            override = self.tmp_path / f'{node_name or executable}_{len(self.processes)}.yaml'
            override.write_text(yaml.safe_dump(
                {node_name or executable: {'ros__parameters': dict(params)}}), encoding='utf-8')
            ros_argv += ['--params-file', str(override)]
        ros_argv += list(ros_args)
        if ros_argv:
            argv += ['--ros-args', *ros_argv]
        log_path = self.tmp_path / f'{executable}_{len(self.processes)}.log'
        process = ManagedProcess(argv, self.env, log_path)
        self.processes.append(process)
        return process

    def process_outputs(self) -> str:
        return ''.join(f'\n--- {" ".join(p.argv[:1])} ---\n{p.output()[-4000:]}'
                       for p in self.processes)

    def set_parameters(self, node_name: str, values: dict[str, Any],
                       timeout: float = 30.0) -> list:
        """Call <node>/set_parameters; return the SetParametersResult list."""
        from rcl_interfaces.srv import SetParameters
        client = self.node.create_client(SetParameters, f'{node_name}/set_parameters')
        assert self.spin_until(client.service_is_ready, timeout), \
            f'{node_name}/set_parameters not available\n' + self.process_outputs()
        request = SetParameters.Request()
        request.parameters = [Parameter(name, value=value).to_parameter_msg()
                              for name, value in values.items()]
        return list(self._call(client, request, timeout).results)

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        """The response of an idempotent service call. The service counts as ready once its
        request topic is matched; the reply topic may match later (seconds when the cores are
        busy) and a reply sent before is lost, so the request is sent again, up to three
        times."""
        for _ in range(3):
            future = client.call_async(request)
            if self.spin_until(future.done, timeout / 3):
                break
            client.remove_pending_request(future)
        assert future.done(), f'{client.srv_name} call timed out\n' + self.process_outputs()
        self.node.destroy_client(client)
        return future.result()

    def get_parameters(self, node_name: str, names: list[str],
                       timeout: float = 30.0) -> dict[str, Any]:
        """Call <node>/get_parameters; return name -> Python value (None: not declared)."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        client = self.node.create_client(GetParameters, f'{node_name}/get_parameters')
        assert self.spin_until(client.service_is_ready, timeout), \
            f'{node_name}/get_parameters not available\n' + self.process_outputs()
        response = self._call(client, GetParameters.Request(names=list(names)), timeout)
        return {name: parameter_value_to_python(value)
                for name, value in zip(names, response.values)}

    def close(self) -> None:
        for process in reversed(self.processes):    # one at a time, as the launchers do
            process.interrupt()
        # Hear the processes leave before this participant goes: Fast DDS 2.14 can deadlock a
        # participant's destruction against discovery callbacks about departing peers
        # (docs/ARCHITECTURE.md, "Stopping a graph"). Bounded: a killed process's node stays
        # in the graph until its lease ends.
        self.spin_until(lambda: set(self.node.get_node_names()) <= {self.node.get_name()}, 2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def ros_domain() -> int:
    """A ROS domain id of this test's own."""
    return _next_domain()


@pytest.fixture
def ros(ros_domain: int, tmp_path: Path) -> Iterator[RosHarness]:
    """The harness: probe node, publishers/subscribers, started processes (see RosHarness)."""
    harness = RosHarness(ros_domain, tmp_path)
    try:
        yield harness
    finally:
        harness.close()
