"""What the tracker's start rules cost on the simulator's frames.

The ROS-free closed loop (``follower_core.closed_loop.run_episode``, demonstrator policy, seed
0, ``track=False``) drives each scenario with the bare detector on every frame; every frame it
renders also goes through a ``BallTracker`` with the default ``TrackerParams`` (as the node runs
it). Counted per scenario: frames where the detector alone reports a ball, frames where the
tracker does, and the frames the tracker withholds (with the detector's x, radius and score).
The tracker's output does not steer the robot here (the loop is the one of the benchmark).

Saves bench/results/tracker_sim.json. Usage: python bench/bench_tracker_sim.py
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))

import follower_core.closed_loop as closed_loop  # noqa: E402
from follower_core.detection import BallDetector  # noqa: E402
from follower_core.tracking import BallTracker, TrackerParams  # noqa: E402

SCENARIOS = ('env1', 'env2', 'env3', 'ball_behind_obstacle', 'sudden_obstacle')


class _Recording(BallDetector):
    """The loop's detector; every full-frame call is also fed to a tracker and recorded."""

    made: list['_Recording'] = []

    def __init__(self, params=None) -> None:
        super().__init__(params)
        self.tracker = BallTracker(BallDetector(self.params), TrackerParams())
        self.frames: list[tuple[object, bool]] = []
        _Recording.made.append(self)

    def detect(self, frame_bgr, roi=None, *, outline_fit=False):
        ball = super().detect(frame_bgr, roi, outline_fit=outline_fit)
        if roi is None:
            tracked = self.tracker.update(frame_bgr)
            self.frames.append((None if ball is None else
                                [round(ball.x, 1), round(ball.radius, 1), round(ball.score, 2)],
                                tracked is not None))
        return ball


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()
    closed_loop.BallDetector = _Recording  # the loop builds its detector by this name
    results = {'tracker_params': TrackerParams().to_dict(), 'scenarios': {}}
    for scenario in SCENARIOS:
        _Recording.made.clear()
        # track=False: the loop itself detects every whole frame (its default runs the node's
        # tracker, which asks the detector for regions and would hide the frames compared here)
        closed_loop.run_episode(scenario, closed_loop.demonstrator_policy(), seed=0,
                                track=False)
        frames = _Recording.made[0].frames
        withheld = [[i, ball] for i, (ball, tracked) in enumerate(frames)
                    if ball is not None and not tracked]
        entry = {'frames': len(frames),
                 'detector_reports': sum(ball is not None for ball, _ in frames),
                 'tracker_reports': sum(tracked for _, tracked in frames),
                 'tracker_reports_without_detector': sum(ball is None and tracked
                                                         for ball, tracked in frames),
                 'withheld_frames': withheld}
        results['scenarios'][scenario] = entry
        print(f'{scenario}: {entry["frames"]} frames, detector {entry["detector_reports"]}, '
              f'tracker {entry["tracker_reports"]}, withheld {[i for i, _ in withheld]}',
              flush=True)
    out = ROOT / 'bench' / 'results' / 'tracker_sim.json'
    out.write_text(json.dumps(results, indent=1) + '\n')
    print(f'saved {out}')


if __name__ == '__main__':
    main()
