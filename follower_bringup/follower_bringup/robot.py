"""`robot`: the full follower graph on the real drivers (camera, ultrasonic, motor_driver).

    ros2 run follower_bringup robot --board rpi4                 # a Raspberry Pi 4's pin map
    ros2 run follower_bringup robot --board beaglebone_black --single-process
    ros2 run follower_bringup robot --board my_board.yaml --video footage.mp4
    ros2 run follower_bringup robot --board rpi4 --fake-devices --video footage.mp4   # no robot

Same processing nodes as `sim`, on wall-clock time. ``--board`` adds a board file (pin map,
robot constants, rates; follower_bringup/config/boards/) after every node's own parameter
file. ``--single-process`` runs every node in this one process on one executor (compose);
otherwise each node is a process of its own. ``--fake-devices`` puts the sonar and motor
drivers on fake devices (backend fake: the hardware code on a fake gpiod chip and PWM tree).
A driver whose hardware is missing exits with status 1 and a message, and the whole graph
stops. Ctrl-C: exit status 130 with separate processes, 0 in the single process.
"""
from __future__ import annotations

import argparse
import sys

from follower_bringup.compose import board_file, run_specs
from follower_bringup.graphs import GRAPH_TOPICS, robot_graph
from follower_bringup.launch_options import (add_launch_options, apply_launch_options,
                                             parse_launch_args)
from follower_bringup.process_launcher import LaunchError, Launcher

FAKEABLE = ('ultrasonic', 'motor_driver')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='robot', description=__doc__.split('\n\n')[0])
    parser.add_argument('--board', default='',
                        help='board file: rpi4, rpi5, beaglebone_black or a YAML path')
    parser.add_argument('--camera-device', default='', help='V4L2 device, e.g. /dev/video0')
    parser.add_argument('--video', default='', help='replay a video file instead of a camera')
    parser.add_argument('--model', default='', help='planner model file (default: shipped)')
    parser.add_argument('--single-process', action='store_true',
                        help='all nodes in this process on one executor (small boards)')
    parser.add_argument('--fake-devices', action='store_true',
                        help='sonars and motors on fake devices (tests, a dry run)')
    add_launch_options(parser)
    args = parse_launch_args(parser, sys.argv[1:] if argv is None else argv)
    if args.single_process and (args.namespace or args.bag or args.foxglove):
        parser.error('--single-process runs the nodes only: start --namespace, --bag and '
                     '--foxglove runs with separate processes')
    try:
        board = [board_file(args.board)] if args.board else []
        specs = robot_graph(camera_device=args.camera_device, video_file=args.video,
                            model_path=args.model)
        for spec in specs:
            if args.fake_devices and spec.executable in FAKEABLE:
                spec.params['backend'] = 'fake'
            if args.video and spec.executable == 'camera':
                # The board names a webcam; a replayed file must win over it.
                spec.params.setdefault('backend', 'video')
            if not args.single_process:
                spec.param_files.extend(board)
        if args.single_process:
            return run_specs(specs, board)
        specs = apply_launch_options(specs, args, topics=GRAPH_TOPICS, sim_time=False)
    except (LaunchError, KeyError) as error:
        print(f'robot: {error}', file=sys.stderr)
        return 1
    return Launcher(specs).run()


if __name__ == '__main__':
    sys.exit(main())
