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
ament_pep257 (the ROS 2 docstring conventions) over the package.

A file found clean is not checked again while it and the linters are the same (linters.py).
"""

from ament_pep257.main import main
from linters import check_changed, linters_key, python_files, SOURCES
import pytest

CACHE_KEY = 'insalign/pep257_clean'


def _pep257(paths):
    assert main(argv=paths) == 0, 'Found code style errors / warnings'


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(request):
    check_changed(request, CACHE_KEY, linters_key(('ament-pep257', 'ament_pep257'),
                                                  ('pydocstyle',)), _pep257)


def test_pep257_reads_the_files_the_cache_keeps():
    """The files ament_pep257 finds in SOURCES are the cached ones (its walk, its excludes)."""
    from ament_pep257.main import generate_pep257_report
    from unittest import mock
    with mock.patch('ament_pep257.main.check', return_value=[]):
        report = generate_pep257_report(SOURCES, [], '', '', 'pep257', '', '')
    assert sorted(f for f, _ in report) == sorted(python_files())


def test_pep257_finds_a_docstring_without_its_period(tmp_path):
    bad = tmp_path / 'bad.py'
    bad.write_text('def f():\n    """Return one"""\n    return 1\n')  # D400
    with pytest.raises(AssertionError, match='style errors'):
        _pep257([str(bad)])
