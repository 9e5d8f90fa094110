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

flake8 checks each file on its own, so a file found clean is not checked again while its
bytes, the configuration and the linters' versions are the same: the keys of the clean files
are kept in pytest's cache (``pytest --cache-clear`` or ``-p no:cacheprovider`` checks all).
"""

import hashlib
import importlib.metadata
import os

from ament_flake8.main import main_with_errors
from linters import ROOT, SOURCES
import pytest

CACHE_KEY = 'insalign/flake8_clean'
EXCLUDED_DIRS = {'.git', '.venv', 'build', 'install', 'log', '__pycache__'}
"""setup.cfg's exclude; ament_flake8 also skips directories starting with '.' or '_'."""


def python_files():
    """Return the files flake8 reads in SOURCES (its *.py pattern and the excludes)."""
    files = []
    for source in SOURCES:
        if os.path.isfile(source):
            files.append(source)
            continue
        for dirpath, dirnames, filenames in os.walk(source):
            dirnames[:] = sorted(d for d in dirnames
                                 if d not in EXCLUDED_DIRS and d[0] not in '._')
            files.extend(os.path.join(dirpath, f) for f in sorted(filenames)
                         if f.endswith('.py'))
    return files


def _linters_key():
    """Hash of the configuration and the versions of flake8 and its plugins."""
    digest = hashlib.sha256((ROOT / 'setup.cfg').read_bytes())
    for dist in sorted(importlib.metadata.distributions(),
                       key=lambda d: d.metadata['Name'].lower()):
        name = dist.metadata['Name'].lower()
        if (name.startswith(('flake8', 'ament-flake8', 'ament_flake8', 'pep8', 'pydocstyle'))
                or name in ('pycodestyle', 'pyflakes', 'mccabe')):
            digest.update(f'{name}=={dist.version};'.encode())
    return digest.hexdigest()


def _file_key(linters_key, path):
    with open(path, 'rb') as f:
        return hashlib.sha256(linters_key.encode() + path.encode() + f.read()).hexdigest()


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(request):
    cache = getattr(request.config, 'cache', None)
    linters_key = _linters_key()
    keys = {path: _file_key(linters_key, path) for path in python_files()}
    clean = set(cache.get(CACHE_KEY, [])) if cache is not None else set()
    todo = [path for path, key in keys.items() if key not in clean]
    if todo:
        rc, errors = main_with_errors(argv=['--config', str(ROOT / 'setup.cfg')] + todo)
        assert rc == 0, \
            'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
    if cache is not None:
        cache.set(CACHE_KEY, sorted(keys.values()))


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
