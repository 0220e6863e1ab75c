"""The Foxglove bridge: `sim --foxglove` serves the graph to a WebSocket client on the loopback.

The client speaks the Foxglove WebSocket protocol (foxglove.sdk.v1) with the `websockets`
library: it reads the advertised channels, subscribes to all of them and checks that messages
of each arrive with the advertised schema: JPEG frames for the images, the poses of the path,
JSON of the ROS messages matching their JSON schemas.
"""
from __future__ import annotations

import json
import socket
import struct
import time
from pathlib import Path

import cv2
import numpy as np
from conftest import ROOT, RosHarness

from follower_bringup.foxglove_bridge import layout_json

SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01   # binary opcode of a message on a subscription
EXPECTED = {
    '/camera/image_raw': 'foxglove.CompressedImage',
    '/ball/debug_image': 'foxglove.CompressedImage',
    '/odom': 'nav_msgs/msg/Odometry', '/odom/path': 'foxglove.PosesInFrame',
    '/sim/ground_truth/odom': 'nav_msgs/msg/Odometry',
    '/sim/ground_truth/odom/path': 'foxglove.PosesInFrame',
    '/range/left': 'sensor_msgs/msg/Range', '/range/right': 'sensor_msgs/msg/Range',
    '/cmd_vel': 'geometry_msgs/msg/Twist', '/cmd_vel_controlled': 'geometry_msgs/msg/Twist',
    '/ball/detection': 'geometry_msgs/msg/PointStamped',
    '/sim/ground_truth/ball': 'geometry_msgs/msg/PointStamped',
    '/sim/collision': 'std_msgs/msg/Bool', '/wheel/command': 'sensor_msgs/msg/JointState',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def _connect(port: int, timeout: float):
    from websockets.sync.client import connect
    end = time.monotonic() + timeout
    while True:
        try:
            return connect(f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL],
                           max_size=None, open_timeout=5.0)
        except OSError:
            if time.monotonic() > end:
                raise
            time.sleep(0.5)


def _jpeg(payload: bytes) -> np.ndarray | None:
    start, end = payload.find(b'\xff\xd8\xff'), payload.rfind(b'\xff\xd9')
    if start < 0 or end < 0:
        return None
    return cv2.imdecode(np.frombuffer(payload[start:end + 2], np.uint8), cv2.IMREAD_COLOR)


def test_sim_foxglove_serves_every_channel_with_its_schema(ros: RosHarness) -> None:
    port = _free_port()
    sim = ros.start('follower_bringup', 'sim', args=(
        '--scenario', 'env1', '--duration', '600', '--no-video', '--foxglove',
        '--foxglove-port', str(port), '--output', str(ros.tmp_path / 'run')))
    ros.wait_for_publishers('/ball/detection', timeout=60.0)
    # Nobody views the debug image yet: the bridge does not subscribe to it in ROS.
    ros.spin_until(lambda: ros.node.count_publishers('/cmd_vel_controlled') > 0, 30.0)
    assert ros.node.count_subscribers('/ball/debug_image') == 0
    # Connect once the bridge serves every topic: under load, a channel created while the
    # client connected was once advertised to it and then refused as unknown on subscribe
    # (foxglove-sdk 0.30.3's server; seen once in a full suite run).
    served = [t for t in EXPECTED if t != '/ball/debug_image' and not t.endswith('/path')]
    assert ros.spin_until(lambda: all(f'serving {t} [' in sim.output() for t in served), 60.0), \
        sim.output()[-3000:]

    with _connect(port, 60.0) as client:
        channels: dict[str, dict] = {}
        server_info = None
        end = time.monotonic() + 60.0
        while set(EXPECTED) - set(channels) and time.monotonic() < end:
            frame = client.recv(timeout=max(0.1, end - time.monotonic()))
            if isinstance(frame, str):
                op = json.loads(frame)
                if op['op'] == 'serverInfo':
                    server_info = op
                if op['op'] == 'advertise':
                    channels.update({c['topic']: c for c in op['channels']})
        assert server_info is not None and server_info['name'] == 'follower'
        assert {t: channels[t]['schemaName'] for t in EXPECTED if t in channels} == EXPECTED, \
            (sorted(channels), sim.output()[-3000:])

        by_id = {}
        for number, topic in enumerate(sorted(EXPECTED), start=1):
            by_id[number] = channels[topic]
        client.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': number, 'channelId': channel['id']} for number, channel in by_id.items()]}))

        received: dict[str, list[tuple[int, bytes]]] = {}
        end = time.monotonic() + 90.0
        while set(EXPECTED) - set(received) and time.monotonic() < end:
            frame = client.recv(timeout=max(0.1, end - time.monotonic()))
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, log_time = struct.unpack_from('<IQ', frame, 1)
                topic = by_id[subscription]['topic']
                received.setdefault(topic, []).append((log_time, frame[13:]))
        assert set(received) == set(EXPECTED), (sorted(set(EXPECTED) - set(received)),
                                                sim.output()[-3000:])
        # The bridge subscribed to the debug image for the client.
        assert ros.spin_until(lambda: ros.node.count_subscribers('/ball/debug_image') >= 1, 10.0)

    for topic, messages in received.items():
        log_time, payload = messages[0]
        channel = channels[topic]
        if channel['schemaName'] == 'foxglove.CompressedImage':
            assert channel['encoding'] == 'protobuf'
            image = _jpeg(payload)
            assert image is not None and image.shape == (240, 320, 3), topic
            assert b'jpeg' in payload and b'camera_link' in payload, topic
        elif channel['schemaName'] == 'foxglove.PosesInFrame':
            frame_id = b'world' if topic.startswith('/sim') else b'odom'
            assert frame_id in payload, (topic, payload[:80])
        else:
            assert channel['encoding'] == 'json' and channel['schemaEncoding'] == 'jsonschema'
            schema = json.loads(channel['schema'])
            message = json.loads(payload)
            assert list(message) == list(schema['properties']), topic
            if 'header' in message:
                stamp = message['header']['stamp']
                assert log_time == stamp['sec'] * 10**9 + stamp['nanosec'], topic
    commands = [json.loads(p) for _, p in received['/cmd_vel']]
    assert all(set(c['linear']) == {'x', 'y', 'z'} for c in commands)
    ranges = [json.loads(p) for _, p in received['/range/left']]
    assert all(r['radiation_type'] == 0 and r['max_range'] == 4.0 for r in ranges)
    statuses = [s for _, p in received['/diagnostics'] for s in json.loads(p)['status']]
    assert statuses and all(s['level'] in (0, 1, 2, 3) and s['name'] for s in statuses)


def test_the_layout_in_the_repository_is_the_bridges() -> None:
    shipped = ROOT / 'follower_bringup' / 'config' / 'foxglove_layout.json'
    assert shipped.read_text(encoding='utf-8') == layout_json(), 'regenerate it: ' \
        'foxglove_bridge --write-layout follower_bringup/config/foxglove_layout.json'
    layout = json.loads(shipped.read_text(encoding='utf-8'))
    text = json.dumps(layout)
    for topic in ('/camera/image_raw', '/ball/debug_image', '/odom/path', '/cmd_vel.linear.x',
                  '/cmd_vel_controlled.linear.x'):
        assert topic in text, topic
    assert Path(shipped).stat().st_size < 50_000
