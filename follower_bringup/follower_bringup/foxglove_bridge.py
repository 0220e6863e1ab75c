"""`foxglove_bridge`: the graph's topics served to Foxglove on a local WebSocket (foxglove-sdk).

    ros2 run follower_bringup foxglove_bridge camera/image_raw odom cmd_vel cmd_vel_controlled
    ros2 run follower_bringup sim --foxglove          # the launchers start it with every topic

Then open Foxglove, "Open connection", ``ws://localhost:8765``, and import the layout
``share/follower_bringup/config/foxglove_layout.json`` (camera, debug image, top-down path,
desired against controlled velocity). What each ROS topic becomes:

- ``sensor_msgs/Image`` (the camera) -> ``foxglove.CompressedImage`` (JPEG) on the same topic;
  ``/ball/debug_image`` too, subscribed in ROS only while a Foxglove client views it (the
  detector draws it only while someone subscribes).
- ``nav_msgs/Odometry`` (``/odom``, ``/sim/ground_truth/odom``) -> the message as JSON on the
  same topic (for plots: ``/odom.twist.twist.linear.x``) and its path as
  ``foxglove.PosesInFrame`` on ``<topic>/path``.
- anything else (sonar ranges, commands, detections, ground truth) -> the message as JSON with
  a JSON schema generated from its fields, named by its ROS type.

Images are encoded only while a client is subscribed to them. Log times are the messages'
header stamps where they have one (simulated time in simulation), else the node's clock.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from follower_bringup.launch_options import DEFAULT_FOXGLOVE_PORT
from follower_bringup.record import message_class
from follower_ros.qos import SENSOR_QOS

DEBUG_IMAGE = 'ball/debug_image'
JPEG_QUALITY = 80
PATH_PERIOD = 0.2           # s between path publications
PATH_MIN_STEP = 0.01        # m the robot moves before a new pose joins the path
PATH_MAX_POSES = 5000
DISCOVERY_PERIOD = 0.2      # s between looks at the graph
_NUMBER_TYPES = ('float', 'double', 'int', 'uint', 'char', 'octet', 'byte', 'long')


# -- messages as JSON -----------------------------------------------------------------------
def _nested_class(type_name: str) -> type:
    package, name = type_name.split('/')[0], type_name.split('/')[-1]
    return message_class(f'{package}/msg/{name}')


def _element(field_type: str) -> str | None:
    """Element type of an array field ('sequence<T>', 'sequence<T, N>', 'T[N]'), else None."""
    if field_type.startswith('sequence<'):
        return field_type[len('sequence<'):-1].split(',')[0].strip()
    if field_type.endswith(']'):
        return field_type[:field_type.index('[')]
    return None


def _type_schema(field_type: str) -> dict[str, Any]:
    element = _element(field_type)
    if element is not None:
        return {'type': 'array', 'items': _type_schema(element)}
    if field_type == 'boolean':
        return {'type': 'boolean'}
    if field_type.startswith(('string', 'wstring')):
        return {'type': 'string'}
    if '/' in field_type:
        return json_schema(_nested_class(field_type))
    if field_type.startswith(_NUMBER_TYPES):
        return {'type': 'number'}
    return {}


def json_schema(msg_class: type) -> dict[str, Any]:
    """A JSON schema of a ROS message class (fields in order, nested messages as objects)."""
    fields = msg_class.get_fields_and_field_types()
    return {'type': 'object',
            'properties': {name: _type_schema(field_type) for name, field_type in fields.items()}}


def to_plain(value: Any) -> Any:
    """A ROS message (or field value) as JSON-ready data; non-finite floats become None."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if isinstance(value, np.ndarray):
        return [to_plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)) or type(value).__name__ == 'array':
        return [to_plain(v) for v in value]
    if isinstance(value, bytes):      # a `byte` field (DiagnosticStatus.level) is one byte
        return value[0] if len(value) == 1 else list(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.generic):
        return to_plain(value.item())
    return value


def stamp_ns(msg: Any) -> int | None:
    header = getattr(msg, 'header', None)
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


# -- the node -------------------------------------------------------------------------------
class _Viewers:
    """Foxglove clients subscribed per channel topic (the server calls from its own thread)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._count: dict[str, int] = {}

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self._count[channel.topic] = self._count.get(channel.topic, 0) + 1

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self._count[channel.topic] = max(0, self._count.get(channel.topic, 0) - 1)

    def watched(self, topic: str) -> bool:
        with self._lock:
            return self._count.get(topic, 0) > 0


class FoxgloveBridge(Node):
    """ROS subscriptions in, foxglove-sdk channels out, one WebSocket server."""

    def __init__(self, topics: Iterable[str], host: str, port: int) -> None:
        super().__init__('foxglove_bridge')
        import cv2
        import foxglove
        from foxglove.channels import CompressedImageChannel, PosesInFrameChannel
        self._cv2 = cv2
        self._foxglove = foxglove
        self._image_channel = CompressedImageChannel
        self._path_channel = PosesInFrameChannel
        self.viewers = _Viewers()
        self.wanted = {self.resolve_topic_name(t) for t in topics}
        self.debug_topic = self.resolve_topic_name(DEBUG_IMAGE)
        self.channels: dict[str, Any] = {}
        self.paths: dict[str, list] = {}
        self.subscribed: dict[str, Any] = {}
        from follower_ros.runner import StartupError
        try:
            self.server = foxglove.start_server(name='follower', host=host, port=port,
                                                server_listener=self.viewers)
        except Exception as error:  # noqa: BLE001 - the SDK's own error types
            raise StartupError(f'cannot serve on {host}:{port}: {error}') from error
        self.create_timer(DISCOVERY_PERIOD, self._discover)
        self.create_timer(PATH_PERIOD, self._publish_paths)
        self.get_logger().info(f'Foxglove WebSocket on ws://{host}:{self.server.port} serving '
                               f'{", ".join(sorted(self.wanted | {self.debug_topic}))}')

    # subscriptions follow the graph (and, for the debug image, the Foxglove viewers)
    def _discover(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in sorted(self.wanted | {self.debug_topic}):
            if topic in self.subscribed or len(types.get(topic, [])) != 1:
                continue
            if topic == self.debug_topic and not self.viewers.watched(topic):
                if topic not in self.channels:
                    self.channels[topic] = self._image_channel(topic)   # advertised at once
                continue
            self._subscribe(topic, types[topic][0])
        debug = self.subscribed.get(self.debug_topic)
        if debug is not None and not self.viewers.watched(self.debug_topic):
            self.destroy_subscription(debug)
            del self.subscribed[self.debug_topic]

    def _subscribe(self, topic: str, type_name: str) -> None:
        msg_class = message_class(type_name)
        if type_name == 'sensor_msgs/msg/Image':
            if topic not in self.channels:   # the debug image's may exist already
                self.channels[topic] = self._image_channel(topic)
            callback = self._on_image
        else:
            schema = self._foxglove.Schema(name=type_name, encoding='jsonschema',
                                           data=json.dumps(json_schema(msg_class)).encode())
            self.channels[topic] = self._foxglove.Channel(topic, schema=schema,
                                                          message_encoding='json')
            callback = self._on_message
            if type_name == 'nav_msgs/msg/Odometry':
                self.channels[f'{topic}/path'] = self._path_channel(f'{topic}/path')
                self.paths[topic] = []
        self.subscribed[topic] = self.create_subscription(
            msg_class, topic, lambda msg, t=topic: callback(t, msg), SENSOR_QOS)
        self.get_logger().info(f'serving {topic} [{type_name}]')

    def _log_time(self, msg: Any) -> int:
        stamp = stamp_ns(msg)
        return stamp if stamp else self.get_clock().now().nanoseconds

    # callbacks
    def _on_image(self, topic: str, msg: Any) -> None:
        if not self.viewers.watched(topic):
            return
        if msg.encoding not in ('bgr8', 'rgb8', 'mono8') or not msg.height or not msg.width:
            return
        channels = 1 if msg.encoding == 'mono8' else 3
        frame = np.frombuffer(bytes(msg.data), np.uint8)
        if frame.size != msg.height * msg.step:
            return
        frame = frame.reshape(msg.height, msg.step)[:, :msg.width * channels]
        frame = frame.reshape(msg.height, msg.width, channels)
        if msg.encoding == 'rgb8':
            frame = frame[:, :, ::-1]
        ok, jpeg = self._cv2.imencode('.jpg', frame,
                                      [self._cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            return
        from foxglove.messages import CompressedImage, Timestamp
        log_time = self._log_time(msg)
        self.channels[topic].log(CompressedImage(
            timestamp=Timestamp(sec=log_time // 1_000_000_000, nsec=log_time % 1_000_000_000),
            frame_id=msg.header.frame_id, data=jpeg.tobytes(), format='jpeg'),
            log_time=log_time)

    def _on_message(self, topic: str, msg: Any) -> None:
        self.channels[topic].log(json.dumps(to_plain(msg)), log_time=self._log_time(msg))
        path = self.paths.get(topic)
        if path is None:
            return
        pose = msg.pose.pose
        last = path[-1][1] if path else None
        if last is None or math.hypot(pose.position.x - last.position.x,
                                      pose.position.y - last.position.y) >= PATH_MIN_STEP:
            path.append((msg, pose))
            del path[:-PATH_MAX_POSES]

    def _publish_paths(self) -> None:
        from foxglove.messages import Pose, PosesInFrame, Quaternion, Timestamp, Vector3
        for topic, path in self.paths.items():
            if not path:
                continue
            last_msg = path[-1][0]
            log_time = self._log_time(last_msg)
            poses = [Pose(position=Vector3(x=p.position.x, y=p.position.y, z=p.position.z),
                          orientation=Quaternion(x=p.orientation.x, y=p.orientation.y,
                                                 z=p.orientation.z, w=p.orientation.w))
                     for _, p in path]
            self.channels[f'{topic}/path'].log(PosesInFrame(
                timestamp=Timestamp(sec=log_time // 1_000_000_000,
                                    nsec=log_time % 1_000_000_000),
                frame_id=last_msg.header.frame_id, poses=poses), log_time=log_time)

    def destroy_node(self) -> None:
        server, self.server = self.server, None
        if server is not None:
            server.stop()
        super().destroy_node()


# -- the layout ------------------------------------------------------------------------------
def layout_json() -> str:
    """The Foxglove layout of config/foxglove_layout.json (built with foxglove.layouts)."""
    from foxglove import layouts as fl
    images = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(content=fl.ImagePanel(title='camera', config=fl.ImageConfig(
            image_mode=fl.ImageModeConfig(image_topic='/camera/image_raw')))),
        fl.SplitItem(content=fl.ImagePanel(title='debug image (Figs. 3-5)',
                                           config=fl.ImageConfig(image_mode=fl.ImageModeConfig(
                                               image_topic='/ball/debug_image'))))])
    top_down = fl.ThreeDeePanel(title='top-down path (odom)', config=fl.ThreeDeeConfig(
        follow_tf='odom', follow_mode='follow-none',
        topics={'/odom/path': fl.BaseRendererPosesTopicSettings(visible=True, type='line',
                                                                line_width=0.02),
                '/sim/ground_truth/odom/path': fl.BaseRendererPosesTopicSettings(
                    visible=True, type='line', line_width=0.01)}))

    def plot(title: str, field: str) -> Any:
        return fl.PlotPanel(title=title, config=fl.PlotConfig(show_legend=True, paths=[
            fl.PlotSeries(label='desired (/cmd_vel)', value=f'/cmd_vel.{field}',
                          timestamp_method='receiveTime', enabled=True),
            fl.PlotSeries(label='controlled (/cmd_vel_controlled)',
                          value=f'/cmd_vel_controlled.{field}',
                          timestamp_method='receiveTime', enabled=True),
            fl.PlotSeries(label='measured (/odom)', value=f'/odom.twist.twist.{field}',
                          timestamp_method='receiveTime', enabled=True)]))

    plots = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(content=plot('v, m/s', 'linear.x')),
        fl.SplitItem(content=plot('omega, rad/s', 'angular.z')),
        fl.SplitItem(content=fl.PlotPanel(title='sonar ranges, m', config=fl.PlotConfig(
            show_legend=True, paths=[
                fl.PlotSeries(label='left', value='/range/left.range', enabled=True,
                              timestamp_method='receiveTime'),
                fl.PlotSeries(label='right', value='/range/right.range', enabled=True,
                              timestamp_method='receiveTime')])))])
    layout = fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=1, content=images), fl.SplitItem(proportion=1, content=top_down),
        fl.SplitItem(proportion=1, content=plots)]))
    return json.dumps(json.loads(layout.to_json()), indent=2, sort_keys=True) + '\n'


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='foxglove_bridge', description=__doc__.split('\n\n')[0])
    parser.add_argument('topics', nargs='*', metavar='TOPIC',
                        help='topics to serve (relative names follow the node\'s namespace)')
    parser.add_argument('--host', default='127.0.0.1',
                        help='address to listen on (default 127.0.0.1: this machine only)')
    parser.add_argument('--port', type=int, default=DEFAULT_FOXGLOVE_PORT,
                        help=f'WebSocket port (default {DEFAULT_FOXGLOVE_PORT}; 0: any free one)')
    parser.add_argument('--write-layout', metavar='FILE',
                        help='write the Foxglove layout JSON to FILE and exit')
    args = parser.parse_args(argv)
    if not 0 <= args.port < 65536:
        parser.error(f'--port {args.port}: not a port number')
    return args


def main(argv: list[str] | None = None) -> int:
    from follower_ros.runner import run
    full = sys.argv if argv is None else ['foxglove_bridge', *argv]
    args = parse_args(remove_ros_args(full)[1:])
    if args.write_layout:
        Path(args.write_layout).write_text(layout_json(), encoding='utf-8')
        return 0
    return run(lambda: FoxgloveBridge(args.topics, args.host, args.port), args=full,
               name='foxglove_bridge')


if __name__ == '__main__':
    sys.exit(main())
