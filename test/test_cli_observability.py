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
"""``insalign observability``: the paper's ranks and unobservable states, text and JSON."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from insalign_ros.cli.main import main

EXPECTED_JSON = ('{"cases": [{"name": "zupt", "rank": 9, "unobservable": ["B_N", "B_E", '
                 '"D_E"]}, {"name": "zupt_heading", "rank": 10, "unobservable": ["B_N", '
                 '"B_E"]}]}')


def test_json_is_exactly_the_paper_result(capsys):
    assert main(['observability', '--json']) == 0
    out, err = capsys.readouterr()
    assert out == EXPECTED_JSON + '\n'
    assert err == ''


@pytest.mark.parametrize('latitude_deg', ['0', '35.7', '-45', '80', '-89'])
def test_result_holds_at_other_latitudes(capsys, latitude_deg):
    assert main(['observability', '--latitude-deg', latitude_deg, '--json']) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(EXPECTED_JSON)


def test_table_by_default(capsys):
    assert main(['observability']) == 0
    lines = capsys.readouterr().out.splitlines()
    assert '35.7' in lines[0]
    zupt = next(line for line in lines if line.startswith('case 1'))
    heading = next(line for line in lines if line.startswith('case 2'))
    assert zupt.split()[-4:] == ['9', 'B_N,', 'B_E,', 'D_E']
    assert heading.split()[-3:] == ['10', 'B_N,', 'B_E']


@pytest.mark.parametrize('latitude_deg', ['91', '-90.5', 'nan', 'inf', '90', '-90'])
def test_bad_latitude_is_one_line_and_exit_2(capsys, latitude_deg):
    assert main(['observability', '--latitude-deg', latitude_deg, '--json']) == 2
    out, err = capsys.readouterr()
    assert out == ''
    assert len(err.strip().splitlines()) == 1
    assert err.startswith('insalign observability: error: --latitude-deg')


def test_console_script():
    # On PATH, or beside this interpreter (a venv used without activating it).
    exe = shutil.which('insalign') or shutil.which(
        'insalign', path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip('the insalign console script is not installed')
    done = subprocess.run([exe, 'observability', '--json'], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout == EXPECTED_JSON + '\n'
    bad = subprocess.run([exe, 'observability', '--latitude-deg', '91'], capture_output=True,
                         text=True, timeout=120, check=False)
    assert bad.returncode == 2
    assert bad.stdout == ''
    assert len(bad.stderr.strip().splitlines()) == 1


def test_positions_print_the_multi_position_rank(capsys):
    assert main(['observability', '--positions', '0,180', '--json']) == 0
    cases = json.loads(capsys.readouterr().out)['cases']
    assert cases[-1] == {'name': 'positions 0,180', 'rank': 12, 'unobservable': []}


def test_bad_positions_are_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(['observability', '--positions', 'north'])
    assert exit_info.value.code == 2
    assert 'headings in degrees' in capsys.readouterr().err
