# Copyright 2026 insalign_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""
``insalign replay``: publish a bag's messages on their topics, as ``ros2 bag play`` does.

Messages go out as the recorded CDR bytes (``Publisher.publish(bytes)``), each topic with the
QoS its publishers offered when it was recorded (MCAP channel metadata
``offered_qos_profiles``): reliability, durability and history depth. As in rosbag2
(``Rosbag2QoS::adapt_offer_to_recorded_offers``), a topic without a usable profile, or whose
publishers offered different ones, falls back to reliable, volatile, keep-last 100, with a
warning (:mod:`insalign_ros.cli.replay_qos`). So a best-effort IMU recording replays best
effort: a reliable subscriber gets nothing.

Pacing follows the log times at ``--rate`` times real time (0: as fast as possible). With
``--clock [HZ]``, ``/clock`` (rosgraph_msgs/Clock) carries the bag time, ``HZ`` times per
second of bag time (default 100; 0 = before every message), for nodes with
``use_sim_time:=true``. ``--loop`` starts over at the end: bag time then jumps backwards,
which the receiving nodes must handle. ``--start S --duration D`` replay only that window
(seconds from the first message). Header stamps are never touched.

Ctrl-C and SIGTERM stop the replay and exit 0 after a line with the number of messages
published. An unreadable bag, an unknown topic or message type: one error line, exit 1.
"""

import argparse
import importlib
import math
import os
import signal
import sys
import threading
import time

from insalign_ros.bag.reader import bag_summary, BagReadError, iter_bag
from insalign_ros.cli.replay_qos import DEFAULT_DEPTH  # noqa: F401 (re-exported)
from insalign_ros.cli.replay_qos import qos_profile, recorded_qos

DEFAULT_CLOCK_HZ = 100.0
PROGRESS_PERIOD_S = 5.0
NODE_NAME = 'insalign_replay'


class ReplayError(RuntimeError):
    """A problem reported as one line (exit code 1)."""


def add_parser(subparsers, name, help_text):
    """Register ``insalign replay``."""
    parser = subparsers.add_parser(
        name, help=help_text, description=__doc__.split('\n\n')[0].replace('``', ''),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('bag', metavar='BAG', help='MCAP bag (.mcap file)')
    parser.add_argument('--rate', '-r', type=_non_negative, default=1.0, metavar='R',
                        help='playback speed factor; 0 = as fast as possible')
    parser.add_argument('--loop', '-l', action='store_true',
                        help='start over at the end (bag time jumps back)')
    parser.add_argument('--clock', nargs='?', type=_non_negative, const=DEFAULT_CLOCK_HZ,
                        default=None, metavar='HZ',
                        help=f'publish /clock with the bag time, HZ per second of bag time '
                        f'(default {DEFAULT_CLOCK_HZ:g}; 0 = before every message)')
    parser.add_argument('--topics', nargs='+', default=None, metavar='TOPIC',
                        help='replay only these topics (default: all)')
    parser.add_argument('--start', type=_non_negative, default=0.0, metavar='S',
                        help='start S seconds after the first message')
    parser.add_argument('--duration', type=_positive, default=None, metavar='D',
                        help='replay D seconds of bag time (default: to the end)')
    parser.add_argument('--remap', nargs='+', default=[], metavar='OLD:=NEW',
                        help='publish topic OLD on NEW')
    parser.add_argument('--delay', type=_non_negative, default=0.5, metavar='S',
                        help='wait S seconds after creating the publishers (discovery)')
    parser.add_argument('--wait-for-subscribers', nargs='*', default=None, metavar='TOPIC',
                        help='before starting, wait until each TOPIC (default: every replayed '
                        'topic, and /clock with --clock) has a subscriber')
    parser.add_argument('--quiet', '-q', action='store_true', help='no progress on stderr')
    parser.set_defaults(func=run)
    return parser


def _non_negative(text):
    value = float(text)
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f'must be a finite number >= 0, got {text!r}')
    return value


def _positive(text):
    value = _non_negative(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text!r}')
    return value


def _slash(topic):
    return topic if topic.startswith('/') else '/' + topic


def message_class(type_name: str):
    """Return the Python class of ``pkg/msg/Name`` (or ``pkg/Name``); ReplayError if absent."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ReplayError(f'cannot interpret message type {type_name!r}')
    package, kind, name = parts
    try:
        cls = getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise ReplayError(f'message type {type_name} is not available here (is {package} '
                          'installed and on AMENT_PREFIX_PATH / PYTHONPATH?)') from None
    return cls


def parse_remaps(remaps) -> dict:
    """``['OLD:=NEW', ...]`` -> ``{'/OLD': '/NEW'}``; ReplayError on a malformed rule."""
    out = {}
    for rule in remaps:
        old, sep, new = rule.partition(':=')
        if not sep or not old.strip() or not new.strip():
            raise ReplayError(f'--remap expects OLD:=NEW, got {rule!r}')
        out[_slash(old.strip())] = _slash(new.strip())
    return out


class Plan:
    """What to replay: topics (with types, QoS, output names), window, bag time range."""

    def __init__(self, args):
        try:
            summary = bag_summary(args.bag)
        except BagReadError as err:
            raise ReplayError(str(err)) from None
        self.path = summary.path
        self.warnings = list(summary.warnings)
        by_name = {_slash(t.name): t for t in summary.topics}
        if args.topics:
            wanted = [_slash(t) for t in args.topics]
            missing = sorted(set(wanted) - set(by_name))
            if missing:
                raise ReplayError(f'topic(s) {", ".join(missing)} not in the bag; available: '
                                  f'{", ".join(sorted(by_name))}')
            names = sorted(set(wanted))
        else:
            names = sorted(by_name)
        remaps = parse_remaps(args.remap)
        unknown = sorted(set(remaps) - set(names))
        if unknown:
            raise ReplayError(f'--remap of topic(s) not replayed: {", ".join(unknown)}')
        self.topics = {}
        for name in names:
            topic = by_name[name]
            settings, warning = recorded_qos(topic.offered_qos_profiles)
            if warning:
                self.warnings.append(f'{name}: {warning}')
            self.topics[name] = {'type': topic.type_name, 'qos': settings,
                                 'output': remaps.get(name, name),
                                 'count': topic.message_count}
        self.wait_topics = self._wait_topics(args)
        self.bag_start_ns = summary.start_ns
        self.window_start_ns = summary.start_ns + int(round(args.start * 1e9))
        self.window_end_ns = (summary.end_ns if args.duration is None
                              else self.window_start_ns + int(round(args.duration * 1e9)))
        self.window_end_ns = min(self.window_end_ns, summary.end_ns)
        if not summary.message_count or self.window_start_ns > self.window_end_ns:
            raise ReplayError(f'no messages to replay in {self.path} (bag '
                              f'{summary.duration_ns / 1e9:.3f} s long, --start {args.start:g})')

    def _wait_topics(self, args):
        """Bag names (or '/clock') of the topics to wait for; None: do not wait."""
        if args.wait_for_subscribers is None:
            return None
        if not args.wait_for_subscribers:
            return list(self.topics) + (['/clock'] if args.clock is not None else [])
        by_output = {topic['output']: name for name, topic in self.topics.items()}
        out = []
        for topic in map(_slash, args.wait_for_subscribers):
            if topic == '/clock' and args.clock is not None:
                out.append(topic)
            elif topic in self.topics or topic in by_output:
                out.append(by_output.get(topic, topic))
            else:
                raise ReplayError(f'--wait-for-subscribers: {topic} is not replayed')
        return out

    @property
    def window_s(self) -> float:
        """Length of the replayed window [s of bag time]."""
        return (self.window_end_ns - self.window_start_ns) / 1e9

    def messages(self):
        """(topic, log_time_ns, cdr) of the selected topics inside the window, in log time."""
        for topic, _type, t_ns, data in iter_bag(self.path, list(self.topics)):
            if t_ns < self.window_start_ns:
                continue
            if t_ns > self.window_end_ns:
                break
            yield _slash(topic), t_ns, data


class Player:
    """Publish a :class:`Plan` paced on a monotonic clock; stops when ``stop`` is set."""

    def __init__(self, node, plan, args, stop):
        from rosgraph_msgs.msg import Clock

        self.node, self.plan, self.args, self.stop = node, plan, args, stop
        self.publishers = {}
        for name, topic in plan.topics.items():
            cls = message_class(topic['type'])
            self.publishers[name] = node.create_publisher(cls, topic['output'],
                                                          qos_profile(topic['qos']))
        self.clock_pub = None
        if args.clock is not None:
            self.clock_pub = node.create_publisher(Clock, '/clock', 10)
            self._clock_cls = Clock
        self.published = 0
        self.clock_published = 0
        self.loops = 0
        self.bag_now_ns = plan.window_start_ns
        self._last_progress = time.monotonic()

    def waited_publishers(self):
        """Return the publishers of ``plan.wait_topics``."""
        return [self.clock_pub if name == '/clock' else self.publishers[name]
                for name in self.plan.wait_topics]

    def wait_for_subscribers(self, publishers):
        """Block until each of `publishers` has a subscriber (or ``stop``)."""
        while not self.stop.is_set():
            if all(p.get_subscription_count() > 0 for p in publishers):
                return
            self.stop.wait(0.05)

    def _pace(self, t_ns, wall0, bag0_ns):
        """Sleep until bag time `t_ns` is due; False if stopped meanwhile."""
        if self.args.rate > 0.0:
            due = wall0 + (t_ns - bag0_ns) / 1e9 / self.args.rate
            delay = due - time.monotonic()
            if delay > 0.0 and self.stop.wait(delay):
                return False
        return not self.stop.is_set()

    def _publish_clock(self, t_ns):
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
        self.clock_pub.publish(msg)
        self.clock_published += 1

    def play_once(self):
        """One pass over the window; False if stopped."""
        plan = self.plan
        wall0, bag0 = time.monotonic(), plan.window_start_ns
        clock_hz = self.args.clock
        period_ns = int(round(1e9 / clock_hz)) if clock_hz else 0
        next_clock = bag0
        for topic, t_ns, data in plan.messages():
            if self.clock_pub is not None and period_ns:
                while next_clock <= t_ns:
                    if not self._pace(next_clock, wall0, bag0):
                        return False
                    self._publish_clock(next_clock)
                    next_clock += period_ns
            if not self._pace(t_ns, wall0, bag0):
                return False
            if self.clock_pub is not None and not period_ns:
                self._publish_clock(t_ns)
            self.publishers[topic].publish(data)
            self.published += 1
            self.bag_now_ns = t_ns
            self._progress()
        self.loops += 1
        return not self.stop.is_set()

    def _progress(self):
        now = time.monotonic()
        if self.args.quiet or now - self._last_progress < PROGRESS_PERIOD_S:
            return
        self._last_progress = now
        t = (self.bag_now_ns - self.plan.window_start_ns) / 1e9
        loop = f', loop {self.loops + 1}' if self.args.loop else ''
        print(f'replay: {t:8.2f} / {self.plan.window_s:.2f} s of bag time{loop}, '
              f'{self.published} messages published', file=sys.stderr, flush=True)

    def flush(self, timeout_s=1.0):
        """Give reliable subscribers a chance to receive the last messages."""
        from rclpy.duration import Duration

        for name, pub in self.publishers.items():
            if self.plan.topics[name]['qos']['reliability'] == 'reliable':
                pub.wait_for_all_acked(Duration(seconds=timeout_s))
        time.sleep(0.1)


def _describe(plan, args) -> str:
    rate = 'as fast as possible' if args.rate == 0 else f'{args.rate:g}x real time'
    clock = ('' if args.clock is None else
             '; /clock before every message' if args.clock == 0 else
             f'; /clock at {args.clock:g} Hz of bag time')
    count = sum(t['count'] for t in plan.topics.values())
    lines = [f'replay: {plan.path}: {len(plan.topics)} topic(s), {count} messages in the bag, '
             f'window {plan.window_s:.3f} s; {rate}{clock}{"; looping" if args.loop else ""}']
    for name, topic in plan.topics.items():
        q = topic['qos']
        depth = 'keep_all' if q['history'] == 'keep_all' else f'depth {q["depth"]}'
        out = f' -> {topic["output"]}' if topic['output'] != name else ''
        lines.append(f'  {name}{out} [{topic["type"]}] {q["reliability"]}, {q["durability"]}, '
                     f'{depth}')
    return '\n'.join(lines)


def run(args) -> int:
    """Run ``insalign replay``; exit code."""
    stop = threading.Event()
    received = []

    def on_signal(signum, _frame):
        received.append(signal.Signals(signum).name)
        stop.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _run(args, stop, received)
    except ReplayError as err:
        print(f'insalign replay: error: {err}', file=sys.stderr)
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _run(args, stop, received) -> int:
    plan = Plan(args)
    for warning in plan.warnings:
        print(f'replay: warning: {warning}', file=sys.stderr)
    if not args.quiet:
        print(_describe(plan, args), file=sys.stderr, flush=True)
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    started = time.monotonic()
    try:
        node = rclpy.create_node(f'{NODE_NAME}_{os.getpid()}', context=context,
                                 start_parameter_services=False)
        player = Player(node, plan, args, stop)
        if plan.wait_topics is not None:
            publishers = player.waited_publishers()
            if not args.quiet:
                print('replay: waiting for subscribers on '
                      + ', '.join(p.topic_name for p in publishers), file=sys.stderr, flush=True)
            player.wait_for_subscribers(publishers)
        if args.delay and not stop.is_set():
            stop.wait(args.delay)
        started = time.monotonic()
        try:
            while not stop.is_set():
                if not player.play_once() or not args.loop:
                    break
        except BagReadError as err:
            raise ReplayError(str(err)) from None
        if not stop.is_set():
            player.flush()
        elapsed = time.monotonic() - started
        clock = f' (+ {player.clock_published} on /clock)' if player.clock_pub else ''
        loops = f' in {player.loops} loop(s),' if args.loop else ' in'
        how = f'stopped by {received[0]}' if received else 'done'
        print(f'replay: {how}: {player.published} messages published{clock}{loops} '
              f'{elapsed:.2f} s', flush=True)
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def main(argv=None) -> int:
    """``python -m insalign_ros.cli.replay``: same as ``insalign replay``."""
    from insalign_ros.cli.main import main as cli_main

    return cli_main(['replay'] + list(sys.argv[1:] if argv is None else argv))


if __name__ == '__main__':
    sys.exit(main())
