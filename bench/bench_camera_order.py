"""Which frames the camera's ball ordering changes: each run rendered both ways, compared.

    python bench/bench_camera_order.py [KEY ...]    # default: the shipped scenarios, seed 1

The camera paints a ball after every box not in front of its outline (follower_core.sim.world,
``_boxes_in_front``); before, it sorted the ball by its centre's distance among the boxes by
their nearest corner's, so a box behind the ball with a nearer corner hid it. This runs each
benchmark run (``benchmark --replay`` keys) through the ROS-free closed loop and renders every
frame also with the old order (same noise), counting the frames and pixels that differ: what
the fix changes in the benchmark's other figures. Saves bench/results/camera_order.json.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import follower_core.sim.camera as camera
from follower_core import evaluation_suite as suite
from follower_planner.benchmark import model_paths, parse_key

RESULTS = Path(__file__).resolve().parent / 'results'
DEFAULT = [f'mlp:{name}:1:0.5' for name in suite.SHIPPED_SCENARIOS] + \
    ['mlp:sudden_obstacle:3:0.5', 'mlp:env2:1:0.5:person']


def _old_key(distance: float, keys: Any, in_front: Any) -> float:
    """The order before the fix: the centre's distance, pushed behind the boxes in front."""
    key = distance
    for index in in_front:
        key = max(key, keys[index] + 1e-6)
    return key


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('keys', nargs='*', default=DEFAULT)
    parser.add_argument('--out', type=Path, default=RESULTS / 'camera_order.json')
    args = parser.parse_args(argv)
    new_key, render = camera._sphere_key, camera.Camera.render
    stats: dict[str, int] = {}

    def both(self: Any, pose: Any, walls: Any, boxes: Any, spheres: Any, rng: Any,
             sphere_behind: Any = ()) -> np.ndarray:
        state = rng.bit_generator.state
        frame = render(self, pose, walls, boxes, spheres, rng, sphere_behind)
        after = rng.bit_generator.state
        rng.bit_generator.state = state
        camera._sphere_key = _old_key
        try:
            old = render(self, pose, walls, boxes, spheres, rng, sphere_behind)
        finally:
            camera._sphere_key = new_key
            rng.bit_generator.state = after
        differ = int(np.any(frame != old, axis=2).sum())
        stats['frames'] += 1
        stats['frames_that_differ'] += int(differ > 0)
        stats['most_pixels_that_differ'] = max(stats['most_pixels_that_differ'], differ)
        return frame

    camera.Camera.render = both
    runs = []
    try:
        for key in args.keys:
            stats.update(frames=0, frames_that_differ=0, most_pixels_that_differ=0)
            result = suite.run_spec(parse_key(key, model_paths()))
            runs.append({'key': key, **stats, 'success': result['success']})
            print(runs[-1], flush=True)
    finally:
        camera.Camera.render = render
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({'command_line': ['python', 'bench/bench_camera_order.py']
                                    + list(argv or []), 'runs': runs}, indent=1),
                        encoding='utf-8')
    print(f'saved {args.out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
