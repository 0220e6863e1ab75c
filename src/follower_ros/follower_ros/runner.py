"""The one ``main()`` of every follower node (the Jazzy shape of ros2/demos, plus safety).

- rclpy is initialised without its own signal handlers, and SIGINT and SIGTERM both raise
  KeyboardInterrupt in Python: the context stays up while ``destroy_node()`` publishes the
  final stop command, and a requested stop exits 0 without a traceback.
- The executor spins with a wall-clock timeout, so a stop request is seen even when simulated
  time stands still (no /clock) and the wait set would otherwise block for ever.
- A start-up failure (bad parameter, missing hardware, bad model file) is one log line and
  exit status 1; an exception escaping a callback is logged, the nodes are destroyed (their
  destroy_node stops the motors) and the status is 1.
- Several nodes can share one process and one executor (``run_nodes``): the single-process
  mode for small boards, with the same topics, parameters and shutdown behaviour.
"""
from __future__ import annotations

import signal
import sys
import traceback
from collections.abc import Callable, Sequence

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

NodeFactory = Callable[[], Node]


class StartupError(RuntimeError):
    """A node cannot start (missing device, refused configuration): one line, exit 1."""


# Exceptions that mean "this configuration cannot run", reported in one line.
STARTUP_ERRORS: tuple[type[BaseException], ...] = (StartupError, ParameterException,
                                                   ValueError, OSError)
SPIN_PERIOD = 0.2   # s of wall time between checks for a stop request


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run_nodes(factories: Sequence[NodeFactory], args: list[str] | None = None,
              name: str = 'follower') -> int:
    """Build the nodes in order, spin them on one executor, destroy them in reverse order.

    Returns the exit status: 0 after a requested stop (SIGINT, SIGTERM, context shutdown),
    1 after a start-up failure or an exception in a callback.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, _raise_interrupt)
                for sig in (signal.SIGINT, signal.SIGTERM)}
    nodes: list[Node] = []
    executor = SingleThreadedExecutor()
    status = 0
    try:
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except STARTUP_ERRORS as exc:
        where = name if len(nodes) == len(factories) else _factory_name(factories[len(nodes)])
        message = f'{where} cannot start: {exc}' if len(nodes) < len(factories) \
            else f'{where} stopped: {exc}'
        rclpy.logging.get_logger(name).fatal(message)
        status = 1
    except Exception as exc:  # noqa: BLE001 - a bug: log it, stop the motors, exit 1
        rclpy.logging.get_logger(name).fatal(
            f'{name} failed: {exc!r}\n{traceback.format_exc()}')
        status = 1
    finally:
        # A second Ctrl-C must not cut the final stop commands short.
        for sig in previous:
            signal.signal(sig, signal.SIG_IGN)
        for node in reversed(nodes):
            try:
                executor.remove_node(node)
                node.destroy_node()
            except Exception as exc:  # noqa: BLE001 - keep destroying the others
                rclpy.logging.get_logger(name).error(f'destroying {node.get_name()}: {exc}')
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return status


def _factory_name(factory: NodeFactory) -> str:
    return getattr(factory, '__name__', type(factory).__name__)


def run(factory: NodeFactory, args: list[str] | None = None, name: str | None = None) -> int:
    """``run_nodes`` for one node; ``name`` labels the log lines (the node's name)."""
    return run_nodes([factory], args=args, name=name or _factory_name(factory))


def main_for(factory: NodeFactory, name: str) -> Callable[[list[str] | None], None]:
    """A console-script ``main(args=None)`` that runs ``factory`` and exits with its status."""
    def main(args: list[str] | None = None) -> None:
        status = run(factory, args=args, name=name)
        if status:
            sys.exit(status)
    main.__doc__ = f'Run the {name} node (follower_ros.runner: exit 0 on Ctrl-C/SIGTERM).'
    return main
