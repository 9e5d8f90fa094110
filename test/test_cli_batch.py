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
"""``insalign align BAG... --json-lines``: many bags in a process pool, one line each."""

import json
import os
import shutil

import fix_bags
import pytest

from insalign_ros.cli import batch
from insalign_ros.cli.main import main


@pytest.fixture(scope='module')
def fleet(tmp_path_factory):
    """Return a directory of the three sample bags, each with its 1-Hz /fix."""
    folder = tmp_path_factory.mktemp('fleet')
    for seed, name in enumerate(sorted(fix_bags.SITES)):
        fix_bags.with_fix(name, folder / name, seed)
    return folder


def lines(capsys, *argv):
    capsys.readouterr()
    code = main(['align', *map(str, argv)])
    out = capsys.readouterr().out
    return code, [json.loads(line) for line in out.splitlines()]


def single(capsys, bag):
    code, out = lines(capsys, bag, '--json')
    assert code == 0
    return out[-1]


def test_a_directory_gives_the_single_bag_answers(fleet, capsys):
    code, answers = lines(capsys, fleet, '--json-lines', '--jobs', '2')  # the process pool
    assert code == 0 and len(answers) == 3
    for answer, name in zip(answers, sorted(fix_bags.SITES)):
        assert answer == single(capsys, os.path.join(os.path.normpath(fleet), name))
        assert answer['position_source'] == 'fix'
        assert answer['latitude_deg'] == pytest.approx(fix_bags.SITES[name][0], abs=1e-5)


def test_a_corrupt_bag_is_one_error_line_and_exit_1(fleet, tmp_path, capsys):
    names = sorted(fix_bags.SITES)[:2]
    for name in names:
        shutil.copy(fleet / name, tmp_path / name)
    (tmp_path / 'corrupt.mcap').write_bytes(b'\x89MCAP0\r\n' + bytes(range(200)))
    code, answers = lines(capsys, tmp_path / '*.mcap', '--jobs', '1')  # a glob, in-process
    assert code == 1 and len(answers) == 3
    by_bag = {os.path.basename(a['bag']): a for a in answers}
    assert set(by_bag) == {'corrupt.mcap', *names}
    error = by_bag['corrupt.mcap']
    assert set(error) == {'bag', 'error', 'exit_code'} and error['exit_code'] == 1
    assert 'MCAP' in error['error']
    for name in names:
        assert by_bag[name] == single(capsys, tmp_path / name)


def test_expand_files_directories_and_globs(fleet, tmp_path):
    (tmp_path / 'rosbag2').mkdir()
    (tmp_path / 'rosbag2' / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    (tmp_path / 'rosbag2' / 'run_0.mcap').write_bytes(b'')
    (tmp_path / 'a.mcap').write_bytes(b'')
    (tmp_path / 'notes.txt').write_text('')
    found = batch.expand([str(tmp_path), str(tmp_path / 'a.mcap'), str(fleet / 'paper_*'),
                          str(tmp_path / 'missing.mcap')])
    assert found == [str(tmp_path / 'a.mcap'), str(tmp_path / 'rosbag2' / 'run_0.mcap')] + [
        str(fleet / name) for name in sorted(fix_bags.SITES)] + [str(tmp_path / 'missing.mcap')]


def test_one_output_file_for_many_bags_is_refused(fleet, capsys):
    assert main(['align', str(fleet), '--plot', 'x.png']) == 2
    assert '--plot writes one file: give one bag' in capsys.readouterr().err
    assert main(['align', str(fleet / 'nothing_*.mcap')]) == 1
    assert 'no bag (.mcap) found' in capsys.readouterr().err
