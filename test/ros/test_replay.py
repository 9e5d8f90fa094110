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
"""``insalign replay`` in a subprocess, received by subscribers in the test process."""

import re
import signal
import sys
import time

import pytest

pytest.importorskip('rclpy')

from geometry_msgs.msg import QuaternionStamped  # noqa: E402, I100
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from insalign_ros.bag.reader import iter_bag, read_imu  # noqa: E402
from insalign_ros.cli import main as cli  # noqa: E402
from insalign_ros.cli import replay  # noqa: E402
from insalign_ros.tools import ros_process  # noqa: E402

IMU = '/imu/data_raw'
ORIENTATION = '/imu/truth/orientation'
CONFIG = '/imu/truth/config'
BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RUN_TIMEOUT_S = 30.0


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """Simulate 5 s of a 100 Hz IMU: 500 Imu, 5 x 3 truth and 1 config messages."""
    path = tmp_path_factory.mktemp('replay') / 'sim5.mcap'
    assert cli.main(['sim', '-o', str(path), '--duration-s', '5', '--seed', '7',
                     '--heading-deg', '137', '--latitude-deg', '35.7']) == 0
    return path


def start_replay(*args):
    """``python -m insalign_ros.cli.main replay ...`` in the test's ROS domain."""
    cmd = [sys.executable, '-m', 'insalign_ros.cli.main', 'replay', *map(str, args)]
    return ros_process.RosProcess(cmd, env=ros_process.ros_environment(), label='replay')


def collect(graph, msg_type, topic, qos, raw=False):
    """Subscribe; the returned list receives ``(monotonic time, message or bytes)``."""
    received = []
    graph.node.create_subscription(msg_type, topic,
                                   lambda m: received.append((time.monotonic(), m)), qos,
                                   raw=raw)
    return received


def finish(graph, process, timeout_s=RUN_TIMEOUT_S):
    """Spin until the replay exits (then a little longer); return its exit code."""
    assert graph.spin_until(lambda: not process.running(), timeout_s), 'replay did not end'
    graph.spin_for(0.3)
    code = process.wait(5.0)
    assert code == 0, process.stderr
    return code


def published_count(stdout):
    match = re.search(r'(\d+) messages published', stdout)
    assert match, stdout
    return int(match.group(1))


def test_all_messages_byte_equal_best_effort_and_paced(graph, bag):
    expected = [data for topic, _, _, data in iter_bag(bag, [IMU])]
    raw = collect(graph, Imu, IMU, BEST_EFFORT, raw=True)
    reliable_on_best_effort = collect(graph, Imu, IMU, RELIABLE)
    orientation = collect(graph, QuaternionStamped, ORIENTATION, RELIABLE)
    process = start_replay(bag, '--rate', '5', '--topics', IMU, ORIENTATION,
                           '--wait-for-subscribers')
    finish(graph, process)
    assert published_count(process.stdout) == len(expected) + 5
    assert len(raw) == len(expected) == 500
    assert [bytes(m) for _, m in raw] == expected
    assert not reliable_on_best_effort  # the recorded QoS is best effort: no match
    assert len(orientation) == 5
    # values: the decoded messages equal the bag's arrays
    arrays, _ = read_imu(bag)
    first = deserialize_message(raw[0][1], Imu)
    assert first.linear_acceleration.z == arrays['linear_acceleration'][0][2]
    assert first.angular_velocity.x == arrays['angular_velocity'][0][0]
    # pacing: 4.99 s of bag time at 5x
    span = raw[-1][0] - raw[0][0]
    assert span == pytest.approx(4.99 / 5.0, rel=0.5)
    assert 'best_effort, volatile' in process.stderr


def test_clock_and_window(graph, bag):
    arrays, _ = read_imu(bag)
    t0 = int(arrays['log_time_ns'][0])
    lo, hi = t0 + 1_000_000_000, t0 + 3_000_000_000
    window = [t for t in arrays['log_time_ns'].tolist() if lo <= t <= hi]
    imu = collect(graph, Imu, IMU, BEST_EFFORT)
    clock = collect(graph, Clock, '/clock', RELIABLE)
    process = start_replay(bag, '--rate', '4', '--clock', '--topics', IMU, '--start', '1',
                           '--duration', '2', '--wait-for-subscribers', '--delay', '0.3')
    finish(graph, process)
    assert len(imu) == len(window) == 201
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for _, m in imu]
    assert stamps == window  # header stamps untouched (sim: stamp = log time)
    ticks = [m.clock.sec * 10 ** 9 + m.clock.nanosec for _, m in clock]
    assert ticks[0] == lo and ticks[-1] == hi
    assert len(ticks) == 201  # 100 Hz of bag time over 2 s
    assert all(b > a for a, b in zip(ticks, ticks[1:]))


def test_clock_per_message_and_transient_local_late_joiner(graph, bag):
    clock = collect(graph, Clock, '/clock', RELIABLE)
    process = start_replay(bag, '--rate', '2', '--clock', '0', '--topics', CONFIG, IMU,
                           '--wait-for-subscribers', '/clock')
    assert graph.spin_until(lambda: len(clock) > 50, RUN_TIMEOUT_S), (
        len(clock), process.returncode, process.stdout, process.stderr)
    # The config message went out at the start; a late transient-local subscriber gets it.
    config = collect(graph, String, CONFIG, LATCHED)
    assert graph.spin_until(lambda: config, 5.0)
    assert '"seed": 7' in config[0][1].data
    finish(graph, process)
    assert len(clock) <= published_count(process.stdout)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_loop_until_signal_exits_zero(graph, bag, sig):
    orientation = collect(graph, QuaternionStamped, ORIENTATION, RELIABLE)
    process = start_replay(bag, '--rate', '25', '--loop', '--topics', ORIENTATION,
                           '--wait-for-subscribers', '--delay', '0')
    assert graph.spin_until(lambda: len(orientation) >= 12, RUN_TIMEOUT_S), process.stderr
    stamps = [m.header.stamp.sec for _, m in orientation]
    assert any(b < a for a, b in zip(stamps, stamps[1:]))  # time went back: looped
    assert process.stop(sig, timeout_s=10.0) == 0, process.stderr
    name = signal.Signals(sig).name
    assert re.search(rf'stopped by {name}: \d+ messages published', process.stdout)
    assert published_count(process.stdout) >= len(orientation)


def test_remap(graph, bag):
    remapped = collect(graph, QuaternionStamped, '/replayed/orientation', RELIABLE)
    process = start_replay(bag, '--rate', '0', '--topics', ORIENTATION, '--remap',
                           f'{ORIENTATION}:=replayed/orientation', '--wait-for-subscribers',
                           '--delay', '0')
    finish(graph, process)
    assert len(remapped) == 5
    assert '-> /replayed/orientation' in process.stderr


@pytest.mark.parametrize('extra, text', [
    (['--topics', '/nope'], 'topic(s) /nope not in the bag'),
    (['--remap', '/imu/data_raw=/x'], '--remap expects OLD:=NEW'),
    (['--remap', '/nope:=/x'], '--remap of topic(s) not replayed: /nope'),
    (['--start', '100'], 'no messages to replay'),
    (['--wait-for-subscribers', '/nope'], '--wait-for-subscribers: /nope is not replayed'),
])
def test_bad_arguments_one_line_exit_1(bag, capsys, extra, text):
    assert cli.main(['replay', str(bag), *extra]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('insalign replay: error: ') and text in err[0]


def test_corrupt_and_missing_bag_exit_1(tmp_path, capsys):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'not an mcap file at all')
    for path in (bad, tmp_path / 'missing.mcap'):
        assert cli.main(['replay', str(path)]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith('insalign replay: error: '), err


def test_rate_must_not_be_negative(bag, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(['replay', str(bag), '--rate', '-1'])
    assert exc.value.code == 2


def _yaml(**profile):
    base = {'history': 'unknown', 'depth': 0, 'reliability': 'reliable',
            'durability': 'volatile'}
    base.update(profile)
    return '- ' + '\n  '.join(f'{k}: {v}' for k, v in base.items())


@pytest.mark.parametrize('text, expected, warns', [
    (_yaml(reliability='best_effort'),
     {'reliability': 'best_effort', 'durability': 'volatile', 'depth': 100}, False),
    (_yaml(durability='transient_local', history='keep_last', depth=5),
     {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 5}, False),
    # bag metadata version <= 8: integer policies (rmw enums)
    (_yaml(reliability=2, durability=1, history=1, depth=7),
     {'reliability': 'best_effort', 'durability': 'transient_local', 'depth': 7}, False),
    (_yaml(history='keep_all'), {'reliability': 'reliable', 'history': 'keep_all'}, False),
    (_yaml() + '\n' + _yaml(reliability='best_effort'),
     {'reliability': 'reliable', 'durability': 'volatile', 'depth': 100}, True),
    ('', {'reliability': 'reliable', 'durability': 'volatile', 'depth': 100}, True),
    ('[]', {'reliability': 'reliable', 'durability': 'volatile', 'depth': 100}, True),
    (': not yaml [', {'reliability': 'reliable', 'depth': 100}, True),
])
def test_recorded_qos(text, expected, warns):
    settings, warning = replay.recorded_qos(text)
    assert {k: settings[k] for k in expected} == expected
    assert bool(warning) == warns


def test_message_class():
    assert replay.message_class('sensor_msgs/msg/Imu') is Imu
    assert replay.message_class('std_msgs/String') is String
    with pytest.raises(replay.ReplayError, match='not available'):
        replay.message_class('no_such_pkg/msg/Thing')
