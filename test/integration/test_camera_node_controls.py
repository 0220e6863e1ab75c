"""The camera node's exposure / white-balance / pixel-format parameters (no device needed)."""
from __future__ import annotations

from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from conftest import REAL_VIDEO, RosHarness, package_config


def test_camera_controls_are_described_validated_and_live(ros: RosHarness) -> None:
    frames = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    process = ros.start('follower_drivers', 'camera',
                        param_files=(package_config('follower_drivers', 'camera.yaml'),),
                        params={'backend': 'video', 'video_path': str(REAL_VIDEO)})
    ros.wait_for_publishers('/camera/image_raw')
    ros.wait_for_messages(frames, 2, timeout=20.0)
    accepted = ros.set_parameters('/camera', {'auto_exposure': True, 'exposure': 120.0,
                                              'wb_temperature': 5000})
    assert all(r.successful for r in accepted), [r.reason for r in accepted]
    # A video file has no exposure: the change is kept and said to act on v4l2 only.
    assert ros.spin_until(lambda: 'only act on a v4l2 device' in process.output(), 10.0)
    rejected = ros.set_parameters('/camera', {'wb_temperature': 500})
    assert not rejected[0].successful
    bad_format = ros.set_parameters('/camera', {'pixel_format': 'H264'})
    assert not bad_format[0].successful and 'pixel_format' in bad_format[0].reason
    count = len(frames)
    ros.wait_for_messages(frames, count + 2, timeout=20.0)  # still streaming
