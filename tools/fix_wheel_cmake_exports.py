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
Patch the manylinux build paths baked into the ROS 2 wheels' CMake exports.

The ``ros-jazzy-*`` wheels were built in a manylinux container, and their
``share/<pkg>/cmake/*__rosidl_generator_pyExport.cmake`` files hard-code that container's
Python and numpy include directories (``/opt/python/cp311-cp311/...``). CMake then refuses
to generate a package that uses ``rosidl_generate_interfaces``::

    Imported target "std_msgs::std_msgs__rosidl_generator_py" includes non-existent path
    "/opt/python/cp311-cp311/include/python3.11"

This script rewrites those two paths to the ones of the interpreter running it, in every
``<prefix>/share/*/cmake/*.cmake`` file that still holds them. Files without the manylinux
prefix are left alone, so running it twice is harmless. Run it with the venv's python after
every ``pip install`` of ROS wheels (a reinstalled wheel brings the original paths back)::

    .venv/bin/python tools/fix_wheel_cmake_exports.py
"""

import argparse
from pathlib import Path
import re
import sys
import sysconfig

MANYLINUX_PREFIX = '/opt/python/cp311-cp311'
# The Python include dir of the manylinux interpreter, e.g. .../include/python3.11.
_PYTHON_INCLUDE_RE = re.compile(re.escape(MANYLINUX_PREFIX) + r'/include/python3\.\d+')
# numpy's include dir inside the manylinux site-packages (numpy 2: _core, numpy 1: core).
_NUMPY_INCLUDE_RE = re.compile(
    re.escape(MANYLINUX_PREFIX) + r'/lib/python3\.\d+/site-packages/numpy/_?core/include')


def local_include_dirs():
    """Return ``(python_include, numpy_include)`` of the running interpreter."""
    python_include = sysconfig.get_paths()['include']
    try:
        import numpy
    except ImportError as err:
        raise SystemExit(f'error: numpy is not importable by {sys.executable}: {err}')
    numpy_include = numpy.get_include()
    for path in (python_include, numpy_include):
        if not Path(path).is_dir():
            raise SystemExit(f'error: include directory {path} does not exist')
    if not (Path(python_include) / 'Python.h').is_file():
        raise SystemExit(f'error: {python_include} has no Python.h')
    return python_include, numpy_include


def patch_text(text, python_include, numpy_include):
    """Return ``text`` with the manylinux include paths replaced by the local ones."""
    text = _NUMPY_INCLUDE_RE.sub(lambda _: numpy_include, text)
    return _PYTHON_INCLUDE_RE.sub(lambda _: python_include, text)


def patch_prefix(prefix, dry_run=False):
    """
    Patch every CMake file under ``prefix/share/*/cmake``; return (patched, leftover).

    ``leftover`` lists files that still mention the manylinux prefix after patching, i.e.
    paths this script does not know how to map.
    """
    python_include, numpy_include = local_include_dirs()
    patched, leftover = [], []
    for path in sorted(Path(prefix).glob('share/*/cmake/*.cmake')):
        text = path.read_text(encoding='utf-8')
        if MANYLINUX_PREFIX not in text:
            continue
        new_text = patch_text(text, python_include, numpy_include)
        if new_text != text:
            patched.append(path)
            if not dry_run:
                path.write_text(new_text, encoding='utf-8')
        if MANYLINUX_PREFIX in new_text:
            leftover.append(path)
    return patched, leftover


def main(argv=None):
    """Run the patcher; returns the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument(
        '--prefix', default=sys.prefix,
        help='install prefix holding share/*/cmake (default: this interpreter, %(default)s)')
    parser.add_argument('--dry-run', action='store_true', help='report, do not write')
    parser.add_argument('-v', '--verbose', action='store_true', help='list the files')
    args = parser.parse_args(argv)
    patched, leftover = patch_prefix(args.prefix, dry_run=args.dry_run)
    verb = 'would patch' if args.dry_run else 'patched'
    print(f'fix_wheel_cmake_exports: {verb} {len(patched)} file(s) under {args.prefix}/share')
    if args.verbose:
        for path in patched:
            print(f'  {path}')
    for path in leftover:
        print(f'warning: {path} still mentions {MANYLINUX_PREFIX}', file=sys.stderr)
    return 1 if leftover and not args.dry_run else 0


if __name__ == '__main__':
    sys.exit(main())
