"""The one ``main()`` of every follower node (the Jazzy shape of ros2/demos, plus safety).

- rclpy is initialised without its own signal handlers; SIGINT and SIGTERM only set a stop
  flag that the spin loop checks between callbacks (an exception raised asynchronously inside
  rclpy's C++ bindings would turn into a RuntimeError there). The context stays up while
  ``destroy_node()`` publishes the final stop command, and a requested stop exits 0 without a
  traceback. A callback may also end the run with ``request_stop()`` or KeyboardInterrupt.
- The executor spins with a wall-clock timeout, so a stop request is seen even when simulated
  time stands still (no /clock) and the wait set would otherwise block for ever.
- A start-up failure (bad parameter, missing hardware, bad model file) is one log line and
  exit status 1; an exception escaping a callback is logged, the nodes are destroyed (their
  destroy_node stops the motors) and the status is 1.
- Several nodes can share one process and one executor (``run_nodes``): the single-process
  mode for small boards, with the same topics, parameters and shutdown behaviour.
- The teardown is bounded: if destroying the nodes (after their final stop commands) has not
  finished within TEARDOWN_LIMIT, faulthandler prints every thread's traceback and the process
  exits with status 1 instead of hanging until SIGKILL. Fast DDS 2.14 can deadlock a
  participant's destruction against discovery callbacks about peers leaving at the same moment
  (the launcher stops nodes one at a time for that reason; docs/ARCHITECTURE.md).
- The executor is rclpy's EventsExecutor (``rclpy.experimental``, in C++) unless the
  environment variable ``FOLLOWER_EXECUTOR`` says ``single`` (rclpy's SingleThreadedExecutor).
  The Python executor rebuilds its wait set over every entity of every node at each wake-up;
  on these nodes (100 Hz /clock in simulation, 50 Hz encoders and control, 30 fps frames) that
  was most of their CPU: bench/bench_latency.py measures both (latency.json).
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import traceback
from collections.abc import Callable, Sequence

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

NodeFactory = Callable[[], Node]


class StartupError(RuntimeError):
    """A node cannot start (missing device, refused configuration): one line, exit 1."""


# Exceptions that mean "this configuration cannot run", reported in one line.
STARTUP_ERRORS: tuple[type[BaseException], ...] = (StartupError, ParameterException,
                                                   ValueError, OSError)
SPIN_PERIOD = 0.2   # s of wall time between checks for a stop request
# s for destroying the nodes once the run ended: then tracebacks and exit 1 (a hung teardown);
# below the launcher's STOP_TIMEOUT before it escalates a stop (so the hung node reports
# itself), above the final commands' 1 s waits (follower_ros.shutdown.publish_final).
TEARDOWN_LIMIT = 8.0
EXECUTOR_ENV = 'FOLLOWER_EXECUTOR'
EVENTS_EXECUTOR = 'events'     # rclpy.experimental.EventsExecutor (C++ event queue)
PYTHON_EXECUTOR = 'single'     # rclpy's SingleThreadedExecutor (the Python wait-set loop)
EXECUTORS = (EVENTS_EXECUTOR, PYTHON_EXECUTOR)
DEFAULT_EXECUTOR = EVENTS_EXECUTOR


def make_executor(name: str | None = None) -> Executor:
    """The executor ``name`` (default: ``$FOLLOWER_EXECUTOR``, else DEFAULT_EXECUTOR);
    StartupError for an unknown name."""
    name = os.environ.get(EXECUTOR_ENV, DEFAULT_EXECUTOR) if name is None else name
    if name == EVENTS_EXECUTOR:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if name == PYTHON_EXECUTOR:
        return SingleThreadedExecutor()
    raise StartupError(f'{EXECUTOR_ENV}={name!r} names no executor: use one of '
                       f'{", ".join(EXECUTORS)}')


_stop_requested = False


def request_stop(*_: object) -> None:
    """Ask the running spin loop to stop (also the SIGINT/SIGTERM handler); async-safe."""
    global _stop_requested
    _stop_requested = True


def stop_requested() -> bool:
    """True once a stop was requested (for nodes that run a loop of their own)."""
    return _stop_requested


def run_nodes(factories: Sequence[NodeFactory], args: list[str] | None = None,
              name: str = 'follower', name_by_factory: bool = True,
              until: Callable[[], bool] | None = None) -> int:
    """Build the nodes in order, spin them on one executor, destroy them in reverse order.

    A start-up failure is named by the failing factory's ``__name__`` (``name_by_factory``)
    or by ``name``. ``until`` ends the run (status 0) when it returns True (a simulation that
    reached its duration); it is checked between callbacks.

    Returns the exit status: 0 after a requested stop (SIGINT, SIGTERM, context shutdown),
    1 after a start-up failure or an exception in a callback.
    """
    global _stop_requested
    _stop_requested = False
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, request_stop)
                for sig in (signal.SIGINT, signal.SIGTERM)}
    nodes: list[Node] = []
    executor: Executor | None = None
    status = 0
    try:
        executor = make_executor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
            if _stop_requested:
                break
        while rclpy.ok() and not _stop_requested and not (until is not None and until()):
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except STARTUP_ERRORS as exc:
        if len(nodes) == len(factories) or not name_by_factory or executor is None:
            where = name
        else:
            where = _factory_name(factories[len(nodes)])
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
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT, exit=True)
        for node in reversed(nodes):
            try:
                executor.remove_node(node)
                node.destroy_node()
            except Exception as exc:  # noqa: BLE001 - keep destroying the others
                rclpy.logging.get_logger(name).error(f'destroying {node.get_name()}: {exc}')
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return status


def _factory_name(factory: NodeFactory) -> str:
    return getattr(factory, '__name__', type(factory).__name__)


def run(factory: NodeFactory, args: list[str] | None = None, name: str | None = None) -> int:
    """``run_nodes`` for one node; ``name`` labels the log lines (the node's name)."""
    return run_nodes([factory], args=args, name=name or _factory_name(factory),
                     name_by_factory=False)


def main_for(factory: NodeFactory, name: str) -> Callable[[list[str] | None], None]:
    """A console-script ``main(args=None)`` that runs ``factory`` and exits with its status."""
    def main(args: list[str] | None = None) -> None:
        status = run(factory, args=args, name=name)
        if status:
            sys.exit(status)
    main.__doc__ = f'Run the {name} node (follower_ros.runner: exit 0 on Ctrl-C/SIGTERM).'
    return main
