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
What the ament linter tests check: the package's Python sources, from the repository root.

flake8 and pep257 check each file on its own, so a file found clean is not checked again while
its bytes, the configuration and the linters' versions are the same: the keys of the clean
files are kept in pytest's cache (``pytest --cache-clear`` or ``-p no:cacheprovider`` checks
all).
"""

import hashlib
import importlib.metadata
import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = [str(ROOT / name) for name in ('insalign_ros', 'sim_node', 'test', 'bench', 'tools',
                                         'launch', 'setup.py')]
"""The trees the linters read (never .venv, build/ or generated interfaces)."""
EXCLUDED_DIRS = {'.git', '.venv', 'build', 'install', 'log', '__pycache__'}
"""setup.cfg's exclude; ament_flake8 and ament_pep257 also skip directories starting with '.'
or '_'."""


def python_files():
    """Return the files the linters read in SOURCES (their *.py pattern and the excludes)."""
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


def linters_key(prefixes, names=()):
    """Hash of setup.cfg and the versions of the distributions named `prefixes*` or `names`."""
    digest = hashlib.sha256((ROOT / 'setup.cfg').read_bytes())
    for dist in sorted(importlib.metadata.distributions(),
                       key=lambda d: d.metadata['Name'].lower()):
        name = dist.metadata['Name'].lower()
        if name.startswith(tuple(prefixes)) or name in names:
            digest.update(f'{name}=={dist.version};'.encode())
    return digest.hexdigest()


def check_changed(request, cache_key, key, check):
    """
    Run ``check(paths)`` on the files not found clean before with the same `key`.

    `check` fails the test (an assertion) if any file is not clean; otherwise the keys of all
    files are cached.
    """
    cache = getattr(request.config, 'cache', None)
    keys = {path: file_key(key, path) for path in python_files()}
    clean = set(cache.get(cache_key, [])) if cache is not None else set()
    todo = [path for path, k in keys.items() if k not in clean]
    if todo:
        check(todo)
    if cache is not None:
        cache.set(cache_key, sorted(keys.values()))


def file_key(linters, path):
    """Hash of a linter key, the file's path and its bytes."""
    with open(path, 'rb') as f:
        return hashlib.sha256(linters.encode() + path.encode() + f.read()).hexdigest()
