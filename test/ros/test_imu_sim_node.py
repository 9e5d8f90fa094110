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
"""The imu_sim node across processes: rate, values, parameters, /clock, clean shutdown."""

import json
import math
import signal
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')

from geometry_msgs.msg import QuaternionStamped  # noqa: E402, I100
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from insalign_ros.core.nav import earth, units  # noqa: E402
from insalign_ros.core.sim import presets  # noqa: E402

MODULE = 'sim_node.imu_sim_node'
# Sensor-data QoS (best effort, volatile) with a deeper queue, so that the test never drops.
SENSOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
FIRST_MESSAGE_TIMEOUT_S = 30.0


def collect(graph, msg_type, topic, qos=SENSOR_QOS):
    """Subscribe and return the list that receives (wall time [s], message)."""
    received = []
    graph.node.create_subscription(msg_type, topic,
                                   lambda m: received.append((time.monotonic(), m)), qos)
    return received


def rate_against_wall(wall_s, values, nominal, edge_s=0.5):
    """
    Rate of `values` (a count, or simulated time [s]) per second of reception time `wall_s`.

    Load only ever delays a message (the publisher's tick or the test's spin comes late), so
    in the first and in the last `edge_s` of the record the message that arrived earliest for
    its value (at the `nominal` rate) lies on the publisher's clock, plus the smallest DDS
    latency (~0.5 ms). The slope between these two is the rate; a count over a wall-clock
    window instead is off by every late message at its edges (10 % for 0.2 s of 2 s).
    """
    wall_s, values = np.asarray(wall_s, float), np.asarray(values, float)
    lag = wall_s - (values - values[0]) / nominal
    first = np.flatnonzero(wall_s <= wall_s[0] + edge_s)
    last = np.flatnonzero(wall_s >= wall_s[-1] - edge_s)
    a, b = first[np.argmin(lag[first])], last[np.argmin(lag[last])]
    return (values[b] - values[a]) / (wall_s[b] - wall_s[a])


def wait_first(graph, received, process):
    assert graph.spin_until(lambda: received or process.proc.poll() is not None,
                            FIRST_MESSAGE_TIMEOUT_S), 'no message from imu_sim'
    assert received, f'imu_sim exited early: {process.wait(5)} {process.stderr}'


def test_publishes_at_rate_with_rep145_values(graph, start_node):
    rate = 200.0
    received = collect(graph, Imu, '/imu/data_raw')
    sim = start_node(MODULE, f'rate_hz:={rate}')
    wait_first(graph, received, sim)
    graph.spin_for(0.3)
    start = len(received)
    graph.spin_for(2.0)
    stamps = np.array([m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
                       for _, m in received])
    assert np.median(np.diff(stamps)) == 5_000_000  # 1 / rate_hz exactly
    # Messages received per wall second
    wall = [t for t, _ in received[start:]]
    assert len(wall) >= 0.5 * rate * 2.0  # even a loaded machine delivers most of 2 s
    assert rate_against_wall(wall, np.arange(len(wall)), rate) == pytest.approx(rate, rel=0.10)
    msgs = [m for _, m in received]
    accel = np.array([[m.linear_acceleration.x, m.linear_acceleration.y,
                       m.linear_acceleration.z] for m in msgs])
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for m in msgs])
    lat = math.radians(45.0)
    n = len(msgs)
    accel_sd = 0.06 / 60.0 * math.sqrt(rate)
    gyro_sd = 0.01 * units.DEG_PER_SQRT_HOUR * math.sqrt(rate)
    # Level, facing north, FLU: specific force (0, 0, +g), rate (W cos L, 0, W sin L).
    f_expected = [0.0, 0.0, earth.normal_gravity(lat, 0.0)]
    w_expected = [earth.OMEGA_IE * math.cos(lat), 0.0, earth.OMEGA_IE * math.sin(lat)]
    f_bound = 5 * math.hypot(100 * units.MICRO_G, accel_sd / math.sqrt(n))
    w_bound = 5 * math.hypot(0.01 * units.DEG_PER_HOUR, gyro_sd / math.sqrt(n))
    np.testing.assert_array_less(np.abs(accel.mean(axis=0) - f_expected), f_bound)
    np.testing.assert_array_less(np.abs(gyro.mean(axis=0) - w_expected), w_bound)
    m = msgs[-1]
    assert m.header.frame_id == 'imu_link'
    assert m.orientation_covariance[0] == -1.0
    np.testing.assert_allclose(np.reshape(m.linear_acceleration_covariance, (3, 3)),
                               np.eye(3) * accel_sd ** 2, rtol=1e-12)
    np.testing.assert_allclose(np.reshape(m.angular_velocity_covariance, (3, 3)),
                               np.eye(3) * gyro_sd ** 2, rtol=1e-12)
    assert sim.stop(signal.SIGINT) == 0


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_stops_cleanly(graph, start_node, sig):
    received = collect(graph, Imu, '/imu/data_raw')
    sim = start_node(MODULE)
    wait_first(graph, received, sim)
    started = time.monotonic()
    assert sim.stop(sig, timeout_s=10.0) == 0
    assert time.monotonic() - started < 5.0
    assert 'Traceback' not in sim.stderr


# Each case starts a process (~1 s). SimConfig.validate() is the check at start-up and on a
# runtime change: rate 0 and latitude 95 are refused at runtime in the default suite
# (test_runtime_parameter_validation_and_live_change), at start-up in the slow one.
_SAME_CHECK_AT_RUNTIME = [pytest.mark.slow]


@pytest.mark.parametrize('parameter,name', [
    ('rate_hz:=-5.0', 'rate_hz'),
    pytest.param('latitude_deg:=95.0', 'latitude_deg', marks=_SAME_CHECK_AT_RUNTIME),
    ('roll_deg:=.nan', 'roll_deg'),
    pytest.param('rate_hz:=0.0', 'rate_hz', marks=_SAME_CHECK_AT_RUNTIME),
    ('grade:=consumer', 'grade'),
    ('preset:=bmi088', 'preset')])
def test_bad_startup_parameter_exits_nonzero(start_node, parameter, name):
    sim = start_node(MODULE, parameter)
    assert sim.wait(30.0) != 0
    errors = [line for line in sim.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1, sim.stderr
    assert 'invalid parameters' in errors[0] and f'`{name}`' in errors[0]
    assert 'Traceback' not in sim.stderr


def set_parameter(graph, client, name, value):
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    (result,) = graph.call(client, request).results
    return result


def test_runtime_parameter_validation_and_live_change(graph, start_node):
    received = collect(graph, Imu, '/imu/data_raw')
    sim = start_node(MODULE)
    wait_first(graph, received, sim)
    client = graph.node.create_client(SetParameters, f'/{sim.name}/set_parameters')
    for name, value, needle in [('rate_hz', -5.0, 'rate_hz'),
                                ('rate_hz', 0.0, 'rate_hz'),
                                ('latitude_deg', 95.0, 'latitude_deg'),
                                ('heading_deg', float('nan'), 'heading_deg'),
                                ('grade', 'mems', 'read-only')]:
        result = set_parameter(graph, client, name, value)
        assert not result.successful, (name, value)
        assert needle in result.reason, result.reason
    # A valid change applies from the next sample on: now facing east.
    result = set_parameter(graph, client, 'heading_deg', 90.0)
    assert result.successful, result.reason
    graph.spin_for(0.2)
    start = len(received)
    graph.spin_for(1.0)  # the bound below is for the samples received, however many
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for _, m in received[start:]])
    lat = math.radians(45.0)
    bound = 5 * (0.01 * units.DEG_PER_SQRT_HOUR * 10.0 / math.sqrt(len(gyro))
                 + 0.01 * units.DEG_PER_HOUR)
    # FLU facing east: x east (no Earth rate), y north (W cos L), z up (W sin L).
    np.testing.assert_array_less(
        np.abs(gyro.mean(axis=0) - [0.0, earth.OMEGA_IE * math.cos(lat),
                                    earth.OMEGA_IE * math.sin(lat)]), bound)
    assert sim.stop() == 0
    assert 'Traceback' not in sim.stderr


def test_time_scale_clock_and_truth(graph, start_node):
    scale = 10.0
    clocks = collect(graph, Clock, '/clock', 10)
    imu = collect(graph, Imu, '/imu/data_raw')
    config = collect(graph, String, '/imu/truth/config', LATCHED)
    orientation = collect(graph, QuaternionStamped, '/imu/truth/orientation', 10)
    sim = start_node(MODULE, f'time_scale:={scale}', 'publish_clock:=true', 'seed:=5',
                     'heading_deg:=90.0')
    wait_first(graph, clocks, sim)
    graph.spin_for(0.3)
    start, c0 = len(clocks), clocks[-1][1].clock
    graph.spin_for(2.0)
    c1 = clocks[-1][1].clock
    wall = [t for t, _ in clocks[start:]]
    sim_s = [m.clock.sec + m.clock.nanosec * 1e-9 for _, m in clocks[start:]]
    assert len(wall) >= 10  # one /clock per tick (5 ms), at least 10 even when loaded
    assert rate_against_wall(wall, sim_s, scale) == pytest.approx(scale, rel=0.15)
    # Simulated time starts at start_time_s (1.7e9 s by default), not at the wall clock.
    assert 1_700_000_000 <= c0.sec < 1_700_000_000 + 120
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in imu]
    assert stamps and 1_700_000_000 <= min(stamps) and max(stamps) <= c1.sec + 1.0
    assert config, 'no truth config'
    truth = json.loads(config[-1][1].data)
    assert truth['seed'] == 5 and truth['attitude']['heading_deg'] == 90.0
    # 1 Hz of simulated time = ~10 Hz of wall time; facing east is the identity in ENU/FLU.
    assert len(orientation) >= 10
    q = orientation[-1][1].quaternion
    assert (q.x, q.y, q.z, q.w) == pytest.approx((0.0, 0.0, 0.0, 1.0), abs=1e-12)
    assert sim.stop() == 0


def test_preset_publishes_a_real_part(graph, start_node):
    """``preset:=adis16405``: its LSB steps in the data, the part named in the truth."""
    imu = collect(graph, Imu, '/imu/data_raw')
    config = collect(graph, String, '/imu/truth/config', LATCHED)
    sim = start_node(MODULE, 'preset:=adis16405', 'time_scale:=5.0', 'seed:=3')
    wait_first(graph, imu, sim)
    graph.spin_for(1.0)
    assert sim.stop() == 0
    assert 'preset adis16405' in sim.stderr
    rates = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                      for _, m in imu])
    lsb = presets.PRESETS['adis16405'][1].gyro_lsb_radps
    assert len(rates) > 50
    np.testing.assert_allclose(rates / lsb, np.round(rates / lsb), rtol=0, atol=1e-6)
    truth = json.loads(config[-1][1].data)
    assert truth['preset'] == 'adis16405' and 'gyro_offset_frd_radps' in truth['real_errors']


def test_duration_elapses_and_exits_zero(start_node):
    sim = start_node(MODULE, 'duration_s:=1.5', 'time_scale:=3.0')
    assert sim.wait(30.0) == 0
    assert 'stopping' in sim.stderr and '(150 samples)' in sim.stderr
    assert 'Traceback' not in sim.stderr
