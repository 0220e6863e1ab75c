"""Step responses of the PI velocity loops (eqs. 5-9) with the default gains (section 5.5).

Runs the v and omega loops at 50 Hz on
  * the first-order wheel-velocity model (tau 0.06 s, the simulator's default, and 0.1 s), and
  * the simulator's motor model (follower_core.sim.robot_model.DiffDriveModel: lag plus
    acceleration limit, quantised encoders), measuring the twist
      - the way the robot does by default: EncoderOdometry (eqs. 15-21) with its default
        ``speed_estimate`` (the motor-model observer of follower_core.speed_estimate, fed with
        the wheel commands as the odometry node is fed with wheel/command),
      - from tick differences (``speed_estimate: ticks``, window 1 and 5),
      - with the observer's motor model off (real lag 0.09 s and 0.04 s, model 0.06 s),
      - with the paper's plain integral of eq. 5 (``reference_time_constant`` 0),
      - with the true body twist (an ideal sensor),
prints rise time (10-90 %), settling time (2 %) and overshoot against the paper's 0.254 s /
0.451 s / none, checks the floor (the default feedback, worst over several step sizes of
either sign) and saves bench/results/pi_step.json and bench/results/pi_step.png (Figs. 17-18,
rise and settling marked).

Usage: python bench/bench_pi_step.py [--v-step 0.5] [--omega-step 2.0] [--duration 1.5]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))

from follower_core import pi_controller as pi  # noqa: E402
from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds  # noqa: E402
from follower_core.odometry import DEFAULT_SPEED_ESTIMATE, EncoderOdometry  # noqa: E402
from follower_core.robot import RobotParams  # noqa: E402

RESULTS = ROOT / 'bench' / 'results'
RATE = 50.0
PAPER = {'rise_time': 0.254, 'settling_time': 0.451, 'overshoot_percent': 0.0}
DEFAULT = 'encoders, default speed estimate'      # EncoderOdometry's default (the observer)
SHOWN = ('encoders, tick differences', DEFAULT, 'true twist')
# Step sizes over which the floor is checked (worst case), both signs.
FLOOR_STEPS = {'v': (0.1, 0.2, 0.3, 0.5, 0.8, -0.3), 'omega': (0.5, 1.0, 2.0, 3.0, -2.0)}


def sim_model_step(which: str, target: float, duration: float, measure: str,
                   velocity_window: int = 1, motor_tau: float = 0.06,
                   gains: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Step on the simulator's DiffDriveModel; returns (t, true v or omega).

    ``measure`` 'true' feeds the controller the model's body twist, 'default' the twist of
    EncoderOdometry with its default speed_estimate (given the wheel commands, as the odometry
    node gets wheel/command), 'ticks' the tick differences averaged over ``velocity_window``
    encoder intervals. ``motor_tau`` is the simulated motor's lag (the observer's model stays
    at its default), ``gains`` keyword arguments of VelocityPIController (default: the shipped
    ones).
    """
    from follower_core.sim.robot_model import DiffDriveModel, RobotModelConfig
    robot = RobotParams()
    model = DiffDriveModel(robot, RobotModelConfig(motor_time_constant=motor_tau))
    kinematics = DiffDriveKinematics(robot.wheel_radius, robot.wheel_separation)
    odometry = EncoderOdometry(robot.wheel_radius, robot.wheel_separation,
                               robot.ticks_per_revolution, robot.encoder_counter_bits,
                               velocity_window, max_wheel_speed=robot.max_wheel_speed,
                               **({'speed_estimate': 'ticks'} if measure == 'ticks' else {}))
    odometry.update(*model.encoder_ticks(), 0.0)
    controller = pi.VelocityPIController(max_linear_speed=robot.max_linear_speed,
                                         max_angular_speed=robot.max_angular_speed,
                                         **(gains or {}))
    dt = 1.0 / RATE
    steps = int(round(duration * RATE))
    times = np.arange(steps + 1) * dt
    truth = np.zeros(steps + 1)
    index = 0 if which == 'v' else 1
    measured = (0.0, 0.0)
    for k in range(steps):
        if which == 'v':
            v_c, omega_c = controller.update(target, 0.0, *measured, dt)
        else:
            v_c, omega_c = controller.update(0.0, target, *measured, dt)
        wheels = limit_wheel_speeds(*kinematics.wheel_speeds(v_c, omega_c),
                                    robot.max_wheel_speed)
        model.set_command(*wheels)
        odometry.set_wheel_command(*wheels)              # the odometry node's wheel/command
        for _ in range(4):                               # the simulator's 5 ms sub-steps
            model.add_rotation(model.advance_wheels(dt / 4))
        state = odometry.update(*model.encoder_ticks(), dt)
        true_twist = model.body_twist()
        measured = true_twist if measure == 'true' else (state.v, state.omega)
        truth[k + 1] = true_twist[index]
    return times, truth


def metrics_of(t: np.ndarray, y: np.ndarray, target: float) -> dict:
    """step_metrics as a dict, with the samples."""
    metrics = pi.step_metrics(t, y, target)
    return {'target': target, 'rise_time': metrics.rise_time,
            'settling_time': metrics.settling_time,
            'overshoot_percent': metrics.overshoot_percent,
            'steady_state_error': metrics.steady_state_error, 't': t.tolist(), 'y': y.tolist()}


def run(v_step: float, omega_step: float, duration: float) -> dict:
    """All responses and their metrics."""
    cases: dict = {}
    for which, target in (('v', v_step), ('omega', omega_step)):
        for tau in (0.06, 0.1):
            t, y = pi.simulate_velocity_step(target, tau, duration=duration, rate=RATE,
                                             which=which)
            cases[f'{which} first-order tau={tau:g}s'] = (t, y, target)
        for measure, window, motor_tau, gains, label in (
                ('true', 1, 0.06, None, 'true twist'),
                ('default', 1, 0.06, None, DEFAULT),
                ('ticks', 1, 0.06, None, 'encoders, tick differences'),
                ('ticks', 5, 0.06, None, 'encoders, tick differences, window 5'),
                ('default', 1, 0.09, None, DEFAULT + ', motor tau 0.09 s (model 0.06 s)'),
                ('default', 1, 0.04, None, DEFAULT + ', motor tau 0.04 s (model 0.06 s)'),
                ('default', 1, 0.06, {'reference_time_constant': 0.0},
                 DEFAULT + ", eq. 5's plain integral")):
            response = sim_model_step(which, target, duration, measure, window, motor_tau,
                                      gains)
            cases[f'{which} sim motor, {label}'] = (*response, target)
    return {name: metrics_of(t, y, target) for name, (t, y, target) in cases.items()}


def floor_check(duration: float) -> dict:
    """The floor with the default feedback: worst rise, settling, overshoot over FLOOR_STEPS."""
    floors = {}
    for which, targets in FLOOR_STEPS.items():
        per_step = {}
        for target in targets:
            r = metrics_of(*sim_model_step(which, target, max(duration, 2.0), 'default'),
                           target)
            keys = ('rise_time', 'settling_time', 'overshoot_percent')
            per_step[f'{target:g}'] = {k: r[k] for k in keys}
        worst = {k: max(m[k] for m in per_step.values())
                 for k in ('rise_time', 'settling_time', 'overshoot_percent')}
        floors[which] = {**worst,
                         'rise_time_ok': worst['rise_time'] <= PAPER['rise_time'],
                         'settling_time_ok': worst['settling_time'] <= PAPER['settling_time'],
                         'no_overshoot': worst['overshoot_percent'] == 0.0,
                         'steps': per_step}
    return floors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--v-step', type=float, default=0.5, help='m/s')
    parser.add_argument('--omega-step', type=float, default=2.0, help='rad/s')
    parser.add_argument('--duration', type=float, default=1.5, help='s')
    args = parser.parse_args()
    results = run(args.v_step, args.omega_step, args.duration)
    gains = {'kp_v': pi.DEFAULT_KP_V, 'ki_v': pi.DEFAULT_KI_V,
             'kp_omega': pi.DEFAULT_KP_OMEGA, 'ki_omega': pi.DEFAULT_KI_OMEGA,
             'reference_time_constant': pi.DEFAULT_REFERENCE_TIME_CONSTANT,
             'rate_hz': RATE}
    print(f'default gains {gains}; paper: rise {PAPER["rise_time"]} s, settling '
          f'{PAPER["settling_time"]} s, no overshoot')
    print(f'{"case":72s} {"rise s":>8s} {"settle s":>9s} {"overshoot %":>12s}')
    for name, r in results.items():
        print(f'{name:72s} {r["rise_time"]:8.3f} {r["settling_time"]:9.3f} '
              f'{r["overshoot_percent"]:12.3f}')
    floors = floor_check(args.duration)
    for which, f in floors.items():
        print(f'floor, {which}, default feedback, worst over steps {list(f["steps"])}: rise '
              f'{f["rise_time"]:.3f} s, settling {f["settling_time"]:.3f} s, overshoot '
              f'{f["overshoot_percent"]:.3f} %')
    RESULTS.mkdir(parents=True, exist_ok=True)
    summary = {name: {k: v for k, v in r.items() if k not in ('t', 'y')}
               for name, r in results.items()}
    (RESULTS / 'pi_step.json').write_text(json.dumps(
        {'gains': gains, 'paper': PAPER, 'default_speed_estimate': DEFAULT_SPEED_ESTIMATE,
         'cases': summary, 'floors_default_feedback': floors}, indent=2) + '\n',
        encoding='utf-8')
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for axis, which, unit, title in ((axes[0], 'v', 'm/s', 'Fig. 17: linear velocity step'),
                                     (axes[1], 'omega', 'rad/s',
                                      'Fig. 18: angular velocity step')):
        target = None
        for label in SHOWN:
            r = results[f'{which} sim motor, {label}']
            line, = axis.plot(r['t'], r['y'], label=f"{label}: rise {r['rise_time']:.3f} s, "
                              f"settling {r['settling_time']:.3f} s", linewidth=1.2)
            target = r['target']
            if label == DEFAULT:
                t, y = np.asarray(r['t']), np.asarray(r['y']) / target
                t10, t90 = (float(np.interp(level, y[:int(np.argmax(y >= 0.95)) + 1],
                                            t[:int(np.argmax(y >= 0.95)) + 1]))
                            for level in (0.1, 0.9))
                axis.axvspan(t10, t90, color=line.get_color(), alpha=0.15,
                             label=f'default: rise 10-90 % ({r["rise_time"]:.3f} s)')
                axis.plot([t10, t90], [0.1 * target, 0.9 * target], 'o',
                          color=line.get_color(), markersize=4)
                if math.isfinite(r['settling_time']):
                    axis.axvline(r['settling_time'], color=line.get_color(), linestyle=':',
                                 linewidth=1.2,
                                 label=f'default: settled (2 %) {r["settling_time"]:.3f} s')
        axis.axhline(target, color='k', linestyle=':', linewidth=0.8, label='desired')
        axis.axhspan(0.98 * target, 1.02 * target, color='k', alpha=0.06, label='2 % band')
        axis.axvline(PAPER['rise_time'], color='grey', linestyle='--', linewidth=0.8,
                     label='paper rise 0.254 s')
        axis.axvline(PAPER['settling_time'], color='grey', linestyle='-.', linewidth=0.8,
                     label='paper settling 0.451 s')
        axis.set_xlim(0, 1.0)
        axis.set_title(title, fontsize=9)
        axis.set_xlabel('time (s)')
        axis.set_ylabel(f'{which} ({unit}), true')
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=6, loc='lower right')
    figure.tight_layout()
    figure.savefig(RESULTS / 'pi_step.png', dpi=90)
    print(f'saved {RESULTS / "pi_step.json"} and {RESULTS / "pi_step.png"}')


if __name__ == '__main__':
    main()
