"""``ros2 topic list|info|type|echo|hz|pub``."""
from __future__ import annotations

import argparse
import copy
import math
import sys
import time
from collections import deque
from typing import Any

import yaml
from builtin_interfaces.msg import Time
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, QoSProfile,
                       ReliabilityPolicy, qos_profile_sensor_data)

from ros2lite.common import (CliError, CliNode, add_strategy_arguments, full_topic_name,
                             positive_float)
from ros2lite.msgconv import (MessageTypeError, get_message, message_to_csv, message_to_yaml,
                              parse_yaml_values, set_message_fields)

DEFAULT_TRUNCATE_LENGTH = 128


def unsigned_int(text: str) -> int:
    """argparse type of --truncate-length, as ros2cli.helpers.unsigned_int."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError('value must be non-negative integer')
    return value


def is_hidden(name: str) -> bool:
    """A topic or service is hidden when one of its name tokens starts with '_'."""
    return any(token.startswith('_') for token in name.split('/'))


def _message_class(type_name: str) -> type:
    try:
        return get_message(type_name)
    except MessageTypeError:
        raise CliError('The passed message type is invalid') from None


def _topic_type(cli: CliNode, topic: str, timeout: float) -> str:
    """The single type of a topic in the graph, waiting for discovery up to timeout s."""
    types = cli.wait_for_topic(topic, timeout)
    if not types:
        raise CliError('Could not determine the type for the passed topic')
    if len(types) > 1:
        raise CliError(f"Cannot echo topic '{topic}', as it contains more than one type: "
                       f"[{', '.join(types)}]")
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
    """The QoS to subscribe with, chosen as ros2topic 0.32's echo does.

    With any of --qos-reliability/-durability/-depth/-history: the profile (default
    sensor_data) with those overrides. Otherwise the profile adapted to the publishers:
    reliable only when all publishers are reliable, transient-local only when all are (a note
    on stdout when only some are).
    """
    profile = copy.copy(QoSPresetProfiles.get_from_short_key(args.qos_profile or 'sensor_data'))
    if any(getattr(args, name) is not None
           for name in ('qos_reliability', 'qos_durability', 'qos_depth', 'qos_history')):
        return _apply_qos_overrides(profile, args)
    publishers = cli.node.get_publishers_info_by_topic(topic)
    if not publishers:
        return profile
    reliable = sum(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    transient = sum(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                    for p in publishers)
    if reliable == len(publishers):
        profile.reliability = ReliabilityPolicy.RELIABLE
    else:
        if reliable:
            print('Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. '
                  'Falling back to QoSReliabilityPolicy.BEST_EFFORT as it will connect to all '
                  'publishers')
        profile.reliability = ReliabilityPolicy.BEST_EFFORT
    if transient == len(publishers):
        profile.durability = DurabilityPolicy.TRANSIENT_LOCAL
    else:
        if transient:
            print('Some, but not all, publishers are offering '
                  'QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back to '
                  'QoSDurabilityPolicy.VOLATILE as it will connect to all publishers')
        profile.durability = DurabilityPolicy.VOLATILE
    return profile


# -- list / type / info -------------------------------------------------------------------
def cmd_list(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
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
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        types = cli.wait_for_topic(topic, args.spin_time)
    for type_name in types:
        print(type_name)
    return 0 if types else 1   # an unknown topic: no output, status 1, as ros2topic


def cmd_info(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        types = cli.wait_for_topic(topic, args.spin_time)
        if not types:
            raise CliError(f"Unknown topic '{topic}'")
        cli.settle(min(args.spin_time, 2.0))  # the other endpoints of the topic
        cli.settle_endpoints(topic, min(args.spin_time, 3.0))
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
def _lost_message(status: Any) -> None:
    print('A message was lost!!!\n\ttotal count change:'
          f'{status.total_count_change}\n\ttotal count: {status.total_count}', end='---\n',
          flush=True)


class _Echo:
    """What one received message prints, by the options of ``topic echo``."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.truncate = None if args.full_length else args.truncate_length
        self.field = None
        if args.field is not None:
            self.field = [name for name in args.field.split('.') if name]
            if not self.field:
                raise CliError(f"Invalid field value '{args.field}'")
        self.filter = None
        if args.filter_expr:
            code = compile(args.filter_expr, '<filter>', 'eval')
            self.filter = lambda m: eval(code, {}, {'m': m})  # noqa: S307 (as ros2topic)

    def text(self, msg: Any, info: dict | None) -> str | None:
        """The text to print for one message ('' for none: filtered out)."""
        for name in self.field or []:
            try:
                msg = getattr(msg, name)
            except AttributeError as error:
                raise CliError(f"Invalid field '{'.'.join(self.field)}': {error}") from None
        if self.filter is not None and not self.filter(msg):
            return ''
        args = self.args
        if not hasattr(msg, 'get_fields_and_field_types'):   # a raw buffer or a plain value
            head = f'---Got new message, message info:---\n{info}\n---Message data:---\n' \
                if args.include_message_info else ''
            return f'{head}{msg}\n---\n'
        if args.csv:
            line = message_to_csv(msg, truncate_length=self.truncate, no_arr=args.no_arr,
                                  no_str=args.no_str)
            if args.include_message_info:
                line = ','.join(str(v) for v in info.values()) + ',' + line
            return line + '\n'
        head = yaml.dump(info) + '---\n' if args.include_message_info else ''
        return head + message_to_yaml(msg, truncate_length=self.truncate, no_arr=args.no_arr,
                                      no_str=args.no_str, flow_style=args.flow_style) + '---\n'


def cmd_echo(args: argparse.Namespace) -> int:
    topic = full_topic_name(args.topic_name)
    echo = _Echo(args)
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        # Learn the publishers (type and QoS) first, so that the subscription is compatible.
        cli.spin_until(lambda: cli.node.count_publishers(topic) > 0, args.spin_time)
        qos = choose_subscription_qos(cli, topic, args)
        if args.message_type is None:
            type_name = _topic_type(cli, topic, 0.0)
        else:
            type_name = args.message_type
        msg_class = _message_class(type_name)
        received: deque = deque()
        events = None if args.no_lost_messages else SubscriptionEventCallbacks(
            message_lost=_lost_message)
        cli.node.create_subscription(msg_class, topic,
                                     lambda msg, info: received.append((msg, info)), qos,
                                     event_callbacks=events, raw=args.raw)
        deadline = math.inf if args.timeout is None else time.monotonic() + args.timeout
        while time.monotonic() < deadline:
            cli.spin_once(min(0.1, max(0.0, deadline - time.monotonic())))
            while received:
                text = echo.text(*received.popleft())
                if text:
                    sys.stdout.write(text)
                    sys.stdout.flush()
                    if args.once:
                        return 0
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
        if args.use_sim_time and not args.wall_time:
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
        raise CliError(f'Failed to populate field: {error}') from None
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
    add_strategy_arguments(listing)
    listing.set_defaults(func=cmd_list)

    type_ = verbs.add_parser('type', help='Print the type of a topic')
    type_.add_argument('topic_name', help="Name of the ROS topic to get type (e.g. '/chatter')")
    add_strategy_arguments(type_)
    type_.set_defaults(func=cmd_type)

    info = verbs.add_parser('info', help='Print information about a topic')
    info.add_argument('topic_name', help="Name of the ROS topic to get info (e.g. '/chatter')")
    info.add_argument('-v', '--verbose', action='store_true',
                      help='Prints detailed information like the node name, node namespace, '
                           'topic type, GUID and QoS profile of the endpoints')
    add_strategy_arguments(info)
    info.set_defaults(func=cmd_info)

    echo = verbs.add_parser('echo', help='Output messages from a topic')
    add_strategy_arguments(echo)
    echo.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    echo.add_argument('message_type', nargs='?',
                      help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    add_qos_arguments(echo, 'subscribe')
    echo.add_argument('--csv', action='store_true',
                      help='Output all recursive fields separated by commas (e.g. for plotting)')
    echo.add_argument('--field', help="Echo a selected field of a message. Use '.' to select "
                                      'sub-fields (e.g. pose.pose.position)')
    echo.add_argument('-f', '--full-length', action='store_true',
                      help='Output all elements for arrays, bytes, and string')
    echo.add_argument('-l', '--truncate-length', type=unsigned_int,
                      default=DEFAULT_TRUNCATE_LENGTH,
                      help='The length to truncate arrays, bytes, and string to '
                           f'(default: {DEFAULT_TRUNCATE_LENGTH})')
    echo.add_argument('--no-arr', action='store_true', help="Don't print array fields of messages")
    echo.add_argument('--no-str', action='store_true',
                      help="Don't print string fields of messages")
    echo.add_argument('--flow-style', action='store_true',
                      help='Print collections in the flow style (not available with csv format)')
    echo.add_argument('--no-lost-messages', action='store_true',
                      help="Don't report when a message is lost")
    echo.add_argument('--raw', action='store_true', help='Echo the raw binary representation')
    echo.add_argument('--filter', dest='filter_expr',
                      help='Python expression to filter messages that are printed. Expression '
                           'can use Python builtins as well as m (the message).')
    echo.add_argument('--once', action='store_true',
                      help='Print the first message received and then exit.')
    echo.add_argument('--timeout', metavar='N', type=positive_float,
                      help='Set a timeout in seconds for waiting')
    echo.add_argument('-i', '--include-message-info', action='store_true',
                      help='Shows the associated message info.')
    echo.set_defaults(func=cmd_echo)

    hz = verbs.add_parser('hz', help='Print the average publishing rate to screen')
    hz.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    hz.add_argument('-w', '--window', type=int, default=10000, metavar='WINDOW',
                    help='Window size, in # of messages, for calculating rate (default: 10000)')
    hz.add_argument('--wall-time', action='store_true',
                    help='Calculates rate using wall time, which can be helpful when clock is '
                         'not published during simulation')
    add_strategy_arguments(hz)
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
    add_strategy_arguments(pub)
    pub.set_defaults(func=cmd_pub)
