"""Step responses of the PI velocity loops (eqs. 5-9) with the default gains (section 5.5).

Runs the v and omega loops at 50 Hz on
  * the first-order wheel-velocity model (tau 0.06 s, the simulator's default, and 0.1 s), and
  * the simulator's motor model (follower_core.sim.robot_model.DiffDriveModel: lag plus
    acceleration limit), once measuring the true body twist and once measuring it the way the
    robot does, from the quantised encoder counters through EncoderOdometry (eqs. 15-21),
    and from the same counters through the motor-model observer of
    follower_core.speed_estimate (also with a motor lag the observer's model gets wrong),
prints rise time (10-90 %), settling time (2 %) and overshoot against the paper's 0.254 s /
0.451 s / none, and saves bench/results/pi_step.json and bench/results/pi_step.png (Figs. 17-18).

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
from follower_core.odometry import EncoderOdometry  # noqa: E402
from follower_core.robot import RobotParams  # noqa: E402

RESULTS = ROOT / 'bench' / 'results'
RATE = 50.0
PAPER = {'rise_time': 0.254, 'settling_time': 0.451, 'overshoot_percent': 0.0}
OBSERVER = 'encoders, motor-model observer'     # follower_core.speed_estimate
# The settling band is 2 %: an overshoot inside it is counted, and reported, but it does not
# keep a response from having settled.
SHOWN = ('encoders twist', OBSERVER, 'true twist')


def sim_model_step(which: str, target: float, duration: float, measure: str,
                   velocity_window: int = 1, motor_tau: float = 0.06,
                   observer: dict | None = None, gains: dict | None = None
                   ) -> tuple[np.ndarray, np.ndarray] | None:
    """Step on the simulator's DiffDriveModel; None (with a note) when it is not importable.

    ``measure`` 'true' feeds the controller the model's body twist, 'encoders' the odometry's
    twist averaged over ``velocity_window`` encoder intervals (the odometry node's
    velocity_rolling_window_size), 'observer' the same counters through
    follower_core.speed_estimate.EncoderSpeedObserver (motor-model observer, ``observer``
    its keyword arguments) with the wheel commands. ``motor_tau`` is the simulated motor's lag,
    ``gains`` keyword arguments of VelocityPIController (default: the shipped gains).
    """
    try:
        from follower_core.sim.robot_model import DiffDriveModel, RobotModelConfig
    except ImportError as exc:
        print(f'note: simulator motor model not importable ({exc}); skipped')
        return None
    robot = RobotParams()
    from follower_core.speed_estimate import EncoderSpeedObserver
    model = DiffDriveModel(robot, RobotModelConfig(motor_time_constant=motor_tau))
    estimator = EncoderSpeedObserver(robot.wheel_radius, robot.wheel_separation,
                                     robot.ticks_per_revolution, robot.encoder_counter_bits,
                                     **(observer or {}))
    estimator.update(*model.encoder_ticks(), 0.0, 0.0, 0.0)
    kinematics = DiffDriveKinematics(robot.wheel_radius, robot.wheel_separation)
    odometry = EncoderOdometry(robot.wheel_radius, robot.wheel_separation,
                               robot.ticks_per_revolution, robot.encoder_counter_bits,
                               velocity_window)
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
        for _ in range(4):                               # the simulator's 5 ms sub-steps
            model.add_rotation(model.advance_wheels(dt / 4))
        ticks = model.encoder_ticks()
        state = odometry.update(*ticks, dt)
        estimate = estimator.update(*ticks, *wheels, dt)
        true_twist = model.body_twist()
        measured = {'true': true_twist, 'encoders': (state.v, state.omega),
                    'observer': estimate}[measure]
        truth[k + 1] = true_twist[index]
    return times, truth


def run(v_step: float, omega_step: float, duration: float) -> dict:
    """All responses and their metrics."""
    cases: dict = {}
    for which, target in (('v', v_step), ('omega', omega_step)):
        for tau in (0.06, 0.1):
            t, y = pi.simulate_velocity_step(target, tau, duration=duration, rate=RATE,
                                             which=which)
            cases[f'{which} first-order tau={tau:g}s'] = (t, y, target)
        for measure, window, motor_tau, label in (
                ('true', 1, 0.06, 'true twist'),
                ('encoders', 1, 0.06, 'encoders twist'),
                ('encoders', 5, 0.06, 'encoders twist, window 5'),
                ('observer', 1, 0.06, OBSERVER),
                ('observer', 1, 0.09, OBSERVER + ', motor tau 0.09 s (model 0.06 s)'),
                ('observer', 1, 0.04, OBSERVER + ', motor tau 0.04 s (model 0.06 s)')):
            response = sim_model_step(which, target, duration, measure, window, motor_tau)
            if response is not None:
                cases[f'{which} sim motor, {label}'] = (*response, target)
    results = {}
    for name, (t, y, target) in cases.items():
        metrics = pi.step_metrics(t, y, target)
        results[name] = {'target': target, 'rise_time': metrics.rise_time,
                         'settling_time': metrics.settling_time,
                         'overshoot_percent': metrics.overshoot_percent,
                         'steady_state_error': metrics.steady_state_error,
                         't': t.tolist(), 'y': y.tolist()}
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--v-step', type=float, default=0.5, help='m/s')
    parser.add_argument('--omega-step', type=float, default=2.0, help='rad/s')
    parser.add_argument('--duration', type=float, default=1.5, help='s')
    args = parser.parse_args()
    results = run(args.v_step, args.omega_step, args.duration)
    gains = {'kp_v': pi.DEFAULT_KP_V, 'ki_v': pi.DEFAULT_KI_V,
             'kp_omega': pi.DEFAULT_KP_OMEGA, 'ki_omega': pi.DEFAULT_KI_OMEGA,
             'rate_hz': RATE}
    print(f'default gains {gains}; paper: rise {PAPER["rise_time"]} s, settling '
          f'{PAPER["settling_time"]} s, no overshoot')
    print(f'{"case":42s} {"rise s":>8s} {"settle s":>9s} {"overshoot %":>12s}')
    for name, r in results.items():
        print(f'{name:42s} {r["rise_time"]:8.3f} {r["settling_time"]:9.3f} '
              f'{r["overshoot_percent"]:12.2f}')
    RESULTS.mkdir(parents=True, exist_ok=True)
    summary = {name: {k: v for k, v in r.items() if k not in ('t', 'y')}
               for name, r in results.items()}
    (RESULTS / 'pi_step.json').write_text(json.dumps(
        {'gains': gains, 'paper': PAPER, 'cases': summary}, indent=2) + '\n', encoding='utf-8')

    floors = {}
    for which in ('v', 'omega'):
        r = results[f'{which} sim motor, {OBSERVER}']
        floors[which] = {'rise_time_ok': r['rise_time'] <= PAPER['rise_time'],
                         'settling_time_ok': r['settling_time'] <= PAPER['settling_time'],
                         'overshoot_percent': r['overshoot_percent']}
    document = json.loads((RESULTS / 'pi_step.json').read_text(encoding='utf-8'))
    document['floors_with_observer'] = floors
    (RESULTS / 'pi_step.json').write_text(json.dumps(document, indent=2) + '\n',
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
            if label == OBSERVER:
                t, y = np.asarray(r['t']), np.asarray(r['y'])
                for level in (0.1, 0.9):
                    k = int(np.argmax(y >= level * target))
                    axis.plot(t[k], y[k], 'o', color=line.get_color(), markersize=4)
                if math.isfinite(r['settling_time']):
                    axis.axvline(r['settling_time'], color=line.get_color(), linestyle=':',
                                 linewidth=1)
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
