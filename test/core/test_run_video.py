"""bench/bench_video.py: the video of a run (issue 11, item 3), top-down view beside the camera."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2

ROOT = Path(__file__).resolve().parents[2]


def test_the_video_shows_the_top_down_view_beside_the_camera_with_the_detectors_circle(tmp_path):
    out = tmp_path / 'run.mp4'
    done = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_video.py'),
                           '--scenario', 'env1', '--duration', '3', '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    facts = json.loads((tmp_path / 'run_video.json').read_text())
    assert facts['frames'] == facts['frames_read_back'] == 46      # 15 fps over 0..3 s
    assert facts['frames_green_circle'] > 30                       # the ball, far, in view
    video = cv2.VideoCapture(str(out))
    assert video.get(cv2.CAP_PROP_FPS) == 15.0
    for _ in range(10):               # past the tracker's confirmation frames
        ok, frame = video.read()
    video.release()
    assert ok and frame.shape[0] == 240 + 28 and frame.shape[1] > 320 + 240
    camera = frame[:240, -320:]
    green = (camera[..., 1] > 150) & (camera[..., 0] < 100) & (camera[..., 2] < 100)
    assert green.sum() > 50                                        # the detector's green circle
    assert facts['outcome']['collisions'] == 0


def test_a_missing_model_is_one_line_and_exit_1(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_video.py'),
                           '--model', str(tmp_path / 'none.json'), '--duration', '1',
                           '--out', str(tmp_path / 'run.mp4')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and done.stderr.count('\n') == 1, done.stderr
