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
ament_flake8 over the package, with the one flake8 configuration: setup.cfg.

A file found clean is not checked again while it and the linters are the same (linters.py).
"""

import os

from ament_flake8.main import main_with_errors
from linters import check_changed, linters_key, python_files, ROOT, SOURCES
import pytest

CACHE_KEY = 'insalign/flake8_clean'


def _flake8(paths):
    rc, errors = main_with_errors(argv=['--config', str(ROOT / 'setup.cfg')] + paths)
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(request):
    key = linters_key(('flake8', 'ament-flake8', 'ament_flake8', 'pep8', 'pydocstyle'),
                      ('pycodestyle', 'pyflakes', 'mccabe'))
    check_changed(request, CACHE_KEY, key, _flake8)


def test_python_files_are_what_flake8_finds():
    files = python_files()
    assert str(ROOT / 'setup.py') in files
    assert str(ROOT / 'test' / 'test_flake8.py') in files
    assert not any('/.venv/' in f or '/build/' in f or '__pycache__' in f for f in files)
    # Every Python file git tracks in the linted trees is among them.
    tracked = [os.path.join(str(ROOT), line) for line in os.popen(
        f'git -C {ROOT} ls-files -- "*.py"').read().split()]
    roots = tuple(s if s.endswith('.py') else s + os.sep for s in SOURCES)
    assert {f for f in tracked if f.startswith(roots)} <= set(files)
