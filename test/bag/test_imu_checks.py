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
"""Issue 15, the bag rows: interleaved sensors, stamps, message-compressed MCAP."""

import json
import math
import pathlib

import numpy as np
import pytest
import zstandard

from insalign_ros.bag import BagReadError, BagWriter, encode_imu_array
from insalign_ros.bag.imu_checks import read_imu_checked
from insalign_ros.cli.main import main
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim

T0_NS = 1_700_000_000_000_000_000
TOPIC = '/imu/data_raw'
TYPE = 'sensor_msgs/msg/Imu'


def _rows(seed, frame_id, rph_deg=(2.0, -1.5, 137.0), duration_s=30.0, rate_hz=100.0):
    data = imu_sim.simulate_static_imu(imu_sim.Site(math.radians(35.7)), np.radians(rph_deg),
                                       duration_s, rate_hz, imu_errors.GRADES['paper'], seed)
    t_ns = T0_NS + np.round(data.t_s * 1e9).astype(np.int64)
    rows = encode_imu_array(t_ns, frame_id, gyro=frames.flu_from_frd(data.omega_ib_b),
                            accel=frames.flu_from_frd(data.f_b))
    return t_ns, rows


def _write(path, t_ns, messages, log_ns=None):
    log_ns = t_ns if log_ns is None else log_ns
    with BagWriter(path, flush_period_s=None) as writer:
        writer.add_topic(TOPIC, TYPE, 'reliable')
        for stamp, message in zip(log_ns.tolist(), messages):
            writer.write(TOPIC, bytes(message), int(stamp))
    return path


def _restamp(rows, t_ns):
    """Rows with the header stamps replaced (sec int32 at byte 4, nanosec uint32 at 8)."""
    rows = rows.copy()
    rows[:, 4:8] = (t_ns // 1_000_000_000).astype('<i4').view(np.uint8).reshape(-1, 4)
    rows[:, 8:12] = (t_ns % 1_000_000_000).astype('<u4').view(np.uint8).reshape(-1, 4)
    return rows


def _align_json(capsys, path, *argv):
    code = main(['align', str(path), '--latitude-deg', '35.7', '--json', *argv])
    out, err = capsys.readouterr()
    return code, (json.loads(out.strip().splitlines()[-1]) if code == 0 else None), err


def test_two_imus_interleaved_are_refused_with_their_ids(tmp_path, capsys):
    t_ns, left = _rows(1, 'imu_left')
    _, right = _rows(2, 'imu_right', rph_deg=(-3.0, 1.0, 20.0))
    stamps = np.repeat(t_ns, 2) + np.tile([0, 1], t_ns.size)
    path = tmp_path / 'two.mcap'
    messages = [r for pair in zip(left, right) for r in pair]
    _write(path, stamps, messages)
    with pytest.raises(BagReadError, match="sensors interleaved.*'imu_left'.*'imu_right'"):
        read_imu_checked(path)
    code, _, err = _align_json(capsys, path)
    assert code == 1 and 'frame-id' in err
    code, summary, _ = _align_json(capsys, path, '--frame-id', 'imu_right')
    assert code == 0 and summary['samples'] == t_ns.size
    assert abs((summary['heading_deg'] - 20.0 + 180.0) % 360.0 - 180.0) < 4.0 * max(
        summary['heading_sigma_deg'], 1e-9) or not summary['heading_observable']


def test_stamps_in_microseconds_are_refused_by_name(tmp_path):
    t_ns, rows = _rows(3, 'imu')
    micro = T0_NS // 1000 + (t_ns - T0_NS) // 1000
    path = _write(tmp_path / 'us.mcap', t_ns, _restamp(rows, micro))
    with pytest.raises(BagReadError, match='microseconds'):
        read_imu_checked(path)


@pytest.mark.parametrize('kind', ['zero', 'seconds'])
def test_zero_or_seconds_only_stamps_use_the_log_time(tmp_path, capsys, kind):
    t_ns, rows = _rows(4, 'imu')
    stamps = np.zeros_like(t_ns) if kind == 'zero' else t_ns - t_ns % 1_000_000_000
    path = _write(tmp_path / f'{kind}.mcap', t_ns, _restamp(rows, stamps))
    arrays, report = read_imu_checked(path)
    np.testing.assert_array_equal(arrays['stamp_ns'], t_ns)
    cause = 'is zero' if kind == 'zero' else 'whole second'
    assert cause in report.warning and "bag's log time" in report.warning
    code, summary, _ = _align_json(capsys, path)
    assert code == 0 and any(cause in w for w in summary['warnings'])


def test_message_compressed_mcap_is_read(tmp_path, capsys):
    t_ns, rows = _rows(5, 'imu')
    compressor = zstandard.ZstdCompressor()
    path = _write(tmp_path / 'message.mcap', t_ns, [compressor.compress(bytes(r)) for r in rows])
    arrays, report = read_imu_checked(path)
    assert arrays['stamp_ns'].size == t_ns.size
    assert 'message-compressed' in report.warning
    code, summary, _ = _align_json(capsys, path)
    assert code == 0 and summary['samples'] == t_ns.size


SELF_CHECK_TEXTS = ('Earth-rate check', 'sample-and-hold', 'linearly interpolated', 'constant (',
                    'contradicts the gyrocompass', 'interleaved', 'microseconds',
                    'header.stamp', 'scale factor', 'deg/s instead', 'not specific force')
BAGS = pathlib.Path(__file__).resolve().parents[2] / 'bags'
SAMPLE_BAGS = {'paper_level_north_lat45.mcap': 45.0, 'paper_tilted_h137_lat30.mcap': 30.0,
               'paper_sway_h250_lat60.mcap': 60.0}
REAL = next((p for p in (BAGS.parents[1] / 'shared' / 'real', BAGS.parents[2] / 'shared' / 'real')
             if p.is_dir()), None)


def _self_check_texts(code, summary, err):
    texts = list(summary['warnings']) if summary else []
    return [t for t in texts + [err] for marker in SELF_CHECK_TEXTS if marker in t]


@pytest.mark.parametrize('name', sorted(SAMPLE_BAGS))
def test_no_false_alarm_on_the_sample_bags(capsys, name):
    code = main(['align', str(BAGS / name), '--latitude-deg', str(SAMPLE_BAGS[name]), '--json'])
    out, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert _self_check_texts(code, summary, err) == []
    if name != 'paper_sway_h250_lat60.mcap':  # a swaying window is not checked
        check = summary['earth_check']
        assert abs(check['latitude_gyro_deg'] - SAMPLE_BAGS[name]) < 4.0 * check[
            'latitude_gyro_sigma_deg']


@pytest.mark.skipif(REAL is None, reason='the real recordings (../shared/real) are absent')
@pytest.mark.parametrize('name', ['xsens_dot_static120s_s01.mcap',
                                  'xsens_dot_static120s_s04.mcap'])
def test_no_false_alarm_on_real_mems_recordings(capsys, name):
    # Uncalibrated consumer gyros (offsets 0.3-4 deg/s): they cannot resolve Earth rate; the
    # Earth-rate check must say nothing about the latitude or the axes.
    code = main(['align', str(REAL / name), '--latitude-deg', '32.8', '--json'])
    out, err = capsys.readouterr()
    summary = json.loads(out.strip().splitlines()[-1]) if code == 0 else None
    assert _self_check_texts(code, summary, err) == []
