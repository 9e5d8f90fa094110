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
How the default suite shares the machine's cores: pytest-xdist workers (``make test``).

``make test`` runs ``pytest -n 2 --dist loadgroup``; test/conftest.py applies both rules here:

- every worker gets a ROS domain of its own: worker ``gw0`` keeps the ``ROS_DOMAIN_ID`` the
  caller (Makefile, .ci/run) chose, ``gwN`` takes the N-th next one in 1..100, so that the node
  processes of two workers never discover each other;
- the tests go to the workers in groups (``xdist_group``): the ROS graph tests (test/ros/)
  all in one, one after the other as in a serial run (two of them at once would start node
  processes on both cores together and stretch the waits of the timing tests), every other
  module whole, so that its module-scoped fixtures and caches are built once, not per worker.
"""

import pathlib

DOMAIN_ID_MIN, DOMAIN_ID_MAX = 1, 100
"""The range of the ids the workers after the first take (Fast DDS fails above ~230)."""
ROS_GROUP = 'ros_graph'
"""The xdist group of the tests that start ROS nodes and discover them (test/ros/)."""
ROS_DIR = pathlib.Path(__file__).resolve().parent / 'ros'
caller_domain_id = None
"""The ``ROS_DOMAIN_ID`` this run was given (set by :func:`use_worker_domain`)."""


def worker_index(worker):
    """Index of pytest-xdist worker `worker` (``'gw3'`` -> 3); 0 without xdist (None, '')."""
    if not worker:
        return 0
    return int(worker.removeprefix('gw'))


def worker_domain_id(base, worker):
    """
    ROS_DOMAIN_ID of `worker` (``PYTEST_XDIST_WORKER``) when the run was given `base`.

    The first worker (and a run without xdist) keeps `base`; worker N takes the N-th id after
    it, wrapping within DOMAIN_ID_MIN..DOMAIN_ID_MAX.
    """
    index = worker_index(worker)
    if index == 0:
        return int(base)
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    return DOMAIN_ID_MIN + (int(base) - DOMAIN_ID_MIN + index) % span


def use_worker_domain(environ, worker):
    """Set ``environ['ROS_DOMAIN_ID']`` to the id of `worker`; remember the caller's."""
    global caller_domain_id
    caller_domain_id = int(environ['ROS_DOMAIN_ID'])
    environ['ROS_DOMAIN_ID'] = str(worker_domain_id(caller_domain_id, worker))


def group_of(path):
    """Return the xdist group of file `path`: ROS_GROUP under test/ros/, else the file."""
    path = pathlib.Path(path).resolve()
    if ROS_DIR in path.parents:
        return ROS_GROUP
    return str(path)
