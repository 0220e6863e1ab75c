"""Shared pieces: the short-lived CLI node, graph waiting, name handling, errors."""
from __future__ import annotations

import argparse
import os
import signal
import time
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

# Discovery of another participant takes up to ~3 s on this machine (no ros2 daemon here).
DEFAULT_SPIN_TIME = 5.0
# A listing is taken once the graph has not changed for this long.
SETTLE_TIME = 1.0


class CliError(Exception):
    """An error to report as 'message' on stderr with exit status 1 (no traceback)."""


def positive_float(text: str) -> float:
    """argparse type of the real CLI's positive float options."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a valid float") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"'{text}' must be a positive float")
    return value


def add_strategy_arguments(parser: argparse.ArgumentParser) -> None:
    """--no-daemon, --spin-time and -s/--use-sim-time, as every graph verb of ros2cli has.

    There is no daemon here, so --no-daemon changes nothing; it is accepted because scripts
    written for the real CLI pass it.
    """
    parser.add_argument('--no-daemon', action='store_true',
                        help='Do not spawn nor use an already running daemon (ros2lite never '
                             'uses one)')
    parser.add_argument(
        '--spin-time', type=positive_float, default=DEFAULT_SPIN_TIME, metavar='SPIN_TIME',
        help='Spin time in seconds to wait for discovery of the requested node/topic '
             f'(default: {DEFAULT_SPIN_TIME})')
    parser.add_argument('-s', '--use-sim-time', action='store_true',
                        help='Enable ROS simulation time')


def full_node_name(name: str) -> str:
    """'/ns/name' for 'name', '/name' or '/ns/name' (relative names live in '/')."""
    return name if name.startswith('/') else '/' + name


def split_node_name(full_name: str) -> tuple[str, str]:
    """('/ns', 'name') of '/ns/name'; ('/', 'name') of '/name'."""
    namespace, _, name = full_name.rpartition('/')
    return namespace or '/', name


def full_topic_name(name: str) -> str:
    return name if name.startswith('/') else '/' + name


class CliNode:
    """A hidden node ('_ros2cli_<pid>') in its own context on the environment's ROS_DOMAIN_ID.

    Use as a context manager; it shuts the context down on exit. Ctrl-C only sets a flag,
    checked after every spin: a KeyboardInterrupt raised by Python's own handler can land in
    rclpy's executor code, which may swallow it (seen under load: the command ran on), so the
    interrupt is raised here, between spins, and the CLI turns it into a quiet exit.
    """

    def __init__(self, use_sim_time: bool = False) -> None:
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        overrides = [Parameter('use_sim_time', value=True)] if use_sim_time else []
        self.node: Node = rclpy.create_node(
            f'_ros2cli_{os.getpid()}', context=self.context, parameter_overrides=overrides,
            start_parameter_services=False, enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._interrupted = False
        signal.signal(signal.SIGINT, self._on_sigint)

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        self._interrupted = True

    def _spin(self, timeout: float) -> None:
        self.executor.spin_once(timeout_sec=timeout)
        if self._interrupted:
            raise KeyboardInterrupt

    def __enter__(self) -> CliNode:
        return self

    def __exit__(self, exc_type: type | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    # -- spinning -------------------------------------------------------------------------
    def spin_once(self, timeout: float = 0.05) -> None:
        self._spin(timeout)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._spin(min(0.05, max(0.0, end - time.monotonic())))

    def spin_until(self, predicate: Callable[[], Any], timeout: float) -> Any:
        """Spin until predicate() is truthy or timeout (s) passes; return its last value."""
        end = time.monotonic() + timeout
        while True:
            result = predicate()
            if result or time.monotonic() >= end:
                return result
            self._spin(0.05)

    def settle_endpoints(self, topic: str, timeout: float) -> None:
        """Spin until the topic's publisher and subscription counts have been unchanged for
        SETTLE_TIME (or timeout s pass): a node's endpoints are discovered after its name."""
        start = time.monotonic()
        state = {'counts': None, 'since': start}

        def stable() -> bool:
            now = time.monotonic()
            counts = (self.node.count_publishers(topic), self.node.count_subscribers(topic))
            if counts != state['counts']:
                state['counts'], state['since'] = counts, now
            return now - state['since'] >= SETTLE_TIME

        self.spin_until(stable, max(0.0, timeout - (time.monotonic() - start)))

    def settle(self, timeout: float) -> None:
        """Spin until the graph seen from here stops changing (or timeout s pass).

        Without a ros2 daemon a listing has to wait for discovery. It is taken once other nodes
        are known and nodes, topics and services have been unchanged for SETTLE_TIME.
        """
        start = time.monotonic()
        last, last_change = None, start
        while True:
            now = time.monotonic()
            snapshot = self.graph_snapshot()
            if snapshot != last:
                last, last_change = snapshot, now
            others = bool(snapshot[0])
            if now - start >= timeout or (others and now - last_change >= SETTLE_TIME):
                return
            self._spin(0.05)

    # -- graph ----------------------------------------------------------------------------
    def own_name(self) -> str:
        return self.node.get_fully_qualified_name()

    def graph_snapshot(self) -> tuple:
        nodes = tuple(sorted(n for n in self.node_names() if n != self.own_name()))
        topics = tuple(sorted((t, tuple(ts)) for t, ts in self.node.get_topic_names_and_types()))
        services = tuple(sorted(s for s, _ in self.node.get_service_names_and_types()))
        endpoints = tuple(self.node.count_publishers(t) + 1000 * self.node.count_subscribers(t)
                          for t, _ in topics)
        return nodes, topics, services, endpoints

    def node_names(self) -> list[str]:
        """Fully qualified names of the nodes in the graph."""
        names = []
        for name, namespace in self.node.get_node_names_and_namespaces():
            names.append(('' if namespace == '/' else namespace) + '/' + name)
        return names

    def wait_for_node(self, name: str, timeout: float) -> bool:
        full = full_node_name(name)
        return bool(self.spin_until(lambda: full in self.node_names(), timeout))

    def topic_types(self, topic: str) -> list[str]:
        for name, types in self.node.get_topic_names_and_types():
            if name == topic:
                return list(types)
        return []

    def wait_for_topic(self, topic: str, timeout: float) -> list[str]:
        """Spin until the topic is in the graph; return its types ([] if not found)."""
        return self.spin_until(lambda: self.topic_types(topic), timeout)

    def call(self, srv_type: type, service: str, request: Any, timeout: float) -> Any:
        """Call a service once it is available; raise CliError on absence or timeout."""
        client = self.node.create_client(srv_type, service)
        try:
            if not self.spin_until(client.service_is_ready, timeout):
                raise CliError(f"Service '{service}' is not available after {timeout:g} s")
            future = client.call_async(request)
            if not self.spin_until(future.done, timeout):
                raise CliError(f"Service call '{service}' timed out after {timeout:g} s")
            return future.result()
        finally:
            self.node.destroy_client(client)
