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
"""``insalign align``: the offline path, end to end from a simulated bag (issue 3, section 2)."""

import json
import math

import numpy as np
import pytest
from scipy import stats

from insalign_ros.cli.main import main

REQUIRED_KEYS = {
    'roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
    'heading_sigma_deg', 'orientation_enu_xyzw', 'orientation_covariance_enu',
    'accel_bias_mps2', 'accel_bias_sigma_mps2', 'gyro_bias_radps', 'gyro_bias_sigma_radps',
    'phase', 'heading_aided', 'samples', 'duration_s', 'rejected_samples'}


def simulate(path, duration=120, **options):
    argv = ['sim', '--output', str(path), '--duration', str(duration)]
    for key, value in options.items():
        argv += ['--' + key.replace('_', '-'), str(value)]
    assert main(argv) == 0
    return path


def align_json(capsys, *argv):
    capsys.readouterr()
    code = main(['align', *map(str, argv), '--json'])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out.strip().splitlines()[-1]), out.err


def angle_error_deg(estimate, truth):
    return (estimate - truth + 180.0) % 360.0 - 180.0


@pytest.fixture(scope='module')
def paper_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('align') / 'paper.mcap'
    return simulate(path, duration=300, latitude_deg=35.7, roll_deg=2.0, pitch_deg=-3.0,
                    heading_deg=137.0, seed=11)


def test_json_has_every_field_and_rep103_values(paper_bag, capsys):
    result, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7)
    assert REQUIRED_KEYS <= set(result)
    assert result['samples'] == 30000 and result['rejected_samples'] == 0
    assert result['duration_s'] == pytest.approx(299.99, abs=1e-6)
    assert result['phase'] == 'aligned' and result['heading_aided'] is False
    assert 0.0 <= result['heading_deg'] < 360.0
    assert len(result['orientation_enu_xyzw']) == 4
    assert len(result['orientation_covariance_enu']) == 9
    cov = np.array(result['orientation_covariance_enu']).reshape(3, 3)
    np.testing.assert_allclose(cov, cov.T, atol=1e-18)
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    # ENU yaw variance is the heading variance (rotation about z is the same axis, flipped).
    assert math.sqrt(cov[2, 2]) == pytest.approx(math.radians(result['heading_sigma_deg']),
                                                 rel=0.05)
    # The quaternion is REP-103: heading 137 deg is ENU yaw 90 - 137 = -47 deg.
    x, y, z, w = result['orientation_enu_xyzw']
    yaw = math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    assert yaw == pytest.approx(-47.0, abs=0.5)
    for key in ('accel_bias_mps2', 'gyro_bias_radps', 'accel_bias_sigma_mps2'):
        assert len(result[key]) == 3
    # Down accelerometer bias is observable: its sigma fell well below the prior (1 mg).
    assert result['accel_bias_sigma_mps2'][2] < 0.2 * 1e-3


def test_accuracy_matches_the_sigma(paper_bag, capsys):
    result, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7)
    for name, truth in (('roll', 2.0), ('pitch', -3.0), ('heading', 137.0)):
        error = angle_error_deg(result[f'{name}_deg'], truth)
        assert abs(error) < 4.0 * result[f'{name}_sigma_deg'], (name, error)
    assert result['roll_sigma_deg'] == pytest.approx(0.00595, rel=0.05)


def test_known_heading_is_case_2(paper_bag, capsys):
    result, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7, '--heading-deg', 137.05,
                           '--heading-sigma-deg', 0.1)
    assert result['heading_aided'] is True
    # A constant reference error of 0.05 deg stays inside the reported sigma (>= about 0.1).
    assert 0.05 < result['heading_sigma_deg'] < 0.12
    assert abs(angle_error_deg(result['heading_deg'], 137.0)) < 3 * result['heading_sigma_deg']
    white, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7, '--heading-deg', 137.0,
                          '--heading-sigma-deg', 0.1, '--heading-model', 'white')
    assert white['heading_sigma_deg'] < 0.01  # the paper's overconfident white model


def test_attitudes_and_latitudes_are_consistent(tmp_path, capsys):
    """Roll and pitch up to 10 deg, any heading, latitudes to 80 deg: errors match sigmas."""
    cases = [(10.0, -10.0, 0.0, 35.7), (-10.0, 10.0, 90.0, -45.0), (5.0, 8.0, 181.0, 80.0),
             (-7.0, -4.0, 271.0, -80.0), (0.0, 0.0, 359.0, 0.0), (3.0, -9.0, 45.0, 60.0)]
    z = []
    for i, (roll, pitch, heading, latitude) in enumerate(cases):
        bag = simulate(tmp_path / f'case{i}.mcap', duration=180, roll_deg=roll,
                       pitch_deg=pitch, heading_deg=heading, latitude_deg=latitude, seed=100 + i)
        result, _ = align_json(capsys, bag, '--latitude-deg', latitude)
        for name, truth in (('roll', roll), ('pitch', pitch), ('heading', heading)):
            z.append(angle_error_deg(result[f'{name}_deg'], truth) / result[f'{name}_sigma_deg'])
    z = np.array(z)
    assert np.all(np.abs(z) < 4.0), z
    # Sum of squared normalized errors: chi-square with len(z) dof, 99 % two-sided.
    lo, hi = stats.chi2.ppf([0.005, 0.995], z.size)
    assert lo < np.sum(z ** 2) < hi, z


def test_missing_latitude_is_measured_by_a_paper_grade_gyro(paper_bag, capsys):
    # Issue 15: without --latitude-deg a gyro that resolves Earth rate measures it (stated).
    assert main(['align', str(paper_bag), '--json']) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert any('no latitude given' in w for w in summary['warnings'])
    check = summary['earth_check']
    assert abs(check['latitude_gyro_deg'] - 35.7) < 4.0 * check['latitude_gyro_sigma_deg']
    assert abs(summary['latitude_deg'] - 35.7) < 3.0


def test_missing_latitude_is_one_clear_line_for_a_mems_gyro(tmp_path, capsys):
    bag = simulate(tmp_path / 'mems.mcap', duration=30, grade='mems')
    assert main(['align', str(bag)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'latitude_deg' in err[0] and 'cannot resolve Earth rate' in err[0]


@pytest.mark.parametrize('argv, text', [
    (['--latitude-deg', '95'], 'latitude_deg'),
    (['--latitude-deg', 'nan'], 'finite'),
    (['--latitude-deg', '10', '--heading-deg', '10', '--heading-sigma-deg', '0'], 'sigma'),
    (['--latitude-deg', '10', '--heading-model', 'pink'], 'heading_model')])
def test_bad_options_exit_2(paper_bag, capsys, argv, text):
    assert main(['align', str(paper_bag), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0]


def test_unknown_topic(paper_bag, capsys):
    assert main(['align', str(paper_bag), '--latitude-deg', '35.7', '--topic', '/nope']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '/imu/data_raw' in err[0]


def test_corrupt_bag(tmp_path, capsys):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'this is not an mcap file at all' * 10)
    assert main(['align', str(bad), '--latitude-deg', '35.7']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'error' in err[0]
    assert main(['align', str(tmp_path / 'missing.mcap'), '--latitude-deg', '35.7']) == 1


def test_truncated_bag_is_aligned_up_to_the_cut(paper_bag, tmp_path, capsys):
    data = paper_bag.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    result, err = align_json(capsys, cut, '--latitude-deg', 35.7)
    assert 'warning' in err and result['truncated'] is True
    assert 10000 < result['samples'] < 20000
    assert abs(angle_error_deg(result['roll_deg'], 2.0)) < 4 * result['roll_sigma_deg']


def test_too_short_bag(tmp_path, capsys):
    bag = simulate(tmp_path / 'short.mcap', duration=5, latitude_deg=35.7)
    assert main(['align', str(bag), '--latitude-deg', '35.7']) == 1
    assert 'coarse alignment' in capsys.readouterr().err


def test_output_bag_holds_the_node_topics(paper_bag, tmp_path, capsys):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    out = tmp_path / 'out.mcap'
    result, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7, '--output', out)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([out], default_typestore=typestore) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert set(topics) == {'/imu/data', '/fine_alignment/status'}
        # 10 s of coarse alignment, then imu/data from the first fine solution (t = 11 s) on;
        # the status comes once per completed 1 s filter interval.
        assert topics['/imu/data'].msgcount == 30000 - 1100
        assert topics['/fine_alignment/status'].msgcount == 289
        last = None
        for connection, _, raw in reader.messages(connections=[topics['/imu/data']]):
            last = reader.deserialize(raw, connection.msgtype)
    q = [last.orientation.x, last.orientation.y, last.orientation.z, last.orientation.w]
    np.testing.assert_allclose(q, result['orientation_enu_xyzw'], atol=1e-12)
    np.testing.assert_allclose(last.orientation_covariance,
                               result['orientation_covariance_enu'], rtol=1e-9, atol=1e-20)
    assert last.header.frame_id == 'imu_link'


def test_output_in_ned_world_frame(paper_bag, tmp_path, capsys):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    from scipy.spatial.transform import Rotation

    from insalign_ros.core.nav import frames
    out = tmp_path / 'ned.mcap'
    result, _ = align_json(capsys, paper_bag, '--latitude-deg', 35.7, '--output', out,
                           '--world-frame', 'ned')
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        imu = [c for c in reader.connections if c.topic == '/imu/data'][0]
        for connection, _, raw in reader.messages(connections=[imu]):
            last = reader.deserialize(raw, connection.msgtype)
    assert last.header.frame_id == 'imu_link_ned'
    assert last.linear_acceleration.z == pytest.approx(-9.8, abs=0.05)  # FRD: z down
    q_ned = [last.orientation.x, last.orientation.y, last.orientation.z, last.orientation.w]
    rot_enu = frames.rot_enu_flu_from_rot_nb(Rotation.from_quat(q_ned))
    q = rot_enu.as_quat()
    q = -q if q[3] < 0 else q
    np.testing.assert_allclose(q, result['orientation_enu_xyzw'], atol=1e-12)
    # NED attitude covariance is the ENU one re-expressed: the same yaw variance.
    assert last.orientation_covariance[8] == pytest.approx(
        result['orientation_covariance_enu'][8], rel=1e-9)
