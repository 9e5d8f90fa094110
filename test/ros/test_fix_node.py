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
"""The fine_alignment node takes its site from a ``fix`` publisher when latitude_deg is unset."""

import math

import pytest

pytest.importorskip('rclpy')

from insalign_interfaces.msg import AlignmentStatus  # noqa: E402, I100
from sensor_msgs.msg import NavSatFix, NavSatStatus  # noqa: E402
import test_fine_alignment_node as nodes  # noqa: E402, I100
from test_fine_alignment_node import ideal_imu, LAT_DEG, T0_NS  # noqa: E402

SITE = {'latitude_deg': LAT_DEG, 'longitude_deg': 7.0, 'height_m': 250.0}


@pytest.fixture
def harness():
    """Make nodes under test (the harness of test_fine_alignment_node); close them after."""
    made = []

    def make(**params):
        made.append(nodes.Harness(params))
        return made[-1]

    yield make
    for h in made:
        h.close()


def fix(status=NavSatStatus.STATUS_FIX, latitude=LAT_DEG, longitude=7.0, altitude=250.0):
    msg = NavSatFix()
    msg.status.status, msg.latitude, msg.longitude, msg.altitude = (
        status, latitude, longitude, altitude)
    return msg


def publish_fix(h, msg):
    pub = getattr(h, 'fix_pub', None) or h.tester.create_publisher(NavSatFix, 'fix', 10)
    h.fix_pub = pub
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10.0)
    received = h.node._fix.received
    pub.publish(msg)
    assert h.spin_until(lambda: h.node._fix.received > received, 5.0), 'fix not received'


def test_the_first_valid_fix_gives_the_same_answer_as_the_parameters(harness):
    given = harness(**SITE)
    given.feed(ideal_imu(30.0, 600))
    waiting = harness(latitude_deg=None)  # unset
    assert waiting.node._fix.waiting
    waiting.feed(ideal_imu(30.0, 300))
    assert waiting.out == [] and waiting.node._live.counters()['processed'] == 0
    diag = waiting.next_diagnostics()['alignment']  # the 1-Hz tick also publishes the status
    assert diag.level == diag.WARN and 'waiting for a position' in diag.message
    assert waiting.status[-1].phase == AlignmentStatus.PHASE_WAITING_FOR_DATA
    assert 'waiting for a position' in waiting.status[-1].message
    assert 'latitude_deg' in waiting.status[-1].message
    publish_fix(waiting, fix(status=NavSatStatus.STATUS_NO_FIX))  # no fix: still waiting
    publish_fix(waiting, fix(latitude=math.nan))
    assert waiting.node._fix.waiting and waiting.node._fix.invalid == 2
    publish_fix(waiting, fix())
    assert not waiting.node._fix.waiting
    assert waiting.node._settings.latitude_deg == LAT_DEG
    assert waiting.node._settings.height_m == 250.0
    waiting.feed(ideal_imu(30.0, 600, start_ns=T0_NS + 3_000_000_000))
    a, b = given.status[-1], waiting.status[-1]
    assert b.phase >= AlignmentStatus.PHASE_FINE and len(waiting.out) == len(given.out) > 0
    for name in ('roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
                 'heading_sigma_deg', 'heading_floor_deg', 'elapsed_s'):
        assert getattr(b, name) == pytest.approx(getattr(a, name), abs=1e-9), name


def test_an_explicit_latitude_wins_and_a_far_fix_is_a_warning(harness):
    h = harness(**SITE)
    publish_fix(h, fix(latitude=LAT_DEG + 0.5))
    assert not h.node._fix._far_warned  # within 1 deg: silent
    publish_fix(h, fix(latitude=LAT_DEG + 2.0))
    assert h.node._fix._far_warned and h.node._settings.latitude_deg == LAT_DEG


def test_no_latitude_and_no_waiting_is_todays_error(harness):
    from insalign_ros.node.support import StartupError
    with pytest.raises(StartupError, match='latitude_deg.*is required'):
        harness(latitude_deg=None, wait_for_fix=False)


def test_a_fix_the_parameters_refuse_keeps_the_node_waiting(harness):
    h = harness(latitude_deg=None)
    publish_fix(h, fix(altitude=2e5))  # height_m must be below 100 km
    assert h.node._fix.waiting and h.node._fix.invalid == 1
    publish_fix(h, fix(altitude=math.nan))  # no altitude: height_m stays
    assert not h.node._fix.waiting and h.node._settings.height_m == 0.0
    assert h.node._settings.latitude_deg == LAT_DEG
