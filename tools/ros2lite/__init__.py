"""ros2lite: a small stand-in for the ``ros2`` command line (ros2cli is not on PyPI).

It implements the subset of ``ros2 run``, ``ros2 pkg``, ``ros2 node``, ``ros2 topic`` and
``ros2 param`` the project uses, with the real commands' arguments and output format where
practical. See docs/ros2_cli.md for what is supported and how it differs.
"""

__version__ = '0.1.0'
