"""The camera node's exposure / white-balance / pixel-format parameters (no device needed)."""
from __future__ import annotations

from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from conftest import REAL_VIDEO, RosHarness, package_config


def test_camera_controls_are_validated_and_refused_where_they_cannot_act(ros: RosHarness) -> None:
    frames = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    ros.start('follower_drivers', 'camera',
              param_files=(package_config('follower_drivers', 'camera.yaml'),),
              params={'backend': 'video', 'video_path': str(REAL_VIDEO)})
    ros.wait_for_publishers('/camera/image_raw')
    ros.wait_for_messages(frames, 2, timeout=20.0)
    # A video file has no exposure: a set that changes nothing is refused, with the reason.
    refused = ros.set_parameters('/camera', {'auto_exposure': True, 'exposure': 120.0,
                                             'wb_temperature': 5000})
    assert not any(r.successful for r in refused)
    assert all('only on a v4l2 device' in r.reason for r in refused), [r.reason for r in refused]
    rejected = ros.set_parameters('/camera', {'wb_temperature': 500})
    assert not rejected[0].successful
    bad_format = ros.set_parameters('/camera', {'pixel_format': 'H264'})
    assert not bad_format[0].successful and 'pixel_format' in bad_format[0].reason
    count = len(frames)
    ros.wait_for_messages(frames, count + 2, timeout=20.0)  # still streaming
