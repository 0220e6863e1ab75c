"""Speed of the simulated world (follower_core.sim) and example pictures of env1.

Prints and saves bench/results/sim.json: time per physics step, camera frame and sonar reading,
and the real-time factor of a 20 s env1 run with physics at 100 Hz, camera at 15 fps and sonars
at 10 Hz (a simple proportional "go to the ball" driver keeps the robot moving). Also writes
bench/results/sim_env1_camera.png (4 s into a run) and sim_env1_topdown.png (after the 20 s run),
and writes and reads back a short MJPG .avi in a temporary folder to prove that headless OpenCV
can record a run.

Run: cd /work/main && source scripts/env.sh && python bench/bench_sim.py
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))

from follower_core.sim import World, load_scenario  # noqa: E402

RESULTS = ROOT / 'bench' / 'results'


def timed(function, repeats: int) -> float:
    """Median wall time of one call in milliseconds."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return 1e3 * float(np.median(samples))


def chase(world: World, sonar: tuple[float, float] = (math.inf, math.inf)) -> None:
    """Turn towards the ball, away from close sonar echoes, and drive (a stand-in follower)."""
    x, y, theta = world.robot_pose
    bx, by, _ = world.ball_position()
    bearing = math.atan2(by - y, bx - x) - theta
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    distance = math.hypot(bx - x, by - y)
    v = 0.25 * max(0.0, min(1.0, (distance - 0.4) / 0.3))
    omega = 2.0 * bearing
    left, right = (r if math.isfinite(r) else (0.0 if r < 0 else 4.0) for r in sonar)
    omega += 6.0 * (max(0.0, 0.35 - right) - max(0.0, 0.35 - left))
    if min(left, right) < 0.25:
        v *= 0.5
    r, sep = world.robot.wheel_radius, world.robot.wheel_separation
    world.set_wheel_command((v - omega * sep / 2) / r, (v + omega * sep / 2) / r)


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()
    RESULTS.mkdir(parents=True, exist_ok=True)
    world = World(load_scenario('env1'))
    world.set_wheel_command(8.0, 8.5)
    step_ms = timed(lambda: world.step(0.01), 300)
    camera_ms = timed(world.render_camera, 200)
    sonar_ms = timed(world.sonar_ranges, 300)
    truth_ms = timed(world.ground_truth, 300)
    topdown_ms = timed(lambda: world.render_topdown(600), 30)

    # a 20 s run: physics 100 Hz, camera 15 fps, sonars 10 Hz
    world = World(load_scenario('env1'))
    video_path = Path(tempfile.mkdtemp(prefix='bench_sim_')) / 'sim_env1_topdown.avi'
    first = world.render_topdown(400)
    writer = cv2.VideoWriter(str(video_path), cv2.VideoWriter_fourcc(*'MJPG'), 10.0,
                             (first.shape[1], first.shape[0]))
    frames = sonars = 0
    physics_dt, duration = 0.01, 20.0
    start = time.perf_counter()
    for i in range(int(round(duration / physics_dt))):
        if i % 10 == 0:
            reading = world.sonar_ranges()
            sonars += 1
            chase(world, reading)
        if (i * 15) // 100 >= frames:          # 15 fps on a 100 Hz clock
            world.render_camera()
            frames += 1
        world.step(physics_dt)
    elapsed = time.perf_counter() - start
    truth = world.ground_truth()
    # video check (outside the timed loop): write a few frames and read them back
    for _ in range(5):
        writer.write(world.render_topdown(400))
    writer.release()
    capture = cv2.VideoCapture(str(video_path))
    video_frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    capture.release()
    video_bytes = video_path.stat().st_size
    shutil.rmtree(video_path.parent)

    # pictures of env1 mid-run, where the ball and the obstacles are in view
    picture = World(load_scenario('env1'))
    reading = (math.inf, math.inf)
    for i in range(200):
        if i % 5 == 0:
            reading = picture.sonar_ranges()
        chase(picture, reading)
        picture.step(0.02)
    camera = picture.render_camera()
    cv2.imwrite(str(RESULTS / 'sim_env1_camera.png'), camera)
    cv2.imwrite(str(RESULTS / 'sim_env1_topdown.png'), world.render_topdown(700))
    grey = cv2.medianBlur(cv2.cvtColor(camera, cv2.COLOR_BGR2GRAY), 5)
    circles = cv2.HoughCircles(grey, cv2.HOUGH_GRADIENT, dp=1, minDist=40, param1=100,
                               param2=20, minRadius=3, maxRadius=80)
    projection = picture.project_ball()

    results = {
        'machine': platform.processor() or platform.machine(),
        'step_10ms_ms': round(step_ms, 4),
        'camera_frame_ms': round(camera_ms, 4),
        'sonar_pair_ms': round(sonar_ms, 4),
        'ground_truth_ms': round(truth_ms, 4),
        'topdown_600_ms': round(topdown_ms, 3),
        'run': {'scenario': 'env1', 'sim_seconds': duration, 'physics_hz': 100,
                'camera_fps': 15, 'sonar_hz': 10, 'camera_frames': frames,
                'sonar_readings': sonars, 'wall_seconds': round(elapsed, 3),
                'real_time_factor': round(duration / elapsed, 2),
                'final_pose': [round(v, 3) for v in truth.robot_pose],
                'collisions': truth.collision_count,
                'min_clearance_m': round(truth.min_clearance, 3)},
        'video': {'codec': 'MJPG', 'container': 'avi', 'frames_written': 5,
                  'frames_read_back': video_frames, 'bytes': video_bytes},
        'hough_on_camera_png': None if circles is None else
        [round(float(v), 1) for v in circles[0][0]],
        'pinhole_ball_on_camera_png': [round(projection.x_px, 1), round(projection.y_px, 1),
                                       round(projection.r_px, 1)],
    }
    (RESULTS / 'sim.json').write_text(json.dumps(results, indent=2) + '\n')
    print(json.dumps(results, indent=2))


if __name__ == '__main__':
    main()
