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
Shared test set-up: a ROS environment isolated per pytest run, markers, fixtures.

The environment is set at import, before any test module can import rclpy:

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: never join multicast on a real interface;
- ``AMENT_PREFIX_PATH=sys.prefix`` if unset: ament_index lookups (message definitions,
  installed share files) need it, and the PyPI wheels' bootstrapper does not set it;
- ``ROS_DOMAIN_ID`` in 1..100 derived from the pid if unset, so that concurrent runs
  (other developers, CI) do not see each other's nodes; under pytest-xdist (``make test``)
  each worker takes its own, the next ids after it (test/parallel.py);
- ``OPENBLAS_NUM_THREADS=1`` if unset, as ``insalign_ros.limit_blas_threads`` sets it for the
  commands and nodes: test modules import numpy before insalign_ros, and OpenBLAS's second
  thread spins on the small matrices (a batched Van Loan ``expm`` 2.7x the CPU time on this
  2-core machine under load);
- ``FASTRTPS_DEFAULT_PROFILES_FILE=test/fastdds_tests.xml`` if unset: participants announce
  themselves every 0.25 s instead of 3 s, so that a node process started by a test is
  discovered in about a second even when its first announcements were missed (they were, for
  every other imu_sim test: 3.6 s instead of 1.2 s). Subprocesses inherit all five.

rclpy is imported lazily, in the fixtures only, so that the ROS-free core tests never load it.
Under pytest-xdist the tests go to the workers in the groups of test/parallel.py.
"""

import os
import sys

import parallel
import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if not os.environ.get('AMENT_PREFIX_PATH'):
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix
if not os.environ.get('ROS_DOMAIN_ID'):
    # Fast DDS fails for domains above ~230; 1..100 also leaves 0 (the default) alone.
    os.environ['ROS_DOMAIN_ID'] = str(os.getpid() % 100 + 1)
parallel.use_worker_domain(os.environ, os.environ.get('PYTEST_XDIST_WORKER'))
if 'numpy' not in sys.modules:  # OpenBLAS reads it once, when numpy loads it
    os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
FASTDDS_PROFILES = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fastdds_tests.xml')
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', FASTDDS_PROFILES)

TEST_SEED = 20260101


def pytest_configure(config):
    """Register the markers used in this repository."""
    config.addinivalue_line(
        'markers', 'slow: long-running test, deselected by default (run: make test-slow)')
    for name in ('linter', 'flake8', 'pep257', 'copyright'):
        config.addinivalue_line('markers', f'{name}: an ament linter test (as in ros2 packages)')


def pytest_collection_modifyitems(config, items):
    """Give each test without an ``xdist_group`` the group of its file (``--dist loadgroup``)."""
    if not config.pluginmanager.hasplugin('xdist'):
        return
    for item in items:
        if item.get_closest_marker('xdist_group') is None:
            item.add_marker(pytest.mark.xdist_group(parallel.group_of(item.path)))


@pytest.fixture
def ros_context():
    """
    Initialize rclpy's default context for one test and shut it down afterwards.

    Yields the initialized default ``rclpy.context.Context``. Tests must still destroy the
    nodes they create, otherwise their DDS participants outlive the test.
    """
    rclpy = pytest.importorskip('rclpy')
    from rclpy.utilities import get_default_context

    rclpy.init()
    try:
        yield get_default_context()
    finally:
        rclpy.try_shutdown()


@pytest.fixture
def rng():
    """Return a ``numpy.random.Generator`` with a fixed seed, for reproducible tests."""
    np = pytest.importorskip('numpy')
    return np.random.default_rng(TEST_SEED)
