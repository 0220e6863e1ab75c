"""PI velocity control (eqs. 5-9) on a first-order motor; section 5.5's step-response figures."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from follower_core import pi_controller as pi
from follower_core.params_file import node_parameters
from follower_core.pi_controller import (FirstOrderMotor, PIController, VelocityPIController,
                                         simulate_velocity_step, step_metrics)

CONFIG = Path(__file__).resolve().parents[2] / 'follower_control' / 'config' / 'pi_controller.yaml'
PAPER_RISE, PAPER_SETTLING = 0.254, 0.451       # s, section 5.5
# "No overshoot": less than 1 % of the step, half the 2 % settling band, invisible in Figs. 17-18.
NO_OVERSHOOT_PERCENT = 1.0


@pytest.mark.parametrize('tau', [0.06, 0.1])
@pytest.mark.parametrize('which, target', [('v', 0.5), ('omega', 2.0), ('v', -0.3)])
def test_default_gains_meet_the_papers_step_response(tau, which, target):
    t, y = simulate_velocity_step(target, tau, duration=3.0, rate=50.0, which=which)
    metrics = step_metrics(t, y, target)
    assert metrics.rise_time <= PAPER_RISE
    assert metrics.settling_time <= PAPER_SETTLING
    assert metrics.overshoot_percent < NO_OVERSHOOT_PERCENT
    assert abs(metrics.steady_state_error) < 0.02 * abs(target)


def test_library_defaults_match_the_node_yaml():
    with CONFIG.open(encoding='utf-8') as stream:
        params = node_parameters(yaml.safe_load(stream), 'pi_controller')
    assert params['kp_v'] == pi.DEFAULT_KP_V
    assert params['ki_v'] == pi.DEFAULT_KI_V
    assert params['kp_omega'] == pi.DEFAULT_KP_OMEGA
    assert params['ki_omega'] == pi.DEFAULT_KI_OMEGA
    assert params['max_correction_v'] == pi.DEFAULT_MAX_CORRECTION_V
    assert params['max_correction_omega'] == pi.DEFAULT_MAX_CORRECTION_OMEGA
    assert params['max_integral_v'] == pi.DEFAULT_MAX_INTEGRAL_V
    assert params['max_integral_omega'] == pi.DEFAULT_MAX_INTEGRAL_OMEGA


def test_integral_removes_the_offset_of_a_weak_motor():
    # A motor reaching only 80 % of its set-point: P alone leaves an offset, PI removes it.
    p_only = VelocityPIController(kp_v=pi.DEFAULT_KP_V, ki_v=0.0)
    _, y_p = simulate_velocity_step(0.5, 0.06, duration=40.0, gain=0.8, controller=p_only)
    _, y_pi = simulate_velocity_step(0.5, 0.06, duration=40.0, gain=0.8)
    assert 0.5 - y_p[-1] > 0.05
    assert abs(0.5 - y_pi[-1]) < 0.01      # inside the 2 % band; P alone is 7x outside


def test_anti_windup_release_after_saturation_does_not_overshoot_badly():
    # The wheels are blocked for 1 s (robot against an edge) with a large v error, then freed.
    def blocked_then_released(controller):
        motor, dt, target, speeds = FirstOrderMotor(0.06), 0.02, 0.8, []
        for k in range(150):
            command, _ = controller.update(target, 0.0, motor.speed, 0.0, dt)
            motor.gain = 0.0 if k < 50 else 1.0
            speeds.append(motor.step(command, dt))
        return (max(speeds) - target) / target * 100.0

    with_anti_windup = blocked_then_released(VelocityPIController(ki_v=2.0))
    naive = VelocityPIController(ki_v=2.0, max_integral_v=1e9, max_correction_v=1e9)
    naive.max_linear_speed = 1e9          # nothing saturates, so nothing stops the windup
    without = blocked_then_released(naive)
    assert with_anti_windup < 2.0
    assert without > 10.0


def test_controlled_twist_is_clamped_to_the_robots_limits():
    controller = VelocityPIController(max_linear_speed=1.0, max_angular_speed=4.0)
    v_c, omega_c = controller.update(5.0, -20.0, 0.9, -3.9, 0.02)
    assert v_c == pytest.approx(1.0)
    assert omega_c == pytest.approx(-4.0)


def test_eqs_8_9_add_the_correction_to_the_actual_speed():
    controller = VelocityPIController(kp_v=2.0, ki_v=0.0, kp_omega=3.0, ki_omega=0.0)
    v_c, omega_c = controller.update(0.5, 1.0, 0.3, 0.2, 0.02)
    assert v_c == pytest.approx(0.3 + 2.0 * 0.2)
    assert omega_c == pytest.approx(0.2 + 3.0 * 0.8)


@pytest.mark.parametrize('dt', [0.0, -0.01, math.nan, math.inf])
def test_bad_dt_does_not_integrate_and_keeps_the_integral_so_far(dt):
    controller = PIController(kp=2.0, ki=5.0)
    controller.compute_command(1.0, 0.1)                 # integral term 0.5
    assert controller.compute_command(0.25, dt) == pytest.approx(0.5 + 0.5)   # P + I, no jump
    assert controller.integral_term == pytest.approx(0.5)


def test_non_finite_error_gives_no_correction():
    controller = PIController(kp=2.0, ki=5.0)
    assert controller.compute_command(math.nan, 0.02) == 0.0
    assert controller.integral_term == 0.0


def test_non_finite_measurement_stops_and_resets():
    controller = VelocityPIController()
    controller.update(0.5, 0.0, 0.0, 0.0, 0.02)
    assert controller.update(0.5, 0.0, math.nan, 0.0, 0.02) == (0.0, 0.0)
    assert controller.v_loop.integral_term == 0.0


def test_output_and_integral_clamps_and_reset():
    controller = PIController(kp=1.0, ki=10.0, output_min=-1.0, output_max=1.0,
                              integral_min=-0.3, integral_max=0.3)
    for _ in range(100):
        controller.compute_command(0.5, 0.1)
    assert controller.integral_term == pytest.approx(0.3)
    assert controller.compute_command(5.0, 0.1) == 1.0
    controller.reset()
    assert controller.compute_command(0.2, 0.0) == pytest.approx(0.2)


def test_bad_gains_are_rejected():
    with pytest.raises(ValueError, match='kp'):
        PIController(kp=-1.0, ki=0.0)
    with pytest.raises(ValueError, match='output_min'):
        PIController(kp=1.0, ki=0.0, output_min=1.0, output_max=-1.0)


def test_step_metrics_of_a_known_first_order_response():
    # y = 1 - exp(-t / T): rise 10-90 % = T ln 9, 2 % settling = T ln 50, no overshoot.
    t = np.linspace(0.0, 2.0, 20001)
    metrics = step_metrics(t, 1.0 - np.exp(-t / 0.1), 1.0)
    assert metrics.rise_time == pytest.approx(0.1 * math.log(9.0), abs=1e-4)
    assert metrics.settling_time == pytest.approx(0.1 * math.log(50.0), abs=1e-4)
    assert metrics.overshoot_percent == 0.0


def test_step_metrics_of_an_overshooting_response_and_a_step_down():
    t = np.linspace(0.0, 5.0, 50001)
    zeta, wn = 0.5, 10.0      # overshoot exp(-pi zeta / sqrt(1 - zeta**2)) = 16.3 %
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                      * np.sin(wd * t))
    assert step_metrics(t, y, 1.0).overshoot_percent == pytest.approx(16.3, abs=0.05)
    down = step_metrics(t, 2.0 - 2.0 * y, 0.0, initial=2.0)
    assert down.overshoot_percent == pytest.approx(16.3, abs=0.05)
    assert step_metrics(t, 0.5 * y, 1.0).settling_time == math.inf


@pytest.mark.parametrize('v, omega', [(-5.0, 0.0), (1e9, 0.0), (0.0, -1e9), (1.51, 0.0),
                                      (0.0, 6.1), (math.nan, 0.0), (0.0, math.inf)])
def test_odometry_beyond_the_physical_limits_is_implausible(v, omega):
    assert pi.implausible_twist(v, omega, 1.0, 4.0, 1.5) is not None


@pytest.mark.parametrize('v, omega', [(0.0, 0.0), (1.04, -4.0), (-1.5, 6.0)])
def test_odometry_within_the_limits_is_plausible(v, omega):
    assert pi.implausible_twist(v, omega, 1.0, 4.0, 1.5) is None


def test_a_retuned_controller_carries_the_integral_on():
    old = VelocityPIController(ki_v=1.0)
    for _ in range(10):
        old.update(0.5, 0.0, 0.4, 0.0, 0.02)
    new = VelocityPIController(kp_v=0.5, ki_v=1.0)
    new.carry_integrals_from(old)
    assert old.v_loop.integral_term > 0.0
    assert new.v_loop.integral_term == pytest.approx(old.v_loop.integral_term)


def test_the_reference_model_takes_the_overshoot_out_of_the_integral():
    # Eq. 5's integral of e on a motor that the P term alone already brings to the set-point
    # must give its error integral back: overshoot. Integrating the reference model's error
    # instead leaves the P response alone (and still removes a weak motor's offset, above).
    plain = VelocityPIController(ki_v=0.5, reference_time_constant=0.0)
    t, y = simulate_velocity_step(0.5, 0.06, duration=3.0, controller=plain)
    assert step_metrics(t, y, 0.5).overshoot_percent > 1.0
    two_dof = VelocityPIController(ki_v=0.5)
    t, y = simulate_velocity_step(0.5, 0.06, duration=3.0, controller=two_dof)
    metrics = step_metrics(t, y, 0.5)
    assert metrics.overshoot_percent == 0.0 and metrics.settling_time <= PAPER_SETTLING
    with pytest.raises(ValueError, match='reference_time_constant'):
        VelocityPIController(reference_time_constant=-1.0)


def test_response_watch_faults_when_the_measurement_does_not_follow():
    """The measurement stuck at zero under a 0.6 m/s command: a fault after RESPONSE_TIME that
    stays while motion is asked for, and clears once rest is asked for and measured."""
    from follower_core.pi_controller import RESPONSE_TIME, ResponseWatch
    watch = ResponseWatch()
    steps = int(round(RESPONSE_TIME / 0.02))
    for _ in range(steps - 1):
        assert watch.update((0.6, 0.0), (0.0, 0.0), (0.4, 0.0), 0.02) is None
    assert 'do not respond' in watch.update((0.6, 0.0), (0.0, 0.0), (0.4, 0.0), 0.02)
    assert watch.update((0.0, 0.0), (0.0, 0.0), (0.4, 0.0), 0.02) is not None
    assert watch.update((0.0, 0.0), (0.9, 0.0), (0.0, 0.0), 0.02) is not None  # not resting
    assert watch.update((0.0, 0.0), (0.0, 0.0), (0.2, 0.0), 0.02) is not None  # slow, not rest
    assert watch.update((0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 0.02) is None
    # A measurement that follows within RESPONSE_TIME never faults (a step settles in 0.45 s).
    for k in range(200):
        measured = 0.4 * (1.0 - math.exp(-k * 0.02 / 0.1))
        assert watch.update((0.4 + 1.5 * (0.4 - measured), 0.0), (measured, 0.0),
                            (0.4, 0.0), 0.02) is None


def test_watched_update_holds_the_wheels_of_a_frozen_measurement_until_rest():
    """The node's and the closed loop's step: odometry frozen at 0 while 0.4 m/s is asked for
    gave commands up to full speed; under the watch the command is None (stopped, integrators
    reset) from RESPONSE_TIME on, until rest is asked for and measured; then control resumes."""
    from follower_core.pi_controller import RESPONSE_TIME, ResponseWatch, watched_update
    controller, watch = VelocityPIController(), ResponseWatch()
    commands = [watched_update(controller, watch, (0.4, 0.0), (0.0, 0.0), 0.02)
                for _ in range(int(round(3 * RESPONSE_TIME / 0.02)))]
    driven = [c for c in commands if c is not None]
    assert len(driven) == int(round(RESPONSE_TIME / 0.02)) - 1
    assert commands[len(driven):] == [None] * (len(commands) - len(driven))
    assert max(v for v, _ in driven) < 0.8                   # never full speed
    assert watched_update(controller, watch, (0.0, 0.0), (0.0, 0.0), 0.02) == (0.0, 0.0)
    v_c, _ = watched_update(controller, watch, (0.4, 0.0), (0.4, 0.0), 0.02)
    assert v_c == pytest.approx(0.4, abs=0.05)               # the integrators were reset
