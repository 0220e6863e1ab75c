"""follower_core: the ROS-free library behind the follower node graph.

Everything here is plain Python (numpy, OpenCV, optionally torch): pure functions and small
classes that take ``dt`` explicitly and never read a clock, so they are testable without ROS
and reusable on a board without it. The ROS nodes in the ``follower_*`` packages are thin
adapters around these modules. The paper is ``shared/reference/paper.md`` (Gona & Bandhakavi).
"""

__version__ = '0.1.0'
