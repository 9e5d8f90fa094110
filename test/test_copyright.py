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
Every source file carries the project's copyright and Apache-2.0 licence header.

ros2 packages run ament_copyright here. It has no PyPI wheel, so where it is missing (this
venv) the same check is made directly: the header ament_copyright recognises as Apache-2.0,
in the first lines of every .py file.
"""

import pathlib

from linters import SOURCES
import pytest

HEADER = ('# Copyright 2026 insalign_ros contributors', '#',
          '# Licensed under the Apache License, Version 2.0 (the "License");')


def _python_files():
    for source in map(pathlib.Path, SOURCES):
        yield from [source] if source.is_file() else sorted(source.rglob('*.py'))


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    try:
        from ament_copyright.main import main
    except ImportError:
        main = None
    if main is not None:
        assert main(argv=SOURCES + ['--exclude', 'placeholder']) == 0, \
            'Found errors'
        return
    missing = []
    for path in _python_files():
        head = path.read_text().splitlines()[:3]
        if tuple(line.rstrip() for line in head) != HEADER:
            missing.append(str(path))
    assert missing == [], 'files without the Apache-2.0 header:\n' + '\n'.join(missing)
