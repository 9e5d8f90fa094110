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
Real IMU recordings at rest (issue 14, item 7): ``../shared/real/``, never copied here.

Xsens DOT (uncalibrated consumer MEMS, gyro offsets 0.3-3 deg/s, |f| 0.4-3.7 % off g) and a
slice of the ADIS16405 record (industrial MEMS, 0.05 deg/s LSB). Truth is unknown; what is
known is what an honest answer must satisfy: it aligns without restarts, says heading unknown
(the gyros cannot resolve Earth rate) and why, names the offset and the norm error, and its
roll/pitch are within 3 sigma of the tilt of the record's mean specific force.
"""

import json
import math
import os
import pathlib

import numpy as np
import pytest

from insalign_ros.cli.main import build_parser, main

_ROOT = pathlib.Path(__file__).resolve().parents[1]
_CANDIDATES = [os.environ.get('INSALIGN_REAL_IMUS', ''), _ROOT.parent / 'shared' / 'real',
               _ROOT.parents[1] / 'shared' / 'real']
REAL = next((pathlib.Path(c) for c in _CANDIDATES
             if c and (pathlib.Path(c) / 'README.md').is_file()), None)
XSENS = [f'xsens_dot_static120s_s0{i}.mcap' for i in range(1, 6)]
ADIS = 'adis16405_static_run1.mcap'
HAIFA_DEG, CALGARY_DEG = 32.8, 51.08  # the READMEs' sites (latitude not in the data)

needs_real = pytest.mark.skipif(
    REAL is None, reason='real IMU recordings absent: ../shared/real/ (or INSALIGN_REAL_IMUS) '
                         'holds them; they are never copied into the repository (licences)')


def tilt_of_mean_force_deg(f_mean_frd):
    """Roll and pitch [deg] of a level-referenced body whose mean specific force is f (FRD)."""
    fx, fy, fz = f_mean_frd
    return math.degrees(math.atan2(-fy, -fz)), math.degrees(math.atan2(fx, math.hypot(fy, fz)))


def check_honest(summary, f_mean_flu):
    """Check one alignment summary as item 7 asks, against the record's mean force (FLU)."""
    assert summary['resets'] == 0, summary['last_reset_reason']
    assert summary['heading_observable'] is False and summary['heading_sigma_deg'] == 180.0
    assert 'heading unknown (the gyros cannot resolve Earth rate)' in summary['message']
    text = ' '.join(summary['warnings'])
    assert 'uncalibrated gyro offset' in text and 'deg/s removed' in text
    assert 'mean specific force' in text and '% off normal gravity' in text
    roll, pitch = tilt_of_mean_force_deg(np.array(f_mean_flu) * (1.0, -1.0, -1.0))
    assert abs(summary['roll_deg'] - roll) < 3.0 * summary['roll_sigma_deg']
    assert abs(summary['pitch_deg'] - pitch) < 3.0 * summary['pitch_sigma_deg']
    assert summary['consistency']['noise_inflation'] == 1.0


def mean_force_flu(path, n=None):
    from insalign_ros.bag import read_imu
    data, _ = read_imu(path)
    return data['linear_acceleration'][:n].mean(axis=0), data


@needs_real
@pytest.mark.parametrize('name', XSENS)
def test_xsens_dot_aligns_honestly(name, capsys):
    path = REAL / name
    capsys.readouterr()
    code = main(['align', str(path), '--latitude-deg', str(HAIFA_DEG), '--json'])
    out = capsys.readouterr()
    assert code == 0, out.err
    summary = json.loads(out.out.strip().splitlines()[-1])
    f_mean, data = mean_force_flu(path)
    check_honest(summary, f_mean)
    # The offset named is the record's mean rate (less Earth rate: < 0.01 deg/s).
    w_mean = np.degrees(data['angular_velocity'].mean(axis=0))
    named = [w for w in summary['warnings'] if w.startswith('uncalibrated gyro offset')][0]
    values = [float(v) for v in named.split('(')[1].split(')')[0].split(',')]
    np.testing.assert_allclose(values, w_mean, atol=0.02)


def align_slice(n_samples):
    """Align the first ``n_samples`` of the ADIS16405 record; return (summary, mean f FLU)."""
    from insalign_ros.cli.align import align_arrays
    from insalign_ros.options import align as align_options
    args = build_parser('align').parse_args(
        ['align', str(REAL / ADIS), '--latitude-deg', str(CALGARY_DEG)])
    config = align_options.alignment_config(align_options.values_from_args(args))
    f_mean, data = mean_force_flu(REAL / ADIS, n_samples)
    n = slice(0, n_samples)
    data = {k: v[n] if isinstance(v, np.ndarray) and v.shape[:1] == data['stamp_ns'].shape
            else v for k, v in data.items()}
    result = align_arrays(data, config)
    assert result['solutions'], result.get('reason')
    return result['summary'], f_mean


@needs_real
def test_adis16405_four_minutes_align_honestly():
    summary, f_mean = align_slice(24_000)
    check_honest(summary, f_mean)
    assert summary['motion_events'] == 0


@needs_real
@pytest.mark.slow
def test_adis16405_ten_minute_slice_agrees_with_an_hour():
    """Align a 10-min slice and the first hour: they agree within the slice's sigmas."""
    short, f_short = align_slice(60_000)
    check_honest(short, f_short)
    long, f_long = align_slice(360_000)
    check_honest(long, f_long)
    for key in ('roll', 'pitch'):
        assert abs(long[f'{key}_deg'] - short[f'{key}_deg']) < short[f'{key}_sigma_deg']
