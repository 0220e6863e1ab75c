"""`robot`: the full follower graph on the real drivers (camera, ultrasonic, motor_driver).

    ros2 run follower_bringup robot --camera-device /dev/video0
    ros2 run follower_bringup robot --video footage.mp4      # replay recorded camera footage

Same processing nodes as `sim`, on wall-clock time. A driver whose hardware is missing exits
with status 1 and a message, and the launcher then stops the whole graph.
"""
from __future__ import annotations

import argparse
import sys

from follower_bringup.graphs import GRAPH_TOPICS, robot_graph
from follower_bringup.launch_options import (add_launch_options, apply_launch_options,
                                             parse_launch_args)
from follower_bringup.process_launcher import LaunchError, Launcher


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='robot', description=__doc__.split('\n\n')[0])
    parser.add_argument('--camera-device', default='', help='V4L2 device, e.g. /dev/video0')
    parser.add_argument('--video', default='', help='replay a video file instead of a camera')
    parser.add_argument('--model', default='', help='planner model file (default: shipped)')
    add_launch_options(parser)
    args = parse_launch_args(parser, sys.argv[1:] if argv is None else argv)
    try:
        specs = robot_graph(camera_device=args.camera_device, video_file=args.video,
                            model_path=args.model)
        specs = apply_launch_options(specs, args, topics=GRAPH_TOPICS, sim_time=False)
    except (LaunchError, KeyError) as error:
        print(f'robot: {error}', file=sys.stderr)
        return 1
    return Launcher(specs).run()


if __name__ == '__main__':
    sys.exit(main())
