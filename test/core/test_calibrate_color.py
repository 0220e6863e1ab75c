"""The calibrate_color command on committed real footage and photos (through its command line)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from follower_core.detection import BallDetector, DetectorParams
from follower_core.params_file import node_key, node_parameters

DATA = Path(__file__).resolve().parents[1] / 'data'
CLIP = DATA / 'real_video' / 'yellow_ball_rolling.mp4'
CONFIG = Path(__file__).resolve().parents[2] / 'follower_perception' / 'config'


def calibrate_color(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'follower_perception.calibrate_color', *args],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope='module')
def clip_run(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path]:
    out = tmp_path_factory.mktemp('cal') / 'yellow.yaml'
    # The ball once, in frame 10 (426x240 copy: centre (383, 119), radius 23 px).
    done = calibrate_color(str(CLIP), '--frame', '10', '--circle', '383', '119', '23',
                           '--visible', '0-22,31-50', '--hidden', '23-29', '--output', str(out))
    return done, out


def test_clip_calibration_writes_a_loadable_parameter_file(clip_run) -> None:
    done, out = clip_run
    assert done.returncode == 0, done.stderr
    document = yaml.safe_load(out.read_text())
    # Keyed like the package's file: it applies under any namespace.
    assert list(document) == [node_key('ball_detector')]
    values = node_parameters(document, 'ball_detector', '/robot1')
    params = DetectorParams.from_dict({k: v for k, v in values.items()
                                       if k in DetectorParams().to_dict()})
    # Same layout as the package's own file: every key of it but the node-only ones.
    shipped = yaml.safe_load((CONFIG / 'ball_detector.yaml').read_text())
    shipped = node_parameters(shipped, 'ball_detector')
    node_only = set(shipped) - set(values)
    assert node_only == {'process_period', 'track'}
    assert set(values) <= set(shipped)
    assert 15 <= params.h_min <= 24 <= params.h_max <= 32   # the yellow ball's hue, ~22
    # The colourfulness gate from the ball's own colour: a saturated yellow (CIELAB chroma
    # ~71) gives 0.6 x 0.7 (tolerance) x 71 ~ 30; greyish clutter is well below it.
    assert 20.0 <= params.min_chroma <= 40.0
    assert (params.frame_width, params.frame_height) == (320, 180)  # 16:9 footage kept 16:9
    preview = cv2.imread(str(out.with_suffix('.png')))
    assert preview is not None and preview.shape == (180, 640, 3)


def test_clip_calibration_finds_the_ball_where_visible_and_reports_brightness(clip_run) -> None:
    done, _ = clip_run
    lines = {line.split(':')[0].strip(): line for line in done.stdout.splitlines()}
    for label in ('brightness -30 %', 'as recorded', 'brightness +30 %'):
        assert label in lines, done.stdout
    recorded = lines['as recorded']
    found, visible = (int(v) for v in recorded.split('found in ')[1].split(' ')[0].split('/'))
    assert visible == 43 and found >= 34  # at least 80 % of the frames with the ball in view


def test_labels_csv_calibration_on_the_teal_photos(tmp_path) -> None:
    folder = tmp_path / 'teal'
    folder.mkdir()
    for image in (DATA / 'real_stills' / 'raphacnas_LimelightAI').glob('*.jpg'):
        (folder / image.name).write_bytes(image.read_bytes())
    out = tmp_path / 'teal.yaml'
    done = calibrate_color(str(folder), '--labels', str(DATA / 'real_stills' / 'labels.csv'),
                           '--output', str(out))
    assert done.returncode == 0, done.stderr
    values = node_parameters(yaml.safe_load(out.read_text()), 'ball_detector')
    assert 60 <= values['h_min'] <= 83 <= values['h_max'] <= 100


def test_bad_input_is_one_clear_line_and_exit_2(tmp_path) -> None:
    done = calibrate_color(str(tmp_path / 'nothing.mp4'), '--circle', '1', '2', '3')
    assert done.returncode == 2
    assert 'calibrate_color: error:' in done.stderr and 'Traceback' not in done.stderr
    done = calibrate_color(str(CLIP), '--circle', '5000', '5000', '10',
                           '--output', str(tmp_path / 'x.yaml'))
    assert done.returncode == 2 and 'outside' in done.stderr


def test_written_limits_detect_the_ball_in_the_calibration_frame(clip_run) -> None:
    _, out = clip_run
    values = node_parameters(yaml.safe_load(out.read_text()), 'ball_detector')
    capture = cv2.VideoCapture(str(CLIP))
    capture.set(cv2.CAP_PROP_POS_FRAMES, 10)
    ok, frame = capture.read()
    capture.release()
    assert ok
    ball = BallDetector(DetectorParams.from_dict(
        {k: v for k, v in values.items() if k in DetectorParams().to_dict()})).detect(frame)
    assert ball is not None
    scale = 320 / 426
    assert np.hypot(ball.x - 383 * scale, ball.y - 119 * scale) < 4
