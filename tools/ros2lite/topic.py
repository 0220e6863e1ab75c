"""``ros2 topic list|info|type|echo|hz|pub``."""
from __future__ import annotations

import argparse
import math
import sys
import time
from collections import deque
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, QoSProfile,
                       ReliabilityPolicy, qos_profile_sensor_data)

from ros2lite.common import (CliError, CliNode, add_spin_time, add_use_sim_time,
                             full_topic_name)
from ros2lite.msgconv import (MessageTypeError, get_message, message_to_dict, parse_yaml_values,
                              set_message_fields, to_yaml)

DEFAULT_TRUNCATE_LENGTH = 128


def is_hidden(name: str) -> bool:
    """A topic or service is hidden when one of its name tokens starts with '_'."""
    return any(token.startswith('_') for token in name.split('/'))


def _message_class(type_name: str) -> type:
    try:
        return get_message(type_name)
    except MessageTypeError as error:
        raise CliError(str(error)) from None


def _topic_type(cli: CliNode, topic: str, timeout: float) -> str:
    """The single type of a topic in the graph, waiting for discovery up to timeout s."""
    types = cli.wait_for_topic(topic, timeout)
    if not types:
        raise CliError(f"Could not determine the type for the passed topic '{topic}': it does "
                       f'not appear to be published after {timeout:g} s')
    if len(types) > 1:
        raise CliError(f"The topic '{topic}' has more than one type: {', '.join(types)}; "
                       'pass the type explicitly')
    return types[0]


# -- QoS ----------------------------------------------------------------------------------
def add_qos_arguments(parser: argparse.ArgumentParser, verb: str) -> None:
    parser.add_argument('--qos-profile', choices=QoSPresetProfiles.short_keys(),
                        help=f'Quality of service preset profile to {verb} with')
    parser.add_argument('--qos-depth', type=int, metavar='N',
                        help=f'Queue size setting to {verb} with (overrides the profile)')
    parser.add_argument('--qos-history', choices=['system_default', 'keep_last', 'keep_all'],
                        help=f'History of samples setting to {verb} with')
    parser.add_argument('--qos-reliability',
                        choices=['system_default', 'reliable', 'best_effort'],
                        help=f'Quality of service reliability setting to {verb} with')
    parser.add_argument('--qos-durability',
                        choices=['system_default', 'transient_local', 'volatile'],
                        help=f'Quality of service durability setting to {verb} with')


def _apply_qos_overrides(profile: QoSProfile, args: argparse.Namespace) -> QoSProfile:
    if args.qos_history is not None:
        profile.history = HistoryPolicy[args.qos_history.upper()]
    if args.qos_depth is not None:
        profile.depth = args.qos_depth
    if args.qos_reliability is not None:
        profile.reliability = ReliabilityPolicy[args.qos_reliability.upper()]
    if args.qos_durability is not None:
        profile.durability = DurabilityPolicy[args.qos_durability.upper()]
    return profile


def choose_subscription_qos(cli: CliNode, topic: str, args: argparse.Namespace) -> QoSProfile:
    """The QoS to subscribe with: the user's, or one compatible with every publisher.

    Like the real echo: reliable only when all publishers are reliable, transient-local only
    when all are; an explicit --qos-profile is the base that the other options override.
    """
    if args.qos_profile is not None:
        return _apply_qos_overrides(QoSPresetProfiles.get_from_short_key(args.qos_profile),
                                    args)
    profile = QoSProfile(depth=10)
    publishers = cli.node.get_publishers_info_by_topic(topic)
    if publishers:
        reliable = sum(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                       for p in publishers)
        transient = sum(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                        for p in publishers)
        profile.reliability = (ReliabilityPolicy.RELIABLE if reliable == len(publishers)
                               else ReliabilityPolicy.BEST_EFFORT)
        profile.durability = (DurabilityPolicy.TRANSIENT_LOCAL if transient == len(publishers)
                              else DurabilityPolicy.VOLATILE)
    return _apply_qos_overrides(profile, args)


# -- list / type / info -------------------------------------------------------------------
def cmd_list(args: argparse.Namespace) -> int:
    with CliNode() as cli:
        cli.settle(args.spin_time)
        topics = sorted((name, types) for name, types in cli.node.get_topic_names_and_types()
                        if args.include_hidden_topics or not is_hidden(name))
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def cmd_type(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    with CliNode() as cli:
        types = cli.wait_for_topic(topic, args.spin_time)
    if not types:
        raise CliError(f"Unknown topic '{topic}'")
    for type_name in types:
        print(type_name)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    with CliNode() as cli:
        types = cli.wait_for_topic(topic, args.spin_time)
        if not types:
            raise CliError(f"Unknown topic '{topic}'")
        cli.settle(min(args.spin_time, 2.0))  # the other endpoints of the topic
        types = cli.topic_types(topic) or types
        publishers = cli.node.get_publishers_info_by_topic(topic)
        subscriptions = [s for s in cli.node.get_subscriptions_info_by_topic(topic)
                         if f'{s.node_namespace.rstrip("/")}/{s.node_name}' != cli.own_name()]
    end = '\n\n' if args.verbose else '\n'
    print(f"Type: {'; '.join(types)}", end=end)
    print(f'Publisher count: {len(publishers)}', end=end)
    for info in publishers if args.verbose else []:
        print(info, end=end)
    print(f'Subscription count: {len(subscriptions)}', end=end)
    for info in subscriptions if args.verbose else []:
        print(info, end=end)
    return 0


# -- echo ---------------------------------------------------------------------------------
def _select_field(data: Any, field: str | None) -> Any:
    for name in (field.split('.') if field else []):
        if not isinstance(data, dict) or name not in data:
            raise CliError(f"Invalid field value '{field}'")
        data = data[name]
    return data


def cmd_echo(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    truncate = None if args.full_length else args.truncate_length
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        type_name = args.message_type or _topic_type(cli, topic, args.spin_time)
        msg_class = _message_class(type_name)
        if args.qos_profile is None and args.qos_reliability is None:
            # Learn the publishers' QoS first, so that the subscription is compatible.
            cli.spin_until(lambda: cli.node.count_publishers(topic) > 0, args.spin_time)
        qos = choose_subscription_qos(cli, topic, args)
        received: deque = deque()
        cli.node.create_subscription(msg_class, topic, lambda msg: received.append(msg), qos)
        while True:
            cli.spin_once(0.1)
            while received:
                data = _select_field(message_to_dict(
                    received.popleft(), truncate_length=truncate, no_arr=args.no_arr,
                    no_str=args.no_str), args.field)
                text = to_yaml(data) if isinstance(data, (dict, list)) else f'{data}\n'
                sys.stdout.write(text + '---\n')
                sys.stdout.flush()
                if args.once:
                    return 0


# -- hz -----------------------------------------------------------------------------------
class RateMeter:
    """Receive times in a sliding window and the statistics ``ros2 topic hz`` prints."""

    def __init__(self, window: int) -> None:
        self.times: deque[float] = deque(maxlen=window + 1)
        self.new_messages = False

    def add(self, stamp: float) -> None:
        self.times.append(stamp)
        self.new_messages = True

    def statistics(self) -> tuple[float, float, float, float, int] | None:
        """(rate Hz, min, max, std dev of the periods in s, window) or None if < 2 samples."""
        if len(self.times) < 2:
            return None
        stamps = list(self.times)
        periods = [b - a for a, b in zip(stamps, stamps[1:])]
        mean = sum(periods) / len(periods)
        if mean <= 0.0:
            return None
        std_dev = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
        return 1.0 / mean, min(periods), max(periods), std_dev, len(stamps)


def cmd_hz(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    if args.window < 1:
        raise CliError('--window must be at least 1')
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        msg_class = _message_class(_topic_type(cli, topic, args.spin_time))
        meter = RateMeter(args.window)
        if args.use_sim_time:
            def stamp() -> float:
                return cli.node.get_clock().now().nanoseconds * 1e-9
        else:
            stamp = time.monotonic
        cli.node.create_subscription(msg_class, topic, lambda _: meter.add(stamp()),
                                     qos_profile_sensor_data, raw=True)
        next_print = time.monotonic() + 1.0
        while True:
            cli.spin_once(max(0.0, min(0.05, next_print - time.monotonic())))
            if time.monotonic() < next_print:
                continue
            next_print += 1.0
            stats = meter.statistics()
            if not meter.new_messages:
                if stats is not None:
                    print('no new messages', flush=True)
                continue
            meter.new_messages = False
            if stats is not None:
                rate, low, high, std_dev, window = stats
                print(f'average rate: {rate:.3f}\n\tmin: {low:.3f}s max: {high:.3f}s '
                      f'std dev: {std_dev:.5f}s window: {window}', flush=True)


# -- pub ----------------------------------------------------------------------------------
def cmd_pub(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    msg_class = _message_class(args.message_type)
    times = 1 if args.once else args.times
    if args.rate <= 0.0 or not math.isfinite(args.rate):
        raise CliError(f'--rate must be a positive number of Hz, got {args.rate}')
    try:
        values = parse_yaml_values(args.values)
        # Check the values before touching the graph ('now'/'auto' stamps are filled later).
        set_message_fields(msg_class(), values, now=Time)
    except ValueError as error:
        raise CliError(f'Failed to populate message: {error}') from None
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    base = (QoSPresetProfiles.get_from_short_key(args.qos_profile) if args.qos_profile
            else QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
    qos = _apply_qos_overrides(base, args)
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        publisher = cli.node.create_publisher(msg_class, topic, qos)
        if wait_for > 0:
            print(f'Waiting for at least {wait_for} matching subscription(s)...', flush=True)
            timeout = math.inf if args.max_wait_time_secs is None else args.max_wait_time_secs
            if not cli.spin_until(lambda: publisher.get_subscription_count() >= wait_for,
                                  timeout):
                raise CliError(f'Timed out after {timeout:g} s waiting for {wait_for} '
                               f"matching subscription(s) on '{topic}'")
        print('publisher: beginning loop', flush=True)

        def now() -> Any:
            return cli.node.get_clock().now().to_msg()

        count = 0
        next_time = time.monotonic()
        while times == 0 or count < times:
            msg = set_message_fields(msg_class(), values, now=now)
            publisher.publish(msg)
            count += 1
            if args.print_nth and count % args.print_nth == 0:
                print(f'publishing #{count}: {msg!r}\n', flush=True)
            if times and count >= times:
                break
            next_time += 1.0 / args.rate
            cli.spin_for(max(0.0, next_time - time.monotonic()))
        cli.spin_for(args.keep_alive)  # let the last message reach reliable subscribers
    return 0


# -- parser -------------------------------------------------------------------------------
def add_commands(commands: argparse._SubParsersAction) -> None:
    topic = commands.add_parser('topic', help='Various topic related sub-commands')
    verbs = topic.add_subparsers(dest='verb', metavar='<verb>', required=True)

    listing = verbs.add_parser('list', help='Output a list of available topics')
    listing.add_argument('-t', '--show-types', action='store_true',
                         help='Additionally show the topic type')
    listing.add_argument('-c', '--count-topics', action='store_true',
                         help='Only display the number of topics discovered')
    listing.add_argument('--include-hidden-topics', action='store_true',
                         help='Consider hidden topics as well')
    add_spin_time(listing)
    listing.set_defaults(func=cmd_list)

    type_ = verbs.add_parser('type', help='Print the type of a topic')
    type_.add_argument('topic_name', help="Name of the ROS topic to get type (e.g. '/chatter')")
    add_spin_time(type_)
    type_.set_defaults(func=cmd_type)

    info = verbs.add_parser('info', help='Print information about a topic')
    info.add_argument('topic_name', help="Name of the ROS topic to get info (e.g. '/chatter')")
    info.add_argument('-v', '--verbose', action='store_true',
                      help='Prints detailed information like the node name, node namespace, '
                           'topic type, GUID and QoS profile of the endpoints')
    add_spin_time(info)
    info.set_defaults(func=cmd_info)

    echo = verbs.add_parser('echo', help='Output messages from a topic')
    echo.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    echo.add_argument('message_type', nargs='?',
                      help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    add_qos_arguments(echo, 'subscribe')
    echo.add_argument('--once', action='store_true', help='Print the first message and exit')
    echo.add_argument('--field', help="Echo a selected field of a message ('a.b')")
    echo.add_argument('-f', '--full-length', action='store_true',
                      help='Output all elements for arrays, bytes, and string')
    echo.add_argument('-l', '--truncate-length', type=int, default=DEFAULT_TRUNCATE_LENGTH,
                      help='The length to truncate arrays, bytes, and string to '
                           f'(default: {DEFAULT_TRUNCATE_LENGTH})')
    echo.add_argument('--no-arr', action='store_true', help="Don't print array fields")
    echo.add_argument('--no-str', action='store_true', help="Don't print string fields")
    add_use_sim_time(echo)
    add_spin_time(echo)
    echo.set_defaults(func=cmd_echo)

    hz = verbs.add_parser('hz', help='Print the average publishing rate to screen')
    hz.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    hz.add_argument('-w', '--window', type=int, default=10000, metavar='WINDOW',
                    help='Window size, in # of messages, for calculating rate (default: 10000)')
    add_use_sim_time(hz)
    add_spin_time(hz)
    hz.set_defaults(func=cmd_hz)

    pub = verbs.add_parser('pub', help='Publish a message to a topic')
    pub.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    pub.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/String')")
    pub.add_argument('values', nargs='?', default='{}',
                     help="Values to fill the message with in YAML format (e.g. 'data: Hello "
                          "World'), otherwise the message will be published with default values")
    pub.add_argument('-r', '--rate', type=float, default=1.0, metavar='N',
                     help='Publishing rate in Hz (default: 1)')
    pub.add_argument('-p', '--print', dest='print_nth', type=int, default=1, metavar='N',
                     help='Only print every N-th published message (default: 1, 0: never)')
    pub.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    pub.add_argument('-t', '--times', type=int, default=0, metavar='N',
                     help='Publish this number of times and then exit (0: forever)')
    pub.add_argument('-w', '--wait-matching-subscriptions', type=int, metavar='N',
                     help='Wait until finding the specified number of matching subscriptions '
                          '(default: 1 with --once or --times, else 0)')
    pub.add_argument('--max-wait-time-secs', type=float, metavar='SECONDS',
                     help='Give up waiting for matching subscriptions after this many seconds '
                          '(default: wait forever)')
    pub.add_argument('--keep-alive', type=float, default=0.1, metavar='SECONDS',
                     help='Keep the publishing node alive for N seconds after the last msg '
                          '(default: 0.1)')
    add_qos_arguments(pub, 'publish')
    add_use_sim_time(pub)
    pub.set_defaults(func=cmd_pub)
