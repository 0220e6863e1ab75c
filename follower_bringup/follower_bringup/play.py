"""`play`: publish a rosbag2 directory back with its timing, and /clock from its timeline.

    ros2 run follower_bringup play runs/bag1
    ros2 run follower_bringup play runs/bag1 --topics /camera/image_raw --rate 0.5

The stand-in for `ros2 bag play --clock` (rosbag2 is not on PyPI), so that perception and
planning can be rerun on a recorded run: start the nodes with ``use_sim_time: true`` and play
the sensor topics into them. Messages are read raw with the `rosbags` library (MCAP or SQLite
storage) and published as serialized bytes, with the QoS their publishers offered when they
were recorded, at their recorded times: message i goes out ``(t_i - t_0) / rate`` wall seconds
after the start. /clock is published every ``1 / clock-rate`` wall seconds with the bag's time
at that moment; a /clock topic recorded in the bag is not replayed (the generated clock stands
for it), unless --no-clock. The process exits 0 once the last message is out.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from follower_bringup.record import message_class

CLOCK_TOPIC = '/clock'
DEFAULT_CLOCK_RATE = 100.0   # Hz of wall time
SUBSCRIBER_WAIT = 30.0       # s, --wait-for-subscribers gives up after this


def publisher_qos(connection: Any) -> QoSProfile:
    """The QoS the recorded publishers offered (the first one), for the replaying publisher."""
    profiles = list(getattr(connection.ext, 'offered_qos_profiles', []) or [])
    if not profiles or isinstance(profiles, str):
        return QoSProfile(depth=10)
    offered = profiles[0]
    reliability = ReliabilityPolicy.BEST_EFFORT if offered.reliability.value == 2 \
        else ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy.TRANSIENT_LOCAL if offered.durability.value == 1 \
        else DurabilityPolicy.VOLATILE
    return QoSProfile(depth=10, reliability=reliability, durability=durability)


class BagPlayer(Node):
    """Publishes a bag's messages at their recorded times; run() returns when done."""

    def __init__(self, bag: Path, topics: list[str], rate: float, clock_rate: float | None,
                 wait_for_subscribers: bool) -> None:
        super().__init__('play')
        from rosbags.rosbag2 import Reader
        self.reader = Reader(bag)
        self.reader.open()
        self.rate = rate
        self.clock_rate = clock_rate
        self.wait_for_subscribers = wait_for_subscribers
        wanted = set(topics)
        self.connections = [c for c in self.reader.connections
                            if (not wanted or c.topic in wanted)
                            and not (clock_rate is not None and c.topic == CLOCK_TOPIC)]
        missing = wanted - {c.topic for c in self.reader.connections}
        if missing:
            raise ValueError(f'not in the bag {bag}: {", ".join(sorted(missing))}')
        self.bag_publishers = {
            c.id: self.create_publisher(message_class(c.msgtype), c.topic, publisher_qos(c))
            for c in self.connections}
        self.clock_publisher = None
        if clock_rate is not None:
            from rosgraph_msgs.msg import Clock
            self.clock_publisher = self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                               durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.start_time = self.reader.start_time
        self.published = 0
        self.get_logger().info(
            f'playing {bag}: {", ".join(sorted(c.topic for c in self.connections))}, '
            f'{self.reader.duration * 1e-9:.2f} s at rate {rate:g}')

    def _publish_clock(self, bag_time: int) -> None:
        from rosgraph_msgs.msg import Clock
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(int(bag_time), 1_000_000_000)
        self.clock_publisher.publish(message)

    def _wait_for_subscribers(self, spin: Any) -> None:
        deadline = time.monotonic() + SUBSCRIBER_WAIT
        publishers = list(self.bag_publishers.values())
        while time.monotonic() < deadline and any(p.get_subscription_count() == 0
                                                  for p in publishers):
            spin(0.05)
        lonely = [p.topic_name for p in publishers if p.get_subscription_count() == 0]
        if lonely:
            self.get_logger().warn(f'no subscriber after {SUBSCRIBER_WAIT:g} s on '
                                   f'{", ".join(lonely)}; playing anyway')

    def play(self, spin: Any) -> None:
        """Publish every message at its time; ``spin(timeout)`` serves the node meanwhile."""
        if self.clock_publisher is not None:
            self._publish_clock(self.start_time)
        if self.wait_for_subscribers:
            self._wait_for_subscribers(spin)
        wall_start = time.monotonic()
        next_clock = wall_start
        clock_period = 1.0 / self.clock_rate if self.clock_rate else None

        def bag_now() -> int:
            return self.start_time + int((time.monotonic() - wall_start) * self.rate * 1e9)

        for connection, timestamp, data in self.reader.messages(connections=self.connections):
            due = wall_start + (timestamp - self.start_time) * 1e-9 / self.rate
            while True:
                now = time.monotonic()
                if clock_period is not None and now >= next_clock:
                    self._publish_clock(min(bag_now(), timestamp))
                    next_clock += clock_period * max(1, int((now - next_clock) / clock_period))
                if now >= due:
                    break
                wake = min(due, next_clock) if clock_period is not None else due
                spin(max(0.0, min(0.05, wake - now)))
            if clock_period is not None:
                self._publish_clock(timestamp)
            self.bag_publishers[connection.id].publish(bytes(data))
            self.published += 1
        spin(0.1)   # let the last messages reach reliable subscribers
        self.get_logger().info(f'played {self.published} messages')

    def destroy_node(self) -> None:
        self.reader.close()
        super().destroy_node()


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='play', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='a rosbag2 directory (with metadata.yaml)')
    parser.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                        help='play only these topics (absolute names, as in the bag)')
    parser.add_argument('-r', '--rate', type=float, default=1.0,
                        help='playback speed factor (default 1.0)')
    parser.add_argument('--clock-rate', type=float, default=DEFAULT_CLOCK_RATE, metavar='HZ',
                        help=f'/clock publications per wall second (default '
                             f'{DEFAULT_CLOCK_RATE:g})')
    parser.add_argument('--no-clock', action='store_true',
                        help='publish no generated /clock (a recorded /clock is then played)')
    parser.add_argument('--wait-for-subscribers', action='store_true',
                        help=f'wait (at most {SUBSCRIBER_WAIT:g} s) until every played topic '
                             'has a subscriber before starting')
    args = parser.parse_args(argv)
    if not args.rate > 0:
        parser.error('--rate must be positive')
    if not args.clock_rate > 0:
        parser.error('--clock-rate must be positive')
    if not (Path(args.bag) / 'metadata.yaml').is_file():
        parser.error(f'{args.bag}: not a rosbag2 directory (no metadata.yaml)')
    return args


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rosbags.rosbag2 import ReaderError
    full = sys.argv if argv is None else ['play', *argv]
    args = parse_args(remove_ros_args(full)[1:])
    rclpy.init(args=full)
    player = None
    try:
        player = BagPlayer(Path(args.bag), args.topics, args.rate,
                           None if args.no_clock else args.clock_rate, args.wait_for_subscribers)
        executor = SingleThreadedExecutor()
        executor.add_node(player)
        player.play(lambda timeout: executor.spin_once(timeout_sec=timeout))
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except (ValueError, OSError, ReaderError) as error:
        print(f'play: {error}', file=sys.stderr)
        return 1
    finally:
        if player is not None:
            player.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
