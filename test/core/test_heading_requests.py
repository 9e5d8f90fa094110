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
"""HeadingRequests alone: stored, applied, checked against the gyrocompass, forced, cleared."""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment.heading_requests import HeadingRequests
from insalign_ros.core.config import AlignmentConfig


class _Noise:
    def __init__(self):
        self.checks = []

    def add_check(self, texts):
        self.checks += list(texts)


class _Filter:
    """The filter surface HeadingRequests uses: a gyrocompassed heading of 137 +- 0.2 deg."""

    def __init__(self, heading_deg=137.0, sd_deg=0.2):
        self.heading_rad = np.array([math.radians(heading_deg)])
        self.heading_known = True
        self.heading_ref_rad = None
        self._sd = math.radians(sd_deg)
        self.calls = []

    def heading_variance(self):
        return np.array([self._sd ** 2])

    def set_heading(self, heading, sigma, model):
        self.calls.append(('set', float(np.degrees(heading)), math.degrees(sigma), model))
        self.heading_ref_rad = np.asarray(heading)
        return np.array([False])

    def update_reference(self, heading, sigma):
        self.calls.append(('update', float(np.degrees(heading)), math.degrees(sigma)))

    def clear_heading(self):
        self.calls.append(('clear',))
        self.heading_ref_rad = None


def _requests():
    noise = _Noise()
    return HeadingRequests(AlignmentConfig(latitude_rad=math.radians(35.7)), noise), noise


def test_a_request_before_fine_alignment_is_stored_then_applied():
    requests, _ = _requests()
    text = requests.set_heading(None, math.radians(137.1), math.radians(0.1))
    assert 'stored' in text and requests.active
    filt = _Filter()
    requests.apply(filt)
    assert filt.calls == [('set', pytest.approx(137.1), pytest.approx(0.1), 'constant')]


def test_an_enu_yaw_given_as_heading_is_not_applied_and_says_why():
    """90 - (-47) = 137: the gyrocompass says 137 deg, the reference -47 is 920 sigma off."""
    requests, noise = _requests()
    text = requests.set_heading(_Filter(), math.radians(-47.0), math.radians(0.1))
    assert 'ENU yaw' in text and not requests.active
    assert noise.checks == [text]


def test_a_forced_contradicting_request_is_applied():
    requests, noise = _requests()
    filt = _Filter()
    text = requests.set_heading(filt, math.radians(-47.0), math.radians(0.1), force=True)
    assert text == 'heading aiding started' and requests.force
    assert filt.calls[0][:2] == ('set', pytest.approx(-47.0)) and noise.checks == []


def test_readings_of_a_running_reference_update_it_and_clear_stops_it():
    requests, _ = _requests()
    filt = _Filter()
    requests.measurement(filt, math.radians(137.0), math.radians(0.5))
    assert requests.measurement(filt, math.radians(137.2), math.radians(0.5)) == \
        'heading reading applied'
    assert filt.calls[-1] == ('update', pytest.approx(137.2), pytest.approx(0.5))
    assert requests.clear(filt) == 'heading aiding stopped' and not requests.active
    assert filt.calls[-1] == ('clear',)


@pytest.mark.parametrize('heading, sigma', [(math.nan, 0.1), (1.0, 0.0), (1.0, -1.0)])
def test_bad_requests_are_refused_by_name(heading, sigma):
    requests, _ = _requests()
    with pytest.raises(ValueError, match='heading|sigma'):
        requests.set_heading(None, heading, sigma)
    assert not requests.active
