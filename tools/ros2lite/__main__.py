"""Entry point: ``python -m ros2lite <command> <verb> ...``."""
import sys

try:
    import rclpy  # noqa: F401  (fail early with a hint rather than deep in a verb)
except ImportError as error:
    sys.exit(f'ros2: cannot import rclpy ({error}); source scripts/env.sh first')

from ros2lite.cli import main

sys.exit(main())
