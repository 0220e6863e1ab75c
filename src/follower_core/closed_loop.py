"""A ROS-free closed loop that mirrors the node graph: world, sensors, planner, PI, motors.

The paper's robot (sections 3 and 5.6) runs a camera with the ball detector (section 3.2), two
ultrasonic sensors (section 5.1), the planner networks every time step of 0.5 s (section 3.3,
Fig. 8), the PI velocity controller (section 3.4, eqs. 5-9) on wheel-encoder odometry
(eqs. 15-21) and the wheel-speed conversion of eq. 14. The ROS graph of this project runs the
same pieces as nodes; this module runs them in one loop with the graph's rates, so that the
dataset generator and the tests can drive hundreds of episodes quickly and the results carry
over to the full graph:

* ``World`` physics at 100 Hz (sim_world's ``physics_rate``);
* camera frames at 15 fps through :class:`~follower_core.detection.BallDetector`
  (camera ``frame_rate``), each result fed to :class:`~follower_core.planner_inputs.PlannerInputs`
  as x_angle (only when seen) and the close flag (every frame), as the planner node does;
* both sonars at 10 Hz (ultrasonic ``rate``), REP 117 readings fed to PlannerInputs;
* encoders at 50 Hz into :class:`~follower_core.odometry.EncoderOdometry` (motor_driver
  ``encoder_rate``; the odometry node publishes one /odom per encoder message, its twist over
  one interval: ``velocity_rolling_window_size`` 1);
* the policy every ``time_step`` s (planner ``time_step``, first call one period after the
  start, as a ROS timer fires) inside the planner node's own
  :class:`~follower_core.planning.PlanningLoop`: lost-ball search and safety layer after it,
  stale inputs a zero twist, and the same re-check on every sonar reading, close flag and
  20 ms watchdog tick;
* :class:`~follower_core.pi_controller.VelocityPIController` at 50 Hz on the odometry twist,
  under the node's :class:`~follower_core.pi_controller.ResponseWatch` (wheels that do not
  respond are held stopped; :func:`~follower_core.pi_controller.watched_update`), eq. 14 and
  :func:`~follower_core.kinematics.limit_wheel_speeds` -> ``World.set_wheel_command``.

Within one 10 ms tick the order is: sensors sample the world at time t, the planner and the
controller run, then the world advances to t + 10 ms. The graph adds a few milliseconds of
transport latency on top, well below one tick. No clock is read; everything is driven by the
tick counter.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from follower_core.ball_detector_params import NODE_TABLE as DETECTOR_NODE_TABLE
from follower_core.camera_params import CAMERA_TABLE
from follower_core.detection import BallDetector, DetectorParams
from follower_core.hardware_params import MOTOR_TABLE, ULTRASONIC_TABLE
from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds
from follower_core.odometry import EncoderOdometry
from follower_core.parameters import defaults
from follower_core.pi_controller import (PI_TABLE, ResponseWatch, VelocityPIController,
                                         watched_update)
from follower_core.planner_config import GUARDED, TIME_STEP, WATCHDOG_PERIOD, LoopSettings
from follower_core.planner_inputs import PlannerInputs
from follower_core.planning import PlanningLoop
from follower_core.robot import RobotParams
from follower_core.search import PHASES
from follower_core.sim import Scenario, World, load_scenario
from follower_core.sim.evaluation import REACH_DISTANCE
from follower_core.sim.node_parameters import SIM_WORLD_TABLE
from follower_core.tracking import BallTracker, TrackerParams

# A policy maps the planner's feature row [left cm, right cm, x_angle px, close] to the
# desired (v m/s, omega rad/s); a labeler has the same signature (it is never executed).
Policy = Callable[[np.ndarray], tuple[float, float]]
# Called at every camera frame with (time s, the world, the rendered BGR frame, the detector's
# Ball or None, the (v, omega) command the loop holds): for videos and inspection.
FrameHook = Callable[[float, World, np.ndarray, Any, tuple[float, float]], None]

# The node graph's rates: each node's default, from its parameter table.
PHYSICS_RATE = defaults(SIM_WORLD_TABLE)['physics_rate']       # Hz, sim_world
CAMERA_RATE = defaults(CAMERA_TABLE)['frame_rate']            # Hz, camera
SONAR_RATE = defaults(ULTRASONIC_TABLE)['rate']               # Hz, ultrasonic
ENCODER_RATE = defaults(MOTOR_TABLE)['encoder_rate']          # Hz, motor_driver (odometry too)
CONTROL_RATE = defaults(PI_TABLE)['control_rate']             # Hz, pi_controller
NODE_TRACKS = defaults(DETECTOR_NODE_TABLE)['track']           # ball_detector: track frames

# Episode columns recorded once per planner step.
STEP_FIELDS = ('time', 'x', 'y', 'theta', 'ball_distance', 'collision', 'clearance',
               'ball_visible', 'ball_seen', 'stale', 'perturbed', 'speed', 'limited',
               'search_phase')


@dataclasses.dataclass(frozen=True)
class ExecutionNoise:
    """Noise on the executed command so that recovery states get visited (DAgger-style data).

    Each planner step adds N(0, v_std) and N(0, omega_std) to the policy's command; with
    probability ``perturbation_probability`` per step a perturbation segment of
    ``perturbation_steps`` (min, max) planner steps starts, in which a random command
    (v uniform in ``perturbation_v`` m/s, omega uniform in +-``perturbation_omega`` rad/s)
    replaces the policy's. The label (the demonstrator's answer to the observed features) is
    never noisy.
    """

    v_std: float = 0.0                         # m/s
    omega_std: float = 0.0                     # rad/s
    perturbation_probability: float = 0.0      # per planner step, 0..1
    perturbation_steps: tuple[int, int] = (1, 3)
    perturbation_v: tuple[float, float] = (0.0, 0.25)
    perturbation_omega: float = 1.5

    def __post_init__(self) -> None:
        if not (self.v_std >= 0 and self.omega_std >= 0
                and 0.0 <= self.perturbation_probability <= 1.0
                and 1 <= self.perturbation_steps[0] <= self.perturbation_steps[1]
                and self.perturbation_v[0] <= self.perturbation_v[1]
                and self.perturbation_omega >= 0):
            raise ValueError(f'invalid execution noise {self}')

    @property
    def active(self) -> bool:
        """True when this noise changes anything."""
        return self.v_std > 0 or self.omega_std > 0 or self.perturbation_probability > 0


NO_NOISE = ExecutionNoise()
DEMONSTRATION_NOISE = ExecutionNoise(v_std=0.03, omega_std=0.25, perturbation_probability=0.06)


@dataclasses.dataclass
class Episode:
    """One closed-loop run: per planner step features, commands, labels and ground truth."""

    scenario: str
    seed: int
    time_step: float
    features: np.ndarray       # (N, 4) the planner's inputs at each step (section 3.3)
    command: np.ndarray        # (N, 2) executed desired (v, omega), after noise/perturbation
    policy_output: np.ndarray  # (N, 2) what the policy asked for
    labels: np.ndarray         # (N, 2) labeler output for the features (nan without labeler)
    steps: dict[str, np.ndarray]   # STEP_FIELDS, each (N,)
    collision_count: int
    min_clearance: float
    final_distance: float
    final_speed: float
    path_length: float
    duration: float
    trace: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)  # 50 Hz truth
    max_blind_travel: float = 0.0  # m, longest true path travelled without a detection
    # s at which each obstacle of the scenario appeared (World.obstacle_appearances)
    obstacle_appearances: tuple[float | None, ...] = ()

    @property
    def rows(self) -> int:
        """Number of planner steps recorded."""
        return int(self.features.shape[0])


def model_policy(model: Any, rest_when_close: bool = True) -> Policy:
    """Wrap anything with ``predict(left_cm, right_cm, x_angle_px, close)`` as a Policy.

    With ``rest_when_close`` the section 3.2 rest rule follows the network, as in the planner
    node (follower_core.planners.rest_when_close).
    """
    from follower_core.planners import rest_when_close as rest_rule

    def policy(features: np.ndarray) -> tuple[float, float]:
        command = model.predict(*features)
        return rest_rule(features, command) if rest_when_close else command
    return policy


def lstm_policy(model: Any, rest_when_close: bool = True) -> Policy:
    """An LSTMPlannerModel as the planner node runs it: a fresh state, one step per call.

    Build one per episode (the state carries over between calls). With ``rest_when_close``
    the section 3.2 rest rule follows the network, as for :func:`model_policy`.
    """
    from follower_core.planners import rest_when_close as rest_rule
    from follower_core.recurrent import LSTMPlanner
    planner = LSTMPlanner(model)

    def policy(features: np.ndarray) -> tuple[float, float]:
        command = planner.step(features)
        return rest_rule(features, command) if rest_when_close else command
    return policy


def demonstrator_policy(params: Any = None) -> Policy:
    """The hand-written expert (section 5.2 stand-in) as a Policy / labeler."""
    from follower_core.demonstrator import demonstrate

    def policy(features: np.ndarray) -> tuple[float, float]:
        return demonstrate(*features, params=params)
    return policy


def _every(rate: float) -> int:
    ticks = PHYSICS_RATE / rate
    if abs(ticks - round(ticks)) > 1e-9 or ticks < 1:
        raise ValueError(f'rate {rate} Hz must divide the physics rate {PHYSICS_RATE} Hz')
    return int(round(ticks))


def run_episode(scenario: Scenario | str, policy: Policy, *, seed: int | None = None,
                labeler: Policy | None = None,
                execution_noise: ExecutionNoise = NO_NOISE,
                record: bool = True, robot: RobotParams | None = None,
                detector: DetectorParams | None = None, time_step: float = TIME_STEP,
                duration: float | None = None,
                sensor_timeout: float = PlannerInputs.sensor_timeout,
                trace: bool = False, guard: LoopSettings = GUARDED,
                on_frame: FrameHook | None = None, track: bool | None = None,
                planner_phase: float = 0.0) -> Episode:
    """Drive ``policy`` through ``scenario`` with the node graph's rates (module docstring).

    ``seed`` seeds the world (None: the scenario's) and, offset, the execution noise. The
    policy runs inside the planner node's :class:`~follower_core.planning.PlanningLoop` with
    ``guard`` (default: the node's defaults, safety layer and lost-ball search on; the robot's
    speed limits, ``time_step`` and ``sensor_timeout`` are taken from the arguments): stale
    inputs, a non-finite or failing policy are a stop (``Episode.steps['stale']``), execution
    noise goes in before the search and the safety layer, as a network's error would.
    ``UNGUARDED`` (follower_core.planner_config) is the loop of the demonstration recipe.
    ``record=False`` skips the per-step rows (evaluation only needs the summary); ``trace``
    keeps the 50 Hz true pose and twist for plots; ``on_frame`` (:data:`FrameHook`) sees every
    camera frame and its detection. ``track`` (None: the ball_detector node's default, on)
    runs the frames through the node's :class:`~follower_core.tracking.BallTracker`, as the
    node does; False detects every frame on its own. ``planner_phase`` (s, below
    ``time_step``) delays the planner's steps against the world and the camera, as a planner
    node's timer is offset by when it started.
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    robot = robot or RobotParams()
    world = World(scenario, robot=robot, seed=seed)
    seed = world.seed
    end_time = scenario.duration if duration is None else float(duration)
    if not (end_time > 0 and math.isfinite(end_time)):
        raise ValueError(f'episode duration must be a positive number of seconds, got '
                         f'{end_time!r}')
    planner_every = int(round(time_step * PHYSICS_RATE))
    if planner_every < 1 or abs(planner_every / PHYSICS_RATE - time_step) > 1e-9:
        raise ValueError(f'time_step must be a positive multiple of {1 / PHYSICS_RATE} s, '
                         f'got {time_step!r}')
    phase_ticks = int(round(planner_phase * PHYSICS_RATE))
    if not 0 <= phase_ticks < planner_every:
        raise ValueError(f'planner_phase must be in [0, time_step), got {planner_phase!r}')
    sonar_every, encoder_every, control_every = (_every(SONAR_RATE), _every(ENCODER_RATE),
                                                 _every(CONTROL_RATE))
    watchdog_every = _every(1.0 / WATCHDOG_PERIOD)
    dt_physics = 1.0 / PHYSICS_RATE
    camera_period = 1.0 / CAMERA_RATE

    ball_detector = BallDetector(detector or DetectorParams())
    if NODE_TRACKS if track is None else track:
        find_ball = BallTracker(ball_detector, TrackerParams()).update
    else:
        find_ball = ball_detector.detect
    settings = dataclasses.replace(
        guard, time_step=float(time_step), sensor_timeout=float(sensor_timeout),
        safety=dataclasses.replace(guard.safety, max_linear_speed=robot.max_linear_speed,
                                   max_angular_speed=robot.max_angular_speed))
    odometry = EncoderOdometry(robot.wheel_radius, robot.wheel_separation,
                               robot.ticks_per_revolution, robot.encoder_counter_bits)
    controller = VelocityPIController(max_linear_speed=robot.max_linear_speed,
                                      max_angular_speed=robot.max_angular_speed)
    response = ResponseWatch()                  # pi_controller's: unresponsive wheels stop
    kinematics = DiffDriveKinematics(robot.wheel_radius, robot.wheel_separation)
    rng = np.random.default_rng([int(seed), 0x5EED])
    # The limits each Range message carries (the ultrasonic node reports the scenario's).
    sonar_limits = (scenario.sonar.min_range, scenario.sonar.max_range)

    executed = {'wanted': (0.0, 0.0), 'perturbed': False, 'left': 0,
                'command': (0.0, 0.0)}

    def noisy_policy(features: np.ndarray) -> tuple[float, float]:
        """The policy's answer with execution noise (what a learner's error would do)."""
        wanted = tuple(float(value) for value in policy(features))
        executed['wanted'], executed['perturbed'] = wanted, False
        if not all(math.isfinite(value) for value in wanted):
            return wanted
        command = _apply_noise(wanted, execution_noise, rng)
        if execution_noise.perturbation_probability > 0:
            if executed['left'] == 0 and \
                    rng.random() < execution_noise.perturbation_probability:
                low, high = execution_noise.perturbation_steps
                executed['left'] = int(rng.integers(low, high + 1))
                executed['command'] = (
                    float(rng.uniform(*execution_noise.perturbation_v)),
                    float(rng.uniform(-1.0, 1.0) * execution_noise.perturbation_omega))
            if executed['left'] > 0:
                command, executed['perturbed'] = executed['command'], True
                executed['left'] -= 1
        return command

    loop = PlanningLoop(noisy_policy, settings, sonar=scenario.sonar)
    inputs = loop.inputs
    rows: dict[str, list] = {name: [] for name in STEP_FIELDS}
    features_rows, command_rows, policy_rows, label_rows = [], [], [], []
    trace_rows: list[tuple[float, ...]] = []
    desired = (0.0, 0.0)
    ball_seen_since_step = False
    next_frame = 0.0
    last_encoder_time: float | None = None
    path_length = 0.0
    blind_travel = max_blind_travel = 0.0
    last_xy = world.robot_pose[:2]
    n_ticks = int(math.floor(end_time * PHYSICS_RATE + 1e-9))

    for tick in range(n_ticks + 1):
        now = tick * dt_physics
        event = tick % watchdog_every == 0
        # -- sensors sample the world at `now` ------------------------------------------------
        if now >= next_frame - 1e-9:
            next_frame += camera_period
            frame = world.render_camera()
            ball = find_ball(frame)
            if on_frame is not None:
                on_frame(now, world, frame, ball, desired)
            if ball is not None and inputs.update_ball(ball.x, now):
                ball_seen_since_step = True
                blind_travel = 0.0
            inputs.update_close(ball is not None and ball.close, now)
            event = True
        if tick % sonar_every == 0:
            for side, value in zip(('left', 'right'), world.sonar_ranges()):
                loop.on_range(side, value, now, *sonar_limits)
            event = True
        if tick % encoder_every == 0:
            left_ticks, right_ticks = world.encoder_ticks()
            dt_enc = math.nan if last_encoder_time is None else now - last_encoder_time
            odometry.update(left_ticks, right_ticks, dt_enc)
            last_encoder_time = now
            if trace:
                truth = world.ground_truth()
                trace_rows.append((now, *truth.robot_pose, *truth.robot_twist,
                                   odometry.state.v, odometry.state.omega))
        if tick == n_ticks:
            break
        # -- planner every time_step (a ROS timer first fires one period after start) -------
        if tick > phase_ticks and (tick - phase_ticks) % planner_every == 0:
            decision = loop.plan(now)
            desired = decision.command
            stale = decision.stop_cause is not None
            wanted = executed['wanted'] if decision.features is not None else (0.0, 0.0)
            if record:
                truth = world.ground_truth()
                features = decision.features
                features_rows.append(features if features is not None else np.full(4, np.nan))
                policy_rows.append(wanted)
                command_rows.append(desired)
                label_rows.append(tuple(labeler(features)) if labeler is not None
                                  and features is not None else (math.nan, math.nan))
                for name, value in (
                        ('time', now), ('x', truth.robot_pose[0]), ('y', truth.robot_pose[1]),
                        ('theta', truth.robot_pose[2]), ('ball_distance', truth.ball_distance),
                        ('collision', truth.collision), ('clearance', truth.clearance),
                        ('ball_visible', truth.ball_visible), ('ball_seen', ball_seen_since_step),
                        ('stale', stale), ('perturbed', executed['perturbed'] and not stale),
                        ('speed', truth.robot_twist[0]),
                        ('limited', bool(decision.limited)),
                        ('search_phase', PHASES.index(decision.phase))):
                    rows[name].append(float(value))
            ball_seen_since_step = False
        elif event:
            decision = loop.recheck(now)      # the watchdog and the zones between steps
            if decision is not None:
                desired = decision.command
        # -- PI controller at 50 Hz on the odometry twist, eq. 14 -> motors -----------------
        if tick % control_every == 0:
            state = odometry.state
            command = watched_update(controller, response, desired, (state.v, state.omega),
                                     control_every * dt_physics)              # eqs. 5-9
            v_c, omega_c = command if command is not None else (0.0, 0.0)     # held stopped
            left, right = kinematics.wheel_speeds(v_c, omega_c)               # eq. 14
            wheels = limit_wheel_speeds(left, right, robot.max_wheel_speed)
            world.set_wheel_command(*wheels)
            odometry.set_wheel_command(*wheels)     # the odometry node's wheel/command
        world.step(dt_physics)
        xy = world.robot_pose[:2]
        step_length = math.hypot(xy[0] - last_xy[0], xy[1] - last_xy[1])
        path_length += step_length
        blind_travel += step_length
        max_blind_travel = max(max_blind_travel, blind_travel)
        last_xy = xy

    truth = world.ground_truth()

    def stack(values: list, width: int) -> np.ndarray:
        return np.asarray(values, dtype=np.float64).reshape(-1, width)

    return Episode(
        scenario=scenario.name, seed=int(seed), time_step=float(time_step),
        features=stack(features_rows, 4), command=stack(command_rows, 2),
        policy_output=stack(policy_rows, 2), labels=stack(label_rows, 2),
        steps={name: np.asarray(values, dtype=np.float64) for name, values in rows.items()},
        collision_count=int(truth.collision_count), min_clearance=float(truth.min_clearance),
        final_distance=float(truth.ball_distance), final_speed=float(truth.robot_twist[0]),
        path_length=float(path_length), duration=float(world.time),
        trace={} if not trace else dict(zip(
            ('time', 'x', 'y', 'theta', 'v', 'omega', 'odom_v', 'odom_omega'),
            np.asarray(trace_rows, dtype=np.float64).T)),
        max_blind_travel=float(max_blind_travel),
        obstacle_appearances=world.obstacle_appearances)


def _apply_noise(command: tuple[float, float], noise: ExecutionNoise,
                 rng: np.random.Generator) -> tuple[float, float]:
    """Gaussian execution noise; a stop command (the close flag) stays mostly a stop."""
    if noise.v_std == 0 and noise.omega_std == 0:
        return command
    return (command[0] + float(rng.normal(0.0, noise.v_std)),
            command[1] + float(rng.normal(0.0, noise.omega_std)))


def evaluate(episode: Episode, *, rest_distance: float = REACH_DISTANCE, rest_steps: int = 3,
             rest_speed: float = 0.03) -> dict[str, Any]:
    """Summary of an episode: did the robot follow the ball, rest at it, touch nothing?

    ``at_rest`` (the section 5.6 success: the robot stops at the red circle) needs the final
    robot-ball distance below ``rest_distance`` m, the close flag on in each of the last
    ``rest_steps`` planner steps and the final true speed below ``rest_speed`` m/s.
    ``seen_fraction`` is the fraction of planner steps in which the detector saw the ball at
    least once since the previous step. Needs an episode recorded with ``record=True``.
    """
    if episode.rows < rest_steps:
        raise ValueError(f'episode has {episode.rows} recorded steps; evaluate needs at least '
                         f'{rest_steps} (was it run with record=False or too short?)')
    close = np.nan_to_num(episode.features[-rest_steps:, 3], nan=0.0)
    at_rest = bool(episode.final_distance < rest_distance and np.all(close >= 0.5)
                   and abs(episode.final_speed) < rest_speed)
    return {
        'scenario': episode.scenario,
        'seed': episode.seed,
        'collisions': episode.collision_count,
        'min_clearance': episode.min_clearance,
        'final_distance': episode.final_distance,
        'final_speed': episode.final_speed,
        'at_rest': at_rest,
        'seen_fraction': float(np.mean(episode.steps['ball_seen'])),
        'path_length': episode.path_length,
        'stale_steps': int(np.sum(episode.steps['stale'])),
        'max_blind_travel': episode.max_blind_travel,
        'success': bool(at_rest and episode.collision_count == 0),
    }
