"""The paper's Figs. 19-27 from this software's own runs through the full ROS graph.

For env1-3 (section 5.6) the shipped MLP planner drives the whole graph of separate processes
on simulated time (``ros2 run follower_bringup sim``, world seed 0: the scenario as written);
the benchmark's recorder (follower_planner.benchmark.run_ros) records the topics, and this
script draws from them:

* Figs. 19-21 (``env<k>_paths.png``): the actual path (/odom, placed at the robot's start),
  the desired path (each /cmd_vel v and omega of the planner integrated over the 0.5 s step
  it was held, from the odometry pose where it arrived, as section 5.6 defines it), the
  ground-truth path (/sim/ground_truth/odom), the ball's path (/sim/ground_truth/ball) and
  the obstacles (dashed: appears during the run);
* Figs. 22-27 (``env<k>_velocities.png``): desired (/cmd_vel) against controlled
  (/cmd_vel_controlled, eqs. 8-9) v and omega over time, with the measured (/odom) and true
  values.

The recorded series are saved to bench/results/figures/paper_runs.json; ``--from-json`` redraws
from that file without running the graph. Usage::

    python bench/bench_figures.py [--scenarios env1,env2,env3] [--from-json]

About a minute of wall time per scenario (the graph runs at real time).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from follower_core import evaluation_suite as suite  # noqa: E402
from follower_core.sim.geometry import rect_corners  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / 'bench' / 'results' / 'figures'
FIGURE_NUMBERS = {'env1': (19, 22, 23), 'env2': (20, 24, 25), 'env3': (21, 26, 27)}


def integrate_commands(commands: np.ndarray, poses: np.ndarray, end_time: float) -> np.ndarray:
    """The desired path (section 5.6): from the robot's pose (odometry, world frame, rows
    [t, x, y, theta]) when each command arrived, its (v, omega) integrated over the step it was
    held; rows (x, y), a NaN row between steps."""
    rows = []
    for k, (t, v, omega) in enumerate(commands):
        t_next = commands[k + 1, 0] if k + 1 < len(commands) else end_time
        i = min(int(np.searchsorted(poses[:, 0], t)), len(poses) - 1)
        x, y, theta = poses[i, 1:4]
        rows.append((x, y))
        for h in np.full(10, (t_next - t) / 10):          # the exact arc, drawn in 10 pieces
            if abs(omega) < 1e-9:
                x, y = x + v * h * math.cos(theta), y + v * h * math.sin(theta)
            else:
                radius = v / omega
                x += radius * (math.sin(theta + omega * h) - math.sin(theta))
                y -= radius * (math.cos(theta + omega * h) - math.cos(theta))
                theta += omega * h
            rows.append((x, y))
        rows.append((math.nan, math.nan))
    return np.array(rows)


def odom_in_world(odom: np.ndarray, start: tuple[float, float, float]) -> np.ndarray:
    """/odom rows [t, x, y, theta, ...] (odom frame = the robot's start pose, REP 105) as
    [t, x, y, theta] in the world frame."""
    x0, y0, th0 = start
    c, s = math.cos(th0), math.sin(th0)
    return np.column_stack([odom[:, 0], x0 + c * odom[:, 1] - s * odom[:, 2],
                            y0 + s * odom[:, 1] + c * odom[:, 2], odom[:, 3] + th0])


def draw_paths(name: str, topics: dict, path: Path) -> None:
    """Figs. 19-21 of one scenario."""
    scenario = suite.spec_scenario(suite.RunSpec('mlp', name, 0))
    start = tuple(topics['robot_start'])
    truth, ball = np.array(topics['truth']), np.array(topics['ball'])
    odom, commands = np.array(topics['odom']), np.array(topics['cmd_vel'])
    actual = odom_in_world(odom, start)
    desired = integrate_commands(commands, actual, float(truth[-1, 0]))
    figure, axis = plt.subplots(figsize=(6.2, 4.2))
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        sudden = obstacle.appear_at > 0
        axis.add_patch(Polygon(corners, closed=True, facecolor='#bbbbbb' if not obstacle.glass
                               else '#cce0ff', edgecolor='k', linestyle='--' if sudden else '-',
                               alpha=0.8))
        if sudden:
            axis.annotate(f'appears {obstacle.appear_at:g} s', corners.mean(axis=0),
                          fontsize=6, ha='center')
    axis.plot(ball[:, 1], ball[:, 2], color='gold', linewidth=2.5, label='ball (truth)')
    axis.plot(truth[:, 1], truth[:, 2], color='k', linewidth=1.2, label='ground truth')
    axis.plot(actual[:, 1], actual[:, 2], color='tab:blue', linestyle='--', linewidth=1.2,
              label='actual (odometry)')
    axis.plot(desired[:, 0], desired[:, 1], color='tab:red', linewidth=1.0,
              label='desired (each step\'s v, omega integrated from the odometry pose)')
    axis.plot(*start[:2], 'ks', markersize=5)
    axis.set_aspect('equal')
    axis.set_xlabel('x (m)')
    axis.set_ylabel('y (m)')
    number = FIGURE_NUMBERS.get(name, ('?',))[0]
    axis.set_title(f'Fig. {number} ({name}): paths through the ROS graph', fontsize=9)
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=6, loc='best')
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)


def draw_velocities(name: str, topics: dict, path: Path) -> None:
    """Figs. 22-27 of one scenario: desired against controlled v and omega."""
    truth, odom = np.array(topics['truth']), np.array(topics['odom'])
    commands = np.array(topics['cmd_vel'])
    controlled = np.array(topics['cmd_vel_controlled']).reshape(-1, 3)
    numbers = FIGURE_NUMBERS.get(name, ('?', '?', '?'))
    figure, axes = plt.subplots(2, 1, figsize=(7, 4.6), sharex=True)
    for axis, column, unit, number in ((axes[0], 1, 'v (m/s)', numbers[1]),
                                       (axes[1], 2, 'omega (rad/s)', numbers[2])):
        axis.step(commands[:, 0], commands[:, column], where='post', color='tab:red',
                  linewidth=1.4, label='desired (/cmd_vel)')
        axis.plot(controlled[:, 0], controlled[:, column], color='tab:green', linewidth=0.9,
                  label='controlled (/cmd_vel_controlled)')
        axis.plot(odom[:, 0], odom[:, column + 3], color='tab:blue', linewidth=0.6,
                  alpha=0.6, label='measured (/odom)')
        axis.plot(truth[:, 0], truth[:, column + 3], color='k', linewidth=0.7, alpha=0.7,
                  label='true')
        axis.set_ylabel(unit)
        axis.set_title(f'Fig. {number} ({name}): desired vs controlled {unit.split()[0]}',
                       fontsize=8)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=6, loc='upper right')
    axes[1].set_xlabel('simulated time (s)')
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)


def record(names: list[str]) -> dict:
    """Run each scenario through the ROS graph and keep its topics."""
    from follower_planner.benchmark import model_paths, parse_key, run_ros
    paths = model_paths()
    runs = {}
    domain = int(os.environ.get('ROS_DOMAIN_ID', str(1 + os.getpid() % 100)))
    with tempfile.TemporaryDirectory(prefix='figures-') as work:
        for name in names:
            started = time.perf_counter()
            result = run_ros(parse_key(f'mlp:{name}:0:0.5', paths), Path(work),
                             domain_id=domain, keep_topics=True)
            print(f"{name}: success {result['success']}, collisions {result['collisions']}, "
                  f"min clearance {result['min_clearance']:.3f} m, final distance "
                  f"{result['final_distance']:.3f} m ({time.perf_counter() - started:.0f} s)")
            runs[name] = result
    return runs


def _rounded(value):
    if isinstance(value, float):
        return round(value, 4)
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenarios', default='env1,env2,env3')
    parser.add_argument('--from-json', action='store_true',
                        help='redraw from bench/results/figures/paper_runs.json')
    args = parser.parse_args(argv)
    FIGURES.mkdir(parents=True, exist_ok=True)
    data_file = FIGURES / 'paper_runs.json'
    names = [n for n in args.scenarios.split(',') if n]
    if args.from_json:
        runs = json.loads(data_file.read_text(encoding='utf-8'))['runs']
    else:
        runs = record(names)
        data_file.write_text(json.dumps(_rounded({
            'source': 'ROS graph (sim launcher, separate processes, simulated time), shipped '
                      'MLP, world seed 0', 'command': 'python bench/bench_figures.py',
            'runs': runs})), encoding='utf-8')
    for name in names:
        draw_paths(name, runs[name]['topics'], FIGURES / f'{name}_paths.png')
        draw_velocities(name, runs[name]['topics'], FIGURES / f'{name}_velocities.png')
    print(f'saved {data_file} and {2 * len(names)} PNGs in {FIGURES}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
