"""The shared robot description and the hand-written Image <-> numpy conversion."""
from pathlib import Path

import numpy as np
import pytest

from follower_core.imaging import array_to_image_fields, image_to_array
from follower_core.robot import RobotParams, load_robot_params

ROBOT_YAML = Path(__file__).resolve().parents[2] / 'follower_bringup' / 'config' / 'robot.yaml'


def test_workspace_robot_yaml_loads_as_the_library_defaults() -> None:
    assert load_robot_params(ROBOT_YAML) == RobotParams()


def test_unknown_robot_parameter_is_named(tmp_path: Path) -> None:
    path = tmp_path / 'robot.yaml'
    path.write_text('/**:\n  ros__parameters:\n    wheel_radious: 0.03\n')
    with pytest.raises(ValueError, match='wheel_radious'):
        load_robot_params(path)


@pytest.mark.parametrize('field,value', [('wheel_radius', 0.0), ('wheel_separation', -1.0),
                                         ('ticks_per_revolution', 0),
                                         ('max_wheel_speed', float('nan'))])
def test_invalid_robot_parameters_are_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        RobotParams(**{field: value})


def test_bgr_frame_round_trips_through_image_fields() -> None:
    frame = np.random.default_rng(1).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    fields = array_to_image_fields(frame)
    assert (fields['encoding'], fields['height'], fields['width'], fields['step']) == \
        ('bgr8', 240, 320, 960)
    back = image_to_array(fields['data'], 240, 320, 'bgr8', 960)
    np.testing.assert_array_equal(back, frame)


def test_rgb_and_padded_rows_are_converted_to_bgr() -> None:
    rgb = np.zeros((2, 3, 3), dtype=np.uint8)
    rgb[..., 0] = 255                                   # pure red in RGB
    padded = np.zeros((2, 12), dtype=np.uint8)          # step 12 > 3 px * 3 bytes
    padded[:, :9] = rgb.reshape(2, 9)
    bgr = image_to_array(padded.tobytes(), 2, 3, 'rgb8', 12)
    assert bgr.shape == (2, 3, 3)
    assert (bgr[..., 2] == 255).all() and (bgr[..., :2] == 0).all()


@pytest.mark.parametrize('kwargs,message', [
    ({'encoding': '16UC1'}, 'unsupported image encoding'),
    ({'step': 10}, 'step'),
    ({'height': 300}, 'expected'),
    ({'width': 0}, 'no pixels'),
])
def test_malformed_images_raise_clear_errors(kwargs: dict, message: str) -> None:
    args = {'height': 240, 'width': 320, 'encoding': 'bgr8', 'step': 960}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        image_to_array(bytes(240 * 960), **args)
