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
"""``insalign align --zero-rate``: the flag, and what ``--json`` says of the aid."""

import json

import pytest

from insalign_ros.cli.main import main


@pytest.fixture(scope='module')
def bag_60s(tmp_path_factory):
    path = tmp_path_factory.mktemp('zero_rate') / 'still.mcap'
    assert main(['sim', '--output', str(path), '--duration', '60', '--latitude-deg', '35.7',
                 '--heading-deg', '137', '--grade', 'paper', '--seed', '3']) == 0
    return path


def align_json(capsys, *argv):
    capsys.readouterr()
    assert main(['align', *map(str, argv), '--json']) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_json_reports_the_aid_and_its_noise(bag_60s, capsys):
    auto = align_json(capsys, bag_60s, '--latitude-deg', 35.7, '--grade', 'paper')
    off = align_json(capsys, bag_60s, '--latitude-deg', 35.7, '--grade', 'paper',
                     '--zero-rate', 'off')
    assert auto['zero_rate'] == 'auto' and auto['zero_rate_active'] is True
    # A still simulated body: the identified disturbance is of order 1 urad per interval.
    assert 0.1 <= auto['zero_rate_sigma_urad'] < 3.0
    assert 'zero-rate aid on' in auto['message']
    assert off['zero_rate'] == 'off' and off['zero_rate_active'] is False
    assert off['zero_rate_sigma_urad'] is None
    # 60 s of data (the coarse window included): measured 0.378 deg with the aid, 0.816 without.
    assert auto['heading_sigma_deg'] <= 0.40 < off['heading_sigma_deg']


def test_zero_rate_on_takes_the_given_noise(bag_60s, capsys):
    on = align_json(capsys, bag_60s, '--latitude-deg', 35.7, '--grade', 'paper', '--zero-rate',
                    'on', '--zero-rate-sigma-urad', 10.0)
    assert on['zero_rate_active'] is True
    assert on['zero_rate_sigma_urad'] == pytest.approx(10.0)


def test_bad_zero_rate_mode_is_one_clear_error(bag_60s, capsys):
    capsys.readouterr()
    assert main(['align', str(bag_60s), '--latitude-deg', '35.7', '--zero-rate', 'maybe']) != 0
    err = capsys.readouterr().err
    assert 'zero_rate' in err and len(err.strip().splitlines()) == 1
