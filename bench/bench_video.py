"""A video of a run: the top-down view beside the camera view with the detector's circle.

Issue 11, item 3's video. The shipped MLP planner drives the closed loop of
``follower_core.closed_loop`` (the node graph's rates and algorithms, safety layer and search on,
one process, deterministic) through a shipped scenario; at every camera frame (15 fps of
simulated time) the top-down view of the world (robot, sonar cones, ball, obstacles, the path so
far) is put beside the camera image annotated as the ball_detector node's ``ball/debug_image``
(red circle: close, green: far; section 3.2), with the time and the commanded v and omega
written under it. The MP4 plays at real time. Usage::

    python bench/bench_video.py [--scenario env2] [--seed 0] [--duration S] [--out PATH]

Writes bench/results/figures/run_<scenario>.mp4 and run_<scenario>_video.json (frames, how many
show the red and the green circle, the run's outcome). A few seconds of CPU per simulated
10 s.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from follower_core.closed_loop import CAMERA_RATE, evaluate, model_policy, run_episode
from follower_core.detection import DetectorParams, annotate
from follower_core.planner_model import PlannerModel
from follower_core.sim.topdown import render_topdown

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / 'bench' / 'results' / 'figures'
SHIPPED_MODEL = ROOT / 'follower_planner' / 'models' / 'default_planner.json'
PANEL_HEIGHT = 240      # px, the camera's frame height; the top-down view is scaled to it
CAPTION_HEIGHT = 28     # px under the two panels


class _Composer:
    """Collects one side-by-side video frame per camera frame."""

    def __init__(self, writer_path: Path, params: DetectorParams) -> None:
        self.path = writer_path
        self.params = params
        self.writer: cv2.VideoWriter | None = None
        self.frames = self.red = self.green = 0

    def __call__(self, now: float, world, frame: np.ndarray, ball,
                 command: tuple[float, float]) -> None:
        camera = annotate(frame, ball, self.params)
        camera = cv2.resize(camera, (round(camera.shape[1] * PANEL_HEIGHT / camera.shape[0]),
                                     PANEL_HEIGHT))
        top = render_topdown(world, 600)
        top = cv2.resize(top, (round(top.shape[1] * PANEL_HEIGHT / top.shape[0]), PANEL_HEIGHT),
                         interpolation=cv2.INTER_AREA)
        panels = np.hstack([top, camera])
        caption = np.full((CAPTION_HEIGHT, panels.shape[1], 3), 255, np.uint8)
        v, omega = command
        state = 'no ball' if ball is None else ('close (red)' if ball.close else 'far (green)')
        cv2.putText(caption, f't {now:5.2f} s   v {v:+.2f} m/s   omega {omega:+.2f} rad/s   '
                    f'{state}', (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1,
                    cv2.LINE_AA)
        image = np.vstack([panels, caption])
        if self.writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*'mp4v'),
                                          CAMERA_RATE, (image.shape[1], image.shape[0]))
            if not self.writer.isOpened():
                raise RuntimeError(f'cannot write an MP4 to {self.path} (OpenCV without a '
                                   'video encoder?)')
        self.writer.write(image)
        self.frames += 1
        if ball is not None:
            self.red += int(ball.close)
            self.green += int(not ball.close)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


def make_video(scenario: str, out: Path, *, seed: int | None = None,
               duration: float | None = None, model_path: Path = SHIPPED_MODEL) -> dict:
    """Run ``scenario`` with the shipped model and write the video; return its facts."""
    params = DetectorParams()
    composer = _Composer(out, params)
    model = PlannerModel.load(model_path)
    try:
        episode = run_episode(scenario, model_policy(model), seed=seed, duration=duration,
                              detector=params, on_frame=composer)
    finally:
        composer.close()
    outcome = evaluate(episode)
    check = cv2.VideoCapture(str(out))
    readable = int(check.get(cv2.CAP_PROP_FRAME_COUNT)) if check.isOpened() else 0
    check.release()
    return {'scenario': scenario, 'seed': episode.seed, 'duration_s': episode.duration,
            'video': str(out.relative_to(ROOT) if out.is_relative_to(ROOT) else out),
            'fps': CAMERA_RATE, 'frames': composer.frames, 'frames_read_back': readable,
            'frames_red_circle': composer.red, 'frames_green_circle': composer.green,
            'bytes': out.stat().st_size if out.is_file() else 0,
            'outcome': {key: outcome[key] for key in ('success', 'collisions', 'min_clearance',
                                                      'final_distance', 'path_length')},
            'model': str(model_path.relative_to(ROOT) if model_path.is_relative_to(ROOT)
                         else model_path)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='bench_video', description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default='env2', help='shipped name or YAML path')
    parser.add_argument('--seed', type=int, default=None, help="world seed (the scenario's)")
    parser.add_argument('--duration', type=float, default=None, metavar='S',
                        help="simulated seconds (the scenario's duration)")
    parser.add_argument('--model', type=Path, default=SHIPPED_MODEL)
    parser.add_argument('--out', type=Path, default=None,
                        help='MP4 path (bench/results/figures/run_<scenario>.mp4)')
    args = parser.parse_args(argv)
    name = Path(args.scenario).stem
    out = (args.out or FIGURES / f'run_{name}.mp4').resolve()
    try:
        facts = make_video(args.scenario, out, seed=args.seed, duration=args.duration,
                           model_path=args.model.resolve())
    except (OSError, ValueError, RuntimeError) as error:
        print(f'bench_video: {error}', file=sys.stderr)
        return 1
    facts_file = out.with_name(out.stem + '_video.json')
    facts_file.write_text(json.dumps(facts, indent=1) + '\n', encoding='utf-8')
    print(json.dumps(facts, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
