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
"""Bags written by ``insalign sim``, read back with rosbags (an independent reader)."""

import json
import math
import pathlib

import numpy as np
import pytest

pytest.importorskip('rclpy')
rosbags_highlevel = pytest.importorskip('rosbags.highlevel')
rosbags_typesys = pytest.importorskip('rosbags.typesys')

from insalign_ros.cli.main import main  # noqa: E402
from insalign_ros.core.nav import earth, frames, units  # noqa: E402
from insalign_ros.options import sim as sim_config  # noqa: E402

ARGV = ['--duration', '20', '--rate', '100', '--roll-deg', '10', '--pitch-deg', '-5',
        '--heading-deg', '137', '--latitude-deg', '30', '--height-m', '120', '--seed', '7']
CONFIG = {'duration_s': 20.0, 'rate_hz': 100.0, 'roll_deg': 10.0, 'pitch_deg': -5.0,
          'heading_deg': 137.0, 'latitude_deg': 30.0, 'height_m': 120.0, 'seed': 7}


def read_bag(path):
    """{topic: (msgtype, [(log_time_ns, message)])} read with rosbags."""
    typestore = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
    out = {}
    with rosbags_highlevel.AnyReader([pathlib.Path(path)], default_typestore=typestore) as reader:
        for connection in reader.connections:
            out[connection.topic] = (connection.msgtype, [], connection)
        for connection, t_ns, raw in reader.messages():
            msg = reader.typestore.deserialize_cdr(raw, connection.msgtype)
            out[connection.topic][1].append((t_ns, msg))
    return out


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('sim') / 'sim.mcap'
    assert main(['sim', '--output', str(path)] + ARGV) == 0
    return path, read_bag(path)


@pytest.fixture(scope='module')
def expected():
    config = sim_config.SimConfig('cli', **CONFIG).validate()
    simulator = config.simulator()
    return config, simulator, simulator.next_block(2000)


def test_imu_values_are_the_simulation(bag, expected):
    _, topics = bag
    config, _, data = expected
    msgtype, msgs, _ = topics['/imu/data_raw']
    assert msgtype == 'sensor_msgs/msg/Imu' and len(msgs) == 2000
    accel = np.array([[m.linear_acceleration.x, m.linear_acceleration.y,
                       m.linear_acceleration.z] for _, m in msgs])
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for _, m in msgs])
    np.testing.assert_array_equal(accel, frames.flu_from_frd(data.f_b))
    np.testing.assert_array_equal(gyro, frames.flu_from_frd(data.omega_ib_b))
    stamps = np.array([m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for _, m in msgs])
    np.testing.assert_array_equal(stamps, 1_700_000_000 * 10 ** 9 + np.arange(2000) * 10 ** 7)
    np.testing.assert_array_equal([t for t, _ in msgs], stamps)  # log time = stamp


def test_rep145_fields(bag, expected):
    _, topics = bag
    _, _, data = expected
    _, msgs, connection = topics['/imu/data_raw']
    accel_var = (0.06 / 60.0 * 10.0) ** 2  # (VRW sqrt(rate))^2, paper grade at 100 Hz
    gyro_var = (0.01 * units.DEG_PER_SQRT_HOUR * 10.0) ** 2
    assert accel_var == pytest.approx(data.accel_noise_sd ** 2)
    for _, m in msgs[::250]:
        assert m.header.frame_id == 'imu_link'
        assert m.orientation_covariance[0] == -1.0
        assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == (
            0.0, 0.0, 0.0, 1.0)
        np.testing.assert_allclose(np.reshape(m.linear_acceleration_covariance, (3, 3)),
                                   np.eye(3) * accel_var, rtol=1e-12, atol=0)
        np.testing.assert_allclose(np.reshape(m.angular_velocity_covariance, (3, 3)),
                                   np.eye(3) * gyro_var, rtol=1e-12, atol=0)
    qos = connection.ext.offered_qos_profiles[0]
    assert qos.reliability.name == 'BEST_EFFORT' and qos.durability.name == 'VOLATILE'


def test_mean_matches_closed_form_in_flu(bag):
    _, topics = bag
    _, msgs, _ = topics['/imu/data_raw']
    accel = np.array([[m.linear_acceleration.x, m.linear_acceleration.y,
                       m.linear_acceleration.z] for _, m in msgs])
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for _, m in msgs])
    lat = math.radians(30.0)
    rot_enu_flu = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(
        *np.radians([10.0, -5.0, 137.0])))
    g = earth.normal_gravity(lat, 120.0)
    omega_enu = earth.OMEGA_IE * np.array([0.0, math.cos(lat), math.sin(lat)])
    f_expected = rot_enu_flu.inv().apply([0.0, 0.0, g])  # reaction to gravity, ENU up
    w_expected = rot_enu_flu.inv().apply(omega_enu)
    n = len(accel)
    f_bound = 5 * math.hypot(100 * units.MICRO_G, 0.01 / math.sqrt(n))
    w_bound = 5 * math.hypot(0.01 * units.DEG_PER_HOUR, 2.9e-5 / math.sqrt(n))
    np.testing.assert_array_less(np.abs(accel.mean(axis=0) - f_expected), f_bound)
    np.testing.assert_array_less(np.abs(gyro.mean(axis=0) - w_expected), w_bound)


def test_truth_topics(bag, expected):
    _, topics = bag
    config, simulator, data = expected
    types = {name: value[0] for name, value in topics.items()}
    assert types == {'/imu/data_raw': 'sensor_msgs/msg/Imu',
                     '/imu/truth/orientation': 'geometry_msgs/msg/QuaternionStamped',
                     '/imu/truth/accel_bias': 'geometry_msgs/msg/Vector3Stamped',
                     '/imu/truth/gyro_bias': 'geometry_msgs/msg/Vector3Stamped',
                     '/imu/truth/config': 'std_msgs/msg/String'}
    q_expected = frames.rot_enu_flu_from_rot_nb(
        frames.rot_nb_from_rph(*np.radians([10.0, -5.0, 137.0]))).as_quat()
    orientation = topics['/imu/truth/orientation'][1]
    assert len(orientation) == 20
    for t, m in orientation:
        q = np.array([m.quaternion.x, m.quaternion.y, m.quaternion.z, m.quaternion.w])
        assert abs(np.dot(q, q_expected)) == pytest.approx(1.0, abs=1e-12)
        assert m.header.frame_id == 'imu_link'
    accel_bias = topics['/imu/truth/accel_bias'][1]
    gyro_bias = topics['/imu/truth/gyro_bias'][1]
    assert [t for t, _ in accel_bias] == [1_700_000_000 * 10 ** 9 + k * 10 ** 9
                                          for k in range(20)]
    for k, ((_, a), (_, g)) in enumerate(zip(accel_bias, gyro_bias)):
        np.testing.assert_array_equal([a.vector.x, a.vector.y, a.vector.z],
                                      frames.flu_from_frd(data.accel_bias_b[100 * k]))
        np.testing.assert_array_equal([g.vector.x, g.vector.y, g.vector.z],
                                      frames.flu_from_frd(data.gyro_bias_b[100 * k]))
    (t0, config_msg), = topics['/imu/truth/config'][1]
    truth = json.loads(config_msg.data)
    assert t0 == 1_700_000_000 * 10 ** 9
    assert truth['seed'] == 7 and truth['grade'] == 'paper' and truth['rate_hz'] == 100.0
    assert truth['site'] == {'latitude_deg': 30.0, 'longitude_deg': 0.0, 'height_m': 120.0}
    assert truth['attitude'] == {'roll_deg': 10.0, 'pitch_deg': -5.0, 'heading_deg': 137.0}
    assert truth['errors'] == {'accel_bias_ug': 100.0, 'accel_vrw_mps_sqrth': 0.06,
                               'gyro_bias_dph': 0.01, 'gyro_arw_dpsh': 0.01,
                               'accel_bias_instability_ug': 0.0,
                               'gyro_bias_instability_dph': 0.0,
                               'bias_correlation_time_s': 3600.0}
    assert truth['disturbances']['sway_roll_deg'] == 0.0
    np.testing.assert_allclose(truth['turn_on_bias_flu']['accel_mps2'],
                               frames.flu_from_frd(simulator.accel_turn_on_bias_b))


def test_project_reader_agrees(bag, expected):
    from insalign_ros.bag.reader import read_imu
    path, _ = bag
    _, _, data = expected
    arrays, report = read_imu(path)
    assert report.message_count == 2000
    np.testing.assert_array_equal(arrays['linear_acceleration'], frames.flu_from_frd(data.f_b))
    np.testing.assert_array_equal(arrays['angular_velocity'],
                                  frames.flu_from_frd(data.omega_ib_b))


def test_same_seed_same_bytes(tmp_path):
    argv = ['--duration', '30', '--grade', 'tactical', '--sway-roll-deg', '1',
            '--vibration-accel-random-mps2', '0.01', '--seed', '3']
    (tmp_path / 'a').mkdir()
    (tmp_path / 'b').mkdir()
    paths = [tmp_path / d / 'x.mcap' for d in ('a', 'b')]
    for path in paths:
        assert main(['sim', '--output', str(path)] + argv) == 0
    assert paths[0].read_bytes() == paths[1].read_bytes()
    other = tmp_path / 'b' / 'y.mcap'
    assert main(['sim', '--output', str(other)] + argv[:-1] + ['4']) == 0
    assert other.read_bytes() != paths[0].read_bytes()


@pytest.mark.parametrize('args,needle', [
    (['--rate', '-5'], '--rate-hz'),
    (['--latitude-deg', '95'], '--latitude-deg'),
    (['--roll-deg', 'nan'], '--roll-deg'),
    (['--grade', 'consumer'], '--grade'),
    (['--duration', '0'], '--duration-s'),
])
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, args, needle):
    path = tmp_path / 'bad.mcap'
    assert main(['sim', '--output', str(path)] + args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and needle in err and 'Traceback' not in err
    assert not path.exists()


def test_existing_output_needs_overwrite(tmp_path, capsys):
    path = tmp_path / 'x.mcap'
    path.write_bytes(b'keep')
    assert main(['sim', '--output', str(path), '--duration', '1']) == 2
    assert path.read_bytes() == b'keep'
    assert 'exists' in capsys.readouterr().err
    assert main(['sim', '--output', str(path), '--duration', '1', '--overwrite']) == 0
    assert path.stat().st_size > 4


def _regenerate_lines():
    script = pathlib.Path(__file__).resolve().parents[2] / 'bags' / 'regenerate.sh'
    lines = [line.split()[1:] for line in script.read_text().splitlines()
             if line.startswith('sim_bag ')]
    assert len(lines) >= 2
    return lines


def _contents(path):
    """Every message of a bag as (topic, log time, raw CDR), read with rosbags."""
    with rosbags_highlevel.AnyReader([pathlib.Path(path)]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize('line', _regenerate_lines(), ids=lambda line: line[0])
def test_sample_bags_are_what_regenerate_sh_makes(tmp_path, line):
    name, *args = line
    shipped = pathlib.Path(__file__).resolve().parents[2] / 'bags' / name
    assert shipped.stat().st_size < 3_000_000
    fresh = tmp_path / name
    assert main(['sim', '--output', str(fresh)] + args) == 0
    # The messages, not the container bytes: a change in the MCAP layout alone is no reason to
    # regenerate, a change in the simulated data is (run bags/regenerate.sh).
    assert _contents(fresh) == _contents(shipped)
