"""`record`: topics of the graph into a rosbag2 directory (MCAP storage, metadata.yaml).

    ros2 run follower_bringup record --output runs/bag1 camera/image_raw odom cmd_vel
    ros2 run follower_bringup record --output runs/bag1 --all --ros-args -p use_sim_time:=true

The stand-in for `ros2 bag record` (rosbag2 is not on PyPI): the messages are never
deserialized. Raw subscriptions (rclpy, ``raw=True``) hand over the CDR bytes as they came off
the wire, and the `rosbags` library writes them with each topic's type, message definition and
its publishers' QoS, in rosbag2's format version 8 (Jazzy's), so that `ros2 bag info/play` of an
apt-installed Jazzy and Foxglove open the directory.

A topic is subscribed as soon as a publisher of it appears, with a QoS that matches every
publisher (reliable only if all of them are, as rosbag2 does). The time of a message is its
arrival time on the node's clock: simulated time with ``use_sim_time`` (what the launchers'
``--bag`` set in simulation), so a replay with `play` reproduces the simulated timeline.
Messages that arrive before the first /clock are not written (their time would be 0).
Topic names are relative to the node's namespace unless they start with '/'.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

DISCOVERY_PERIOD = 0.2   # s of wall time between looks at the graph for new topics
QUEUE_DEPTH = 100        # a burst (the 230 kB frames) must not be dropped by the subscription
# Topics a whole-graph recording (--all) leaves out: the ROS plumbing every node publishes.
PLUMBING = ('/rosout', '/parameter_events')


def message_class(type_name: str) -> type:
    """The Python class of 'pkg/msg/Name'."""
    package, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _qos_time(duration: Any) -> Any:
    from rosbags.rosbag2.metadata import QosTime
    nanoseconds = int(duration.nanoseconds)
    return QosTime(sec=nanoseconds // 1_000_000_000, nsec=nanoseconds % 1_000_000_000)


def bag_qos(profile: QoSProfile) -> Any:
    """A publisher's QoS as a rosbags ``Qos`` (the offered_qos_profiles of metadata.yaml)."""
    from rosbags.rosbag2.metadata import (Qos, QosDurability, QosHistory, QosLiveliness,
                                          QosReliability)
    return Qos(history=QosHistory(int(profile.history)), depth=int(profile.depth),
               reliability=QosReliability(int(profile.reliability)),
               durability=QosDurability(int(profile.durability)),
               deadline=_qos_time(profile.deadline), lifespan=_qos_time(profile.lifespan),
               liveliness=QosLiveliness(int(profile.liveliness)),
               liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
               avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def subscription_qos(publisher_profiles: list[QoSProfile]) -> QoSProfile:
    """A subscription QoS every publisher matches: reliable / transient-local only if all are."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in publisher_profiles)
    transient = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publisher_profiles)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=QUEUE_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient
                      else DurabilityPolicy.VOLATILE)


class BagRecorder(Node):
    """Subscribes to the requested topics as they appear and writes every message raw."""

    def __init__(self, output: Path, topics: list[str], record_all: bool) -> None:
        super().__init__('record')
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.wanted = {self.resolve_topic_name(t) for t in topics}
        self.record_all = record_all
        self.writer = Writer(output, version=8, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.output = output
        self.connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.skipped_before_clock = 0
        self._refused: set[str] = set()
        self.create_timer(DISCOVERY_PERIOD, self._discover)
        self.get_logger().info(
            f'recording {"every topic" if record_all else ", ".join(sorted(self.wanted))} '
            f'into {output}')

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.connections or topic in self._refused:
                continue
            if not (topic in self.wanted or (self.record_all and topic not in PLUMBING)):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers or len(types) != 1:
                continue
            self._subscribe(topic, types[0], [p.qos_profile for p in publishers])

    def _subscribe(self, topic: str, type_name: str, profiles: list[QoSProfile]) -> None:
        if type_name not in self.typestore.fielddefs:
            self.get_logger().error(f'{topic}: type {type_name} unknown to the bag writer; '
                                    'not recorded')
            self._refused.add(topic)
            return
        connection = self.writer.add_connection(
            topic, type_name, typestore=self.typestore,
            offered_qos_profiles=[bag_qos(p) for p in profiles])
        self.connections[topic] = connection
        self.counts[topic] = 0
        self.create_subscription(message_class(type_name), topic,
                                 lambda data, t=topic: self._write(t, data),
                                 subscription_qos(profiles), raw=True)
        self.get_logger().info(f'subscribed to {topic} [{type_name}]')

    def _write(self, topic: str, data: bytes) -> None:
        stamp = self.get_clock().now().nanoseconds
        if stamp <= 0:
            self.skipped_before_clock += 1
            return
        self.writer.write(self.connections[topic], stamp, data)
        self.counts[topic] += 1

    def destroy_node(self) -> None:
        """Close the bag (writes metadata.yaml) before the node goes."""
        writer, self.writer = self.writer, None
        if writer is not None:
            writer.close()
            total = sum(self.counts.values())
            self.get_logger().info(
                f'bag {self.output}: {total} messages on {len(self.counts)} topics'
                + (f' ({self.skipped_before_clock} before the first /clock not written)'
                   if self.skipped_before_clock else ''))
        super().destroy_node()


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='record', description=__doc__.split('\n\n')[0])
    parser.add_argument('topics', nargs='*', metavar='TOPIC',
                        help='topics to record (relative names follow the node\'s namespace)')
    parser.add_argument('-o', '--output', required=True, metavar='DIR',
                        help='the bag directory to create (must not exist)')
    parser.add_argument('-a', '--all', action='store_true',
                        help='record every topic (but /rosout and /parameter_events)')
    args = parser.parse_args(argv)
    if not args.topics and not args.all:
        parser.error('give the topics to record, or --all')
    if Path(args.output).exists():
        parser.error(f'--output {args.output}: already exists (a bag is never overwritten)')
    return args


def main(argv: list[str] | None = None) -> int:
    from follower_ros.runner import run
    full = sys.argv if argv is None else ['record', *argv]
    args = parse_args(remove_ros_args(full)[1:])
    return run(lambda: BagRecorder(Path(args.output), args.topics, args.all), args=full,
               name='record')


if __name__ == '__main__':
    sys.exit(main())
