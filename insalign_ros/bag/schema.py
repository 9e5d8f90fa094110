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
r"""
Message definitions and type hashes of installed ROS 2 interfaces, as rosbag2 stores them.

:func:`message_definition` rebuilds the ``ros2msg`` text that rosbag2's
``LocalMessageDefinitionSource`` writes into every MCAP Schema record: the root ``.msg`` text,
then every dependency depth-first in sorted order, each once, preceded by
``"\n" + "=" * 80 + "\nMSG: <type as written>\n"``. When a type has no ``.msg`` file the
``ros2idl`` form is built the same way from the ``.idl`` files.

Only the installed share directories are read (found with ``ament_index_python``); rclpy is not
imported, so this works for any installed type, including ones built after the process started
lookups for other types.
"""

import functools
import json
import os
import re
import sys

DELIMITER = '=' * 80 + '\n'
MAX_RECURSION_DEPTH = 50  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH

# The regular expressions of rosbag2_cpp local_message_definition_source.cpp (ECMAScript, no
# multiline: '^' only matches at the start of the text).
_MSG_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+', re.ASCII)
_IDL_INCLUDE_RE = re.compile(r'(?:^|\n)#include\s+(?:"|<)([a-zA-Z0-9_/]+)\.idl(?:"|>)', re.ASCII)
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_NO_NS_RE = re.compile(rf'^({_ROS_NAME})/({_ROS_NAME})$')
_WITH_NS_RE = re.compile(rf'^({_ROS_NAME})/({_ROS_NAME})/({_ROS_NAME})$')
_PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string'))


class DefinitionNotFoundError(LookupError):
    """An interface definition file is not installed."""


def ensure_ament_prefix_path():
    """
    Set ``AMENT_PREFIX_PATH`` to ``sys.prefix`` in this process if it is unset or empty.

    The wheel-based venv does not set it, and ``ament_index_python`` raises without it.

    Returns
    -------
    str
        The value in effect.

    """
    if not os.environ.get('AMENT_PREFIX_PATH'):
        os.environ['AMENT_PREFIX_PATH'] = sys.prefix
    return os.environ['AMENT_PREFIX_PATH']


def split_type_name(type_name):
    """
    Split ``pkg/msg/Name`` or ``pkg/Name`` into ``(package, namespace, name)``.

    Parameters
    ----------
    type_name : str
        Interface name, e.g. ``'sensor_msgs/msg/Imu'`` or ``'sensor_msgs/Imu'``.

    Returns
    -------
    tuple of str
        ``(package, namespace, name)``; the namespace defaults to ``'msg'``.

    Raises
    ------
    ValueError
        If `type_name` is not of either form.

    """
    if not isinstance(type_name, str):
        raise ValueError(
            f'`type_name` must be a str like "sensor_msgs/msg/Imu", got {type_name!r}')
    match = _NO_NS_RE.match(type_name)
    if match:
        return match.group(1), 'msg', match.group(2)
    match = _WITH_NS_RE.match(type_name)
    if match:
        return match.group(1), match.group(2), match.group(3)
    raise ValueError(
        f'`type_name` must look like "pkg/msg/Name" or "pkg/Name", got {type_name!r}')


def normalize_type_name(type_name):
    """Return the canonical ``pkg/ns/Name`` form of `type_name` (``pkg/Name`` gets ``msg``)."""
    return '/'.join(split_type_name(type_name))


@functools.lru_cache(maxsize=None)
def _share_dir(package):
    ensure_ament_prefix_path()
    from ament_index_python.packages import get_package_share_directory
    from ament_index_python.packages import PackageNotFoundError
    try:
        return get_package_share_directory(package)
    except PackageNotFoundError:
        raise DefinitionNotFoundError(
            f'package {package!r} is not installed under AMENT_PREFIX_PATH='
            f'{os.environ.get("AMENT_PREFIX_PATH")!r}') from None


def _interface_path(type_name, extension):
    package, namespace, name = split_type_name(type_name)
    share = _share_dir(package)  # lru_cache does not cache a miss (an exception)
    path = os.path.join(share, namespace, name + extension)
    if not os.path.isfile(path):
        raise DefinitionNotFoundError(f'no {extension} definition for {type_name!r} at {path}')
    return path, package


@functools.lru_cache(maxsize=None)
def _load_spec(type_name, extension):
    path, package = _interface_path(type_name, extension)
    with open(path, 'rb') as stream:
        text = stream.read().decode('utf-8')
    if extension == '.msg':
        deps = set()
        for match in _MSG_FIELD_TYPE_RE.finditer(text):
            dep = match.group(1)
            if dep in _PRIMITIVE_TYPES:
                continue
            deps.add(dep if '/' in dep else f'{package}/{dep}')
    else:
        deps = {match.group(1) for match in _IDL_INCLUDE_RE.finditer(text)}
    return text, tuple(sorted(deps))


def _full_text(root, extension):
    header = 'MSG: ' if extension == '.msg' else 'IDL: '
    seen = set()

    def append_recursive(type_name, depth):
        if depth <= 0:
            raise RecursionError(f'reached max recursion depth resolving definition of {root}')
        text, deps = _load_spec(type_name, extension)
        parts = [text]
        for dep in deps:
            if dep not in seen:
                seen.add(dep)
                parts.append('\n' + DELIMITER + header + dep + '\n')
                parts.append(append_recursive(dep, depth - 1))
        return ''.join(parts)

    return append_recursive(root, MAX_RECURSION_DEPTH)


@functools.lru_cache(maxsize=None)
def _definition(type_name):
    try:
        return 'ros2msg', _full_text(type_name, '.msg')
    except DefinitionNotFoundError:
        pass
    # rosbag2 falls back to IDL when any .msg in the tree is missing; the root gets a delimiter.
    text = DELIMITER + 'IDL: ' + type_name + '\n' + _full_text(type_name, '.idl')
    return 'ros2idl', text


def message_definition(type_name):
    """
    Return the full ``ros2msg`` definition text of an installed message type.

    Parameters
    ----------
    type_name : str
        e.g. ``'sensor_msgs/msg/Imu'`` (``'sensor_msgs/Imu'`` is accepted too).

    Returns
    -------
    str
        The concatenated definition, byte-identical to what rosbag2 Jazzy writes into the
        MCAP Schema ``data`` (2756 characters for ``sensor_msgs/msg/Imu``).

    Raises
    ------
    ValueError
        If `type_name` is malformed.
    DefinitionNotFoundError
        If the type or one of its dependencies is not installed.

    """
    return message_definition_with_encoding(type_name)[1]


def message_definition_with_encoding(type_name):
    """
    Return ``(schema_encoding, text)``: ``'ros2msg'``, or ``'ros2idl'`` if no .msg exists.

    See :func:`message_definition` for the parameters.
    """
    return _definition(normalize_type_name(type_name))


@functools.lru_cache(maxsize=None)
def _type_hash(type_name):
    path, _ = _interface_path(type_name, '.json')
    with open(path, 'rb') as stream:
        data = json.load(stream)
    for entry in data.get('type_hashes', ()):
        if entry.get('type_name') == type_name:
            return entry['hash_string']
    raise DefinitionNotFoundError(f'{path} holds no type hash for {type_name!r}')


def type_hash(type_name):
    """
    Return the RIHS01 type description hash of an installed interface.

    Parameters
    ----------
    type_name : str
        e.g. ``'sensor_msgs/msg/Imu'``.

    Returns
    -------
    str
        ``'RIHS01_<64 hex digits>'``, read from the ``.json`` next to the ``.msg``.

    Raises
    ------
    ValueError
        If `type_name` is malformed.
    DefinitionNotFoundError
        If the type is not installed.

    """
    return _type_hash(normalize_type_name(type_name))
