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
"""The pytest-xdist rules of test/parallel.py: a ROS domain per worker, the test groups."""

import os
import pathlib

import parallel
import pytest

TEST_DIR = pathlib.Path(__file__).resolve().parent


def test_worker_index():
    assert [parallel.worker_index(w) for w in (None, '', 'gw0', 'gw1', 'gw12')] == [0, 0, 0, 1, 12]


def test_the_first_worker_keeps_the_callers_domain():
    for base in (0, 1, 42, 100, 150, 232):
        assert parallel.worker_domain_id(base, None) == base
        assert parallel.worker_domain_id(str(base), 'gw0') == base


def test_two_workers_never_share_a_domain_and_stay_within_1_to_100():
    for base in range(1, 101):
        first, second = (parallel.worker_domain_id(base, w) for w in ('gw0', 'gw1'))
        assert first != second
        assert 1 <= second <= 100
    assert parallel.worker_domain_id(81, 'gw1') == 82
    assert parallel.worker_domain_id(100, 'gw1') == 1  # wraps, never 101
    assert parallel.worker_domain_id(0, 'gw1') == 1  # never the default domain 0


def test_this_process_runs_in_the_domain_of_its_worker():
    worker = os.environ.get('PYTEST_XDIST_WORKER')
    domain = int(os.environ['ROS_DOMAIN_ID'])
    assert domain == parallel.worker_domain_id(parallel.caller_domain_id, worker)
    assert (domain == parallel.caller_domain_id) == (parallel.worker_index(worker) == 0)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_ros_graph_tests_form_one_group_the_others_one_per_file():
    ros = [parallel.group_of(p) for p in sorted((TEST_DIR / 'ros').glob('test_*.py'))]
    assert len(ros) >= 5 and set(ros) == {parallel.ROS_GROUP}
    others = [TEST_DIR / 'core' / 'test_aligner.py', TEST_DIR / 'bag' / 'test_crash.py',
              TEST_DIR / 'test_parallel.py']
    groups = [parallel.group_of(p) for p in others]
    assert len(set(groups)) == len(others) and parallel.ROS_GROUP not in groups


def test_this_test_carries_its_files_group_under_xdist(request):
    if not request.config.pluginmanager.hasplugin('xdist'):
        pytest.skip('pytest-xdist is not installed')
    marks = [m.args[0] for m in request.node.iter_markers('xdist_group')]
    assert marks == [parallel.group_of(__file__)]
