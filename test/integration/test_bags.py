"""Bags: a simulated run recorded with `sim --bag`, read back with rosbags and mcap, replayed.

The bag is written by the `record` node the launcher starts (raw subscriptions, rosbags writer,
MCAP storage); it is read back with two independent readers (rosbags and the mcap library) and
the messages are deserialized by rclpy. Then `play` publishes its camera frames into a fresh
ball_detector and the detections must be the recorded ones.
"""
from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from conftest import RosHarness, _next_domain, package_config
from geometry_msgs.msg import PointStamped
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from follower_bringup.record import message_class

DURATION = 6.0   # s of simulated time
TYPES = {
    '/camera/image_raw': 'sensor_msgs/msg/Image',
    '/ball/detection': 'geometry_msgs/msg/PointStamped',
    '/ball/close': 'std_msgs/msg/Bool', '/range/left': 'sensor_msgs/msg/Range',
    '/range/right': 'sensor_msgs/msg/Range', '/wheel/encoders': 'sensor_msgs/msg/JointState',
    '/odom': 'nav_msgs/msg/Odometry', '/cmd_vel': 'geometry_msgs/msg/Twist',
    '/cmd_vel_controlled': 'geometry_msgs/msg/Twist',
    '/wheel/command': 'sensor_msgs/msg/JointState', '/clock': 'rosgraph_msgs/msg/Clock',
    '/sim/ground_truth/odom': 'nav_msgs/msg/Odometry',
    '/sim/ground_truth/ball': 'geometry_msgs/msg/PointStamped',
    '/sim/collision': 'std_msgs/msg/Bool', '/sim/min_clearance': 'std_msgs/msg/Float64',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
# Rates in simulated time (README topic table); a recording may lose a few best-effort frames.
RATES = {'/camera/image_raw': 15.0, '/range/left': 10.0, '/range/right': 10.0,
         '/wheel/encoders': 50.0, '/cmd_vel': 2.0, '/sim/ground_truth/odom': 50.0}


def read_rosbags(bag: Path) -> list[tuple[str, int, bytes]]:
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        return [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]


@pytest.fixture(scope='module')
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A bag of a short env1 run, recorded through the sim launcher's --bag."""
    harness = RosHarness(_next_domain(), tmp_path_factory.mktemp('record'))
    bag = harness.tmp_path / 'env1_bag'
    try:
        sim = harness.start('follower_bringup', 'sim', args=(
            '--scenario', 'env1', '--duration', str(DURATION), '--no-video',
            '--output', str(harness.tmp_path / 'run'), '--bag', str(bag)))
        assert sim.wait(timeout=180.0) == 0, sim.output()
        assert 'every node exited cleanly' in sim.output(), sim.output()
        yield bag
    finally:
        harness.close()


def test_the_bag_is_a_rosbag2_mcap_directory_with_every_graph_topic(recorded: Path) -> None:
    metadata = yaml.safe_load((recorded / 'metadata.yaml').read_text(encoding='utf-8'))
    info = metadata['rosbag2_bagfile_information']
    assert info['version'] == 8 and info['storage_identifier'] == 'mcap', info   # Jazzy's
    assert [f['path'] for f in info['files']] == [p.name for p in recorded.glob('*.mcap')]
    listed = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {name: t['topic_metadata']['type'] for name, t in listed.items()} == TYPES
    assert all(t['topic_metadata']['serialization_format'] == 'cdr' for t in listed.values())
    offered = yaml.safe_load(listed['/camera/image_raw']['topic_metadata']
                             ['offered_qos_profiles'])
    assert offered[0]['reliability'] == 2, offered   # the camera publishes best effort

    messages = read_rosbags(recorded)
    counts = Counter(topic for topic, _, _ in messages)
    assert counts == {name: t['message_count'] for name, t in listed.items()}
    assert sum(counts.values()) == info['message_count']
    stamps = [stamp for _, stamp, _ in messages]
    assert stamps == sorted(stamps)
    start, length = info['starting_time']['nanoseconds_since_epoch'], \
        info['duration']['nanoseconds']
    assert stamps[0] == start and stamps[-1] == start + length
    # Simulated time: the run lasted DURATION s of it after sim_world's hold until the graph
    # was ready (the summary's start_time); the recorder joins after a second.
    summary = json.loads((recorded.parent / 'run' / 'summary.json').read_text())
    assert 0 < start and start + length <= (summary['start_time'] + DURATION) * 1e9 + 0.05e9
    assert length >= 0.4 * DURATION * 1e9, info
    for topic, rate in RATES.items():
        assert counts[topic] >= 0.5 * rate * length * 1e-9, (topic, counts[topic], length)


def test_messages_deserialize_and_their_bag_times_are_the_simulated_clock(
        recorded: Path) -> None:
    messages = read_rosbags(recorded)
    statuses = set()
    for topic, stamp, data in messages:
        message = deserialize_message(data, message_class(TYPES[topic]))
        if topic == '/diagnostics':
            statuses |= {status.name for status in message.status}
        if topic == '/clock':
            # The recorder's clock is /clock: a /clock sample is written at about its own time
            # (arrival time: the recorder's clock may lag a few steps on a busy machine).
            clock = message.clock.sec * 1_000_000_000 + message.clock.nanosec
            assert abs(stamp - clock) <= 0.5e9, (stamp, clock)
        if topic == '/camera/image_raw':
            assert (message.width, message.height, message.encoding) == (320, 240, 'bgr8')
            assert len(message.data) == 320 * 240 * 3
            header = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
            assert abs(stamp - header) <= 1.0e9, (stamp, header)   # arrival vs capture time
    # why the robot did what it did travels with what it sensed: the nodes' statuses
    assert {'planner', 'pi_controller'} <= statuses, statuses


def test_the_mcap_reader_sees_the_same_channels_schemas_and_messages(recorded: Path) -> None:
    from mcap.reader import make_reader
    (path,) = recorded.glob('*.mcap')
    with path.open('rb') as stream:
        reader = make_reader(stream)
        seen = [(channel.topic, schema.name, schema.encoding, channel.message_encoding,
                 message.log_time, bytes(message.data))
                for schema, channel, message in reader.iter_messages(log_time_order=True)]
    assert {topic: name for topic, name, *_ in seen} == TYPES
    assert {(encoding, message_encoding) for _, _, encoding, message_encoding, _, _ in seen} \
        == {('ros2msg', 'cdr')}
    ours = sorted((topic, stamp, data) for topic, stamp, data in read_rosbags(recorded))
    assert sorted((topic, stamp, data) for topic, _, _, _, stamp, data in seen) == ours


def test_playing_the_camera_into_the_ball_detector_gives_the_recorded_detections(
        recorded: Path, ros: RosHarness) -> None:
    recorded_detections = {}
    for topic, _, data in read_rosbags(recorded):
        if topic == '/ball/detection':
            d = deserialize_message(data, PointStamped)
            recorded_detections[(d.header.stamp.sec, d.header.stamp.nanosec)] = \
                (d.point.x, d.point.y, d.point.z)
    assert len(recorded_detections) >= 10, 'the recorded run saw too little of the ball'

    detections = ros.subscribe('/ball/detection', PointStamped, qos_profile_sensor_data)
    clocks = ros.subscribe('/clock', Clock, 10)
    ros.start('follower_perception', 'ball_detector', with_robot_yaml=True,
              param_files=(package_config('follower_perception', 'ball_detector.yaml'),),
              params={'use_sim_time': True})
    ros.wait_for_publishers('/ball/detection', timeout=30.0)
    # The detector is the only subscriber of the frames: play starts once it is matched.
    play = ros.start('follower_bringup', 'play', args=(
        str(recorded), '--topics', '/camera/image_raw', '--wait-for-subscribers'))
    # Spin while it plays: the probe's queues are short.
    assert ros.spin_until(lambda: play.returncode is not None, 120.0), play.output()
    assert play.returncode == 0, play.output()
    ros.spin_until(lambda: len(detections) >= len(recorded_detections), 5.0)
    ros.spin_for(0.5)

    replayed = {(d.header.stamp.sec, d.header.stamp.nanosec): (d.point.x, d.point.y, d.point.z)
                for d in detections}
    common = set(replayed) & set(recorded_detections)
    # The detector takes the newest frame: under load either run may skip a frame or two.
    assert len(common) >= 0.8 * len(recorded_detections), (len(common), len(recorded_detections))
    for stamp in common:
        # The tracker searches around the last ball first, so a frame skipped by either run
        # moves the fit a little: within 1 px it is the same ball.
        assert replayed[stamp] == pytest.approx(recorded_detections[stamp], abs=1.0), stamp

    # Played with its timing: frames in order (the detections carry their stamps), /clock
    # over the bag's time span.
    stamps = [d.header.stamp.sec * 10**9 + d.header.stamp.nanosec for d in detections]
    assert stamps == sorted(stamps)
    clock_ns = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    assert clock_ns == sorted(clock_ns)
    bag_stamps = [stamp for topic, stamp, _ in read_rosbags(recorded)
                  if topic == '/camera/image_raw']
    # The probe's /clock reader may match play's writer after the first ticks (discovery):
    # every tick it saw lies in the bag's time span, and the clock ends at its last stamp.
    assert clock_ns[-1] == bag_stamps[-1]
    assert bag_stamps[0] - 0.1e9 <= clock_ns[0] < clock_ns[-1]


def test_record_and_play_refuse_bad_command_lines(ros: RosHarness, recorded: Path) -> None:
    existing = ros.start('follower_bringup', 'record', args=('--output', str(recorded), 'odom'))
    assert existing.wait(timeout=30.0) == 2 and 'already exists' in existing.output()
    nothing = ros.start('follower_bringup', 'record', args=('--output', str(ros.tmp_path / 'b')))
    assert nothing.wait(timeout=30.0) == 2 and 'give the topics' in nothing.output()
    not_a_bag = ros.start('follower_bringup', 'play', args=(str(ros.tmp_path),))
    assert not_a_bag.wait(timeout=30.0) == 2 and 'not a rosbag2 directory' in not_a_bag.output()
    missing = ros.start('follower_bringup', 'play', args=(str(recorded), '--topics', '/nope'))
    assert missing.wait(timeout=30.0) == 1, missing.output()
    assert 'not in the bag' in missing.output() and 'Traceback' not in missing.output()


def test_bag_snapshot_draws_the_layouts_views_from_the_bag(ros: RosHarness,
                                                           recorded: Path) -> None:
    import cv2
    out = ros.tmp_path / 'snapshot.png'
    snapshot = ros.start('follower_bringup', 'bag_snapshot',
                         args=(str(recorded), '--out', str(out), '--time', '2.0'))
    assert snapshot.wait(timeout=120.0) == 0, snapshot.output()
    picture = cv2.imread(str(out))
    assert picture is not None and picture.shape == (560, 1120, 3), snapshot.output()
    assert picture.std() > 10   # not a blank canvas
