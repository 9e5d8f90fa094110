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
Latitude, longitude and height from the bag's NavSatFix (issue 18, item 1).

The codec against rclpy's own serialization, the median/spread/far-warning numbers, and
``insalign align`` without ``--latitude-deg`` equal to the run with the site given.
"""

import json
import math

import fix_bags
import numpy as np
import pytest

from insalign_ros.bag.navsat import decode_navsat_fix, encode_navsat_fix, NavSatDecodeError
from insalign_ros.cli.main import main
from insalign_ros.core.nav import earth
from insalign_ros.options import ConfigError
from insalign_ros.options import position

TILTED = 'paper_tilted_h137_lat30.mcap'
ANGLES = ('roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
          'heading_sigma_deg')


def run_json(capsys, *argv):
    capsys.readouterr()
    code = main(['align', *map(str, argv), '--json'])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out.strip().splitlines()[-1]), out.err


@pytest.fixture(scope='module')
def fix_bag(tmp_path_factory):
    return fix_bags.with_fix(TILTED, tmp_path_factory.mktemp('fix') / 'tilted_fix.mcap', 18)


def test_codec_agrees_with_rclpy():
    pytest.importorskip('rclpy')
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import NavSatFix
    msg = NavSatFix()
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 17, 250, 'gnss_ant'
    msg.status.status, msg.status.service = 2, 5
    msg.latitude, msg.longitude, msg.altitude = -33.5, 151.25, math.nan
    msg.position_covariance = [float(k) for k in range(9)]
    msg.position_covariance_type = 2
    fields = decode_navsat_fix(serialize_message(msg))
    assert fields['stamp_ns'] == 17_000_000_250 and fields['frame_id'] == 'gnss_ant'
    assert (fields['status'], fields['service'], fields['position_covariance_type']) == (2, 5, 2)
    assert (fields['latitude_deg'], fields['longitude_deg']) == (-33.5, 151.25)
    assert math.isnan(fields['altitude_m'])
    assert fields['position_covariance'] == list(range(9))
    back = deserialize_message(encode_navsat_fix(17_000_000_250, 'gnss_ant', -33.5, 151.25,
                                                 12.5, status=-1), NavSatFix)
    assert (back.latitude, back.longitude, back.altitude, back.status.status) == (
        -33.5, 151.25, 12.5, -1)
    with pytest.raises(NavSatDecodeError, match='cut short'):
        decode_navsat_fix(encode_navsat_fix(0, 'gps', 1.0, 2.0, 3.0)[:40])


def test_median_spread_and_rejections():
    fixes = {'topic': '/fix', 'status': np.array([-1, 0, 0, 2, 0]),
             'latitude_deg': np.array([10.0, 45.0 + 1e-5, 45.0, 45.0 - 1e-5, math.nan]),
             'longitude_deg': np.array([0.0, 7.0, 7.0, 7.0, 7.0]),
             'altitude_m': np.array([0.0, 249.0, 250.0, 252.0, 0.0])}
    p = position.from_fixes(fixes)
    assert (p.latitude_deg, p.longitude_deg, p.height_m) == (45.0, 7.0, 250.0)
    assert (p.fixes, p.rejected, p.source, p.height_source) == (3, 2, 'fix', 'fix')
    r_m, _ = earth.radii_of_curvature(math.radians(45.0))
    assert p.spread_m == pytest.approx(math.radians(1e-5) * (r_m + 250.0), rel=1e-9)
    assert p.height_spread_m == 2.0
    given = position.from_fixes(fixes, {'height_m': 3.0, 'longitude_deg': 8.0})
    assert (given.height_m, given.longitude_deg, given.height_source) == (3.0, 8.0, 'parameter')
    fixes['status'] = np.full(5, -1)
    with pytest.raises(ValueError, match='none of the 5 NavSatFix messages on /fix'):
        position.from_fixes(fixes)


def test_explicit_latitude_wins_and_far_is_a_warning():
    assert position.far_warning(45.0, 45.99, '/fix') == ''
    assert 'is 1.01 deg from the NavSatFix on /fix' in position.far_warning(45.0, 46.01, '/fix')
    fixes = {'topic': '/fix', 'status': np.zeros(2), 'latitude_deg': np.array([47.0, 47.0]),
             'longitude_deg': np.zeros(2), 'altitude_m': np.zeros(2)}
    values, where, warnings = position.resolve({'latitude_deg': 45.0}, fixes)
    assert values['latitude_deg'] == 45.0 and where.source == 'parameters'
    assert len(warnings) == 1 and 'explicit value is used' in warnings[0]
    with pytest.raises(ConfigError, match='is required: heading from gyrocompassing'):
        position.resolve({}, None)


def test_align_without_latitude_equals_the_site_given(fix_bag, capsys):
    from_fix, err = run_json(capsys, fix_bag)
    assert from_fix['position_source'] == 'fix' and 'warning' not in err
    assert from_fix['position_fix']['fixes'] == 120 - fix_bags.NO_FIX_FIRST
    assert from_fix['position_fix']['rejected'] == fix_bags.NO_FIX_FIRST
    assert from_fix['latitude_deg'] == pytest.approx(30.0, abs=1e-6)
    assert from_fix['longitude_deg'] == pytest.approx(31.0, abs=1e-6)
    assert from_fix['height_m'] == pytest.approx(20.0, abs=0.3)
    assert 0.05 < from_fix['position_fix']['spread_m'] < 2.0
    assert 'NavSatFix /fix: median of 117 fixes' in from_fix['position_text']
    given, _ = run_json(capsys, fix_bag, '--latitude-deg', repr(from_fix['latitude_deg']),
                        '--longitude-deg', repr(from_fix['longitude_deg']),
                        '--height-m', repr(from_fix['height_m']))
    assert given['position_source'] == 'parameters'
    for name in ANGLES:
        assert from_fix[name] == pytest.approx(given[name], abs=1e-9), name
    assert from_fix['heading_deg'] == pytest.approx(137.0, abs=4 * from_fix['heading_sigma_deg'])


def test_a_far_explicit_latitude_is_used_with_a_warning(fix_bag, capsys):
    result, err = run_json(capsys, fix_bag, '--latitude-deg', 32.0)
    assert result['latitude_deg'] == 32.0 and result['position_source'] == 'parameters'
    assert 'is 2.00 deg from the NavSatFix on /fix' in err
    assert any('from the NavSatFix' in text for text in result['warnings'])


def test_no_fix_and_no_latitude_is_the_gyros_latitude(tmp_path, capsys):
    # Issue 15: a paper-grade gyro measures the latitude itself; the missing site is named.
    invalid = fix_bags.with_fix(TILTED, tmp_path / 'nofix.mcap', 3, rate_hz=0.2, valid=False)
    for bag, cause in ((fix_bags.BAGS / TILTED, 'no sensor_msgs/msg/NavSatFix topic'),
                       (invalid, 'none of the 24 NavSatFix messages on /fix is a valid fix')):
        capsys.readouterr()
        assert main(['align', str(bag)]) == 0
        err = capsys.readouterr().err
        assert cause in err and 'gyros are to measure the latitude' in err


def test_several_fix_topics_need_fix_topic(tmp_path, capsys):
    bag = fix_bags.with_fix(TILTED, tmp_path / 'two.mcap', 4, rate_hz=0.2,
                            topics=('/gps1/fix', '/gps2/fix'))
    assert main(['align', str(bag)]) == 1
    assert 'pass --fix-topic' in capsys.readouterr().err
    result, _ = run_json(capsys, bag, '--fix-topic', 'gps2/fix')
    assert result['position_fix']['topic'] == '/gps2/fix'
