"""`sim`: the full follower graph on the simulated world, ending with a short summary.

    ros2 run follower_bringup sim --scenario env1            # the paper's environment 1
    ros2 run follower_bringup sim --scenario my_world.yaml --real-time-factor 3
    ros2 run follower_bringup sim --duration 10 --bag runs/env1_bag --foxglove --namespace r1

Starts sim_world (world + mock camera, sonars, motors), odometry, ball_detector, planner and
pi_controller as separate processes on simulated time. The run ends when the scenario's
duration is over (or on Ctrl-C); its summary (JSON) and a top-down video land in --output.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from follower_bringup.graphs import SIM_TOPICS, sim_graph
from follower_bringup.launch_options import (add_launch_options, apply_launch_options,
                                             parse_launch_args)
from follower_bringup.process_launcher import EXIT_OK, LaunchError, Launcher
from follower_core.scenario_files import list_scenarios


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='sim', description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default='env1',
                        help=f'shipped scenario name ({", ".join(list_scenarios())}) or a '
                             'YAML path')
    parser.add_argument('--real-time-factor', type=float, default=1.0,
                        help='simulated seconds per wall second (default 1.0)')
    parser.add_argument('--seed', type=int, default=-1, help='-1: the scenario\'s own seed')
    parser.add_argument('--duration', type=float, default=-1.0, metavar='SECONDS',
                        help='simulated seconds to run (default -1: the scenario\'s duration)')
    parser.add_argument('--end-at-rest', type=float, default=0.0, metavar='SECONDS',
                        help='end the run once the ball has stopped and the robot has rested '
                             'at it for this long (default 0: the full duration)')
    parser.add_argument('--start-at-once', action='store_true',
                        help='start the world at once instead of holding it until the planner '
                             'and the controller report ready on diagnostics')
    parser.add_argument('--model', default='', help='planner model file (default: shipped)')
    parser.add_argument('--output', default='',
                        help='folder for summary.json and topdown.avi '
                             '(default: runs/<scenario>-<time>)')
    parser.add_argument('--no-video', action='store_true', help='do not record the top-down video')
    add_launch_options(parser)
    args = parse_launch_args(parser, argv)
    if not args.real_time_factor > 0:
        parser.error('--real-time-factor must be positive')
    if args.duration != -1.0 and not args.duration > 0:
        parser.error('--duration must be positive (or -1 for the scenario\'s own)')
    if not 0.0 <= args.end_at_rest <= 3600.0:
        parser.error('--end-at-rest must be between 0 and 3600 s')
    return args


def format_summary(summary: dict) -> str:
    """A few lines a person reads at the end of a run."""
    lines = [f"scenario {summary.get('scenario', '?')}: "
             f"{summary.get('sim_time', summary.get('duration', float('nan'))):.1f} s simulated"]
    keys = [('collisions', 'collisions', '{}'), ('min_clearance', 'min clearance', '{:.3f} m'),
            ('final_ball_distance', 'final robot-ball distance', '{:.3f} m'),
            ('path_length', 'robot path length', '{:.2f} m'),
            ('ball_reached', 'came to rest at the ball', '{}')]
    for key, label, fmt in keys:
        if key in summary:
            lines.append(f'  {label}: {fmt.format(summary[key])}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    name = Path(args.scenario).stem
    output = Path(args.output or f"runs/{name}-{time.strftime('%Y%m%d-%H%M%S')}").resolve()
    output.mkdir(parents=True, exist_ok=True)
    summary_file = output / 'summary.json'
    try:
        specs = sim_graph(args.scenario, real_time_factor=args.real_time_factor, seed=args.seed,
                          duration=args.duration, end_at_rest=args.end_at_rest,
                          wait_ready=not args.start_at_once,
                          model_path=args.model,
                          summary_file=str(summary_file),
                          video_file='' if args.no_video else str(output / 'topdown.avi'))
        specs = apply_launch_options(specs, args, topics=SIM_TOPICS, sim_time=True)
    except (LaunchError, KeyError) as error:
        print(f'sim: {error}', file=sys.stderr)
        return 1
    launcher = Launcher(specs)
    status = launcher.run()
    if status == EXIT_OK and summary_file.is_file():
        summary = json.loads(summary_file.read_text(encoding='utf-8'))
        print(format_summary(summary))
        print(f'  report: {output}')
        if args.bag:
            print(f'  bag: {Path(args.bag).resolve()}')
    elif status == EXIT_OK and launcher.interrupted:
        # The user stopped it (Ctrl-C): a clean stop, status 0, as every launcher.
        print('sim: stopped before the end of the run: no summary')
    elif status == EXIT_OK:
        print(f'sim: the run ended but wrote no summary to {summary_file}', file=sys.stderr)
        return 1
    return status


if __name__ == '__main__':
    sys.exit(main())
