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
"""The CLI's allocator thresholds: set on glibc, a quiet no-op elsewhere."""

import ctypes
import os
import platform

import pytest

from insalign_ros.cli import allocator


def test_thresholds_are_taken_on_glibc():
    if platform.libc_ver()[0] != 'glibc':
        pytest.skip('mallopt is glibc API: elsewhere keep_large_blocks returns False')
    # In a child: the thresholds stay for the life of the process that sets them.
    pid = os.fork()
    if pid == 0:  # pragma: no cover (the child's exit status is the assertion)
        os._exit(0 if allocator.keep_large_blocks() else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0


def test_no_mallopt_is_false(monkeypatch):
    class NoMallopt:
        def __init__(self, name):
            pass

    monkeypatch.setattr(ctypes, 'CDLL', NoMallopt)
    assert allocator.keep_large_blocks() is False
