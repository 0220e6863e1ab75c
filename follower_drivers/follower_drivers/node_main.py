"""The Jazzy-shaped main() shared by the driver executables."""
from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from follower_drivers.backends import BackendUnavailable


def run_node(name: str, make_node: Callable[[], Node], args: list[str] | None = None) -> int:
    """Init rclpy, build one node, spin it; return the exit status.

    An unavailable backend or an invalid parameter is logged (stderr) and gives status 1, so a
    launcher sees that the driver did not start; the node's destroy_node() stops its hardware.
    """
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (BackendUnavailable, ParameterException, ValueError) as exc:
        rclpy.logging.get_logger(name).fatal(f'{name} cannot start: {exc}')
        status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


def exit_with(status: int) -> None:
    """sys.exit only for a failure so that console_scripts return 0 otherwise."""
    if status:
        sys.exit(status)
