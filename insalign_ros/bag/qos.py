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
rosbag2 QoS profiles as YAML, in the exact form rosbag2 Jazzy writes them.

rosbag2 stores the offered QoS of every topic twice: as a YAML *string* in the MCAP channel
metadata ``offered_qos_profiles``, and as a nested YAML list in the BagMetadata (``metadata.yaml``
or the MCAP ``rosbag2`` metadata record). Jazzy writes BagMetadata version 9, where the policies
are names (``reliable``, ``best_effort``, ``volatile``...), not the integers of version <= 8;
reading a version-9 bag, ``ros2 bag play`` parses the channel string as names too, so both places
must use names. Readers such as rosbags match the two, so they must describe the same profiles.

A profile recorded by ``ros2 bag record`` from a live publisher has ``history: unknown`` and
``depth: 0`` (DDS discovery does not carry them) and infinite durations, which rmw reports as
``sec: 9223372036, nsec: 854775807``; the helpers here default to exactly that.
"""

import re

INFINITE_DURATION = {'sec': 9223372036, 'nsec': 854775807}  # RMW_DURATION_INFINITE

HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_topic', 'unknown', 'best_available')

_PLAIN_RE = re.compile(r'^[A-Za-z0-9_/.][A-Za-z0-9_/.\-]*$')
_YAML_SPECIAL = frozenset(('~', 'null', 'true', 'false', 'yes', 'no', 'on', 'off', 'y', 'n'))


def qos_profile(reliability='reliable', durability='volatile', *, history='unknown', depth=0,
                liveliness='automatic', deadline=None, lifespan=None,
                liveliness_lease_duration=None, avoid_ros_namespace_conventions=False):
    """
    Build one offered QoS profile as the dict rosbag2 Jazzy serializes.

    Parameters
    ----------
    reliability : str
        ``'reliable'`` or ``'best_effort'`` (or another rmw name, see ``RELIABILITY``).
    durability : str
        ``'volatile'`` or ``'transient_local'``.
    history : str
        ``'unknown'`` as recorded from a live publisher, or ``'keep_last'`` / ``'keep_all'``.
    depth : int
        History depth [messages]; 0 when `history` is ``'unknown'``.
    liveliness : str
        ``'automatic'`` or ``'manual_by_topic'``.
    deadline, lifespan, liveliness_lease_duration : dict or None
        ``{'sec': int, 'nsec': int}``; None means infinite.
    avoid_ros_namespace_conventions : bool
        As in rmw.

    Returns
    -------
    dict
        Keys in rosbag2's order: history, depth, reliability, durability, deadline, lifespan,
        liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions.

    Raises
    ------
    ValueError
        If a policy name is unknown or `depth` is negative.

    """
    for name, value, allowed in (('history', history, HISTORY),
                                 ('reliability', reliability, RELIABILITY),
                                 ('durability', durability, DURABILITY),
                                 ('liveliness', liveliness, LIVELINESS)):
        if value not in allowed:
            raise ValueError(f'`{name}` must be one of {allowed}, got {value!r}')
    if not isinstance(depth, int) or depth < 0:
        raise ValueError(f'`depth` must be a non-negative int [messages], got {depth!r}')
    return {
        'history': history,
        'depth': depth,
        'reliability': reliability,
        'durability': durability,
        'deadline': dict(deadline or INFINITE_DURATION),
        'lifespan': dict(lifespan or INFINITE_DURATION),
        'liveliness': liveliness,
        'liveliness_lease_duration': dict(liveliness_lease_duration or INFINITE_DURATION),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def _scalar(value):
    if value is None:
        return '~'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if _PLAIN_RE.match(text) and text.lower() not in _YAML_SPECIAL and not _is_number(text):
        return text
    escaped = text.replace('\\', '\\\\').replace('"', '\\"').replace('\n', '\\n')
    return f'"{escaped}"'


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _emit(value, indent, lines, prefix):
    """Append block-style lines for `value`; `prefix` is the text before the first line."""
    pad = ' ' * indent
    if isinstance(value, dict) and value:
        first = True
        for key, item in value.items():
            head = (prefix if first else pad) + f'{key}:'
            first = False
            _emit_child(item, indent, lines, head)
    elif isinstance(value, (list, tuple)) and value:
        first = True
        for item in value:
            head = (prefix if first else pad) + '- '
            first = False
            if isinstance(item, (dict, list, tuple)) and item:
                _emit(item, indent + 2, lines, head)
            else:
                lines.append(head + _flow_or_scalar(item))
    else:
        lines.append(prefix + _flow_or_scalar(value))


def _emit_child(item, indent, lines, head):
    if isinstance(item, (dict, list, tuple)):
        # yaml-cpp puts a block collection, and an empty one ('[]', '{}'), on the next line.
        lines.append(head)
        _emit(item, indent + 2, lines, ' ' * (indent + 2))
    else:
        lines.append(head + ' ' + _flow_or_scalar(item))


def _flow_or_scalar(value):
    if isinstance(value, dict):
        return '{}'
    if isinstance(value, (list, tuple)):
        return '[]'
    return _scalar(value)


def yaml_cpp_dump(value):
    """
    Serialize dicts, lists and scalars the way yaml-cpp's ``YAML::Dump`` does (block style).

    Maps keep their insertion order, nested sequences are indented by two spaces, an empty
    collection goes on its own line as ``[]`` / ``{}``, empty strings become ``""``, None
    becomes ``~``, and there is no trailing newline.

    Parameters
    ----------
    value : dict, list or scalar
        The document.

    Returns
    -------
    str
        The YAML text.

    """
    lines = []
    _emit(value, 0, lines, '')
    return '\n'.join(lines)


def offered_qos_yaml(profiles):
    """
    Serialize a list of QoS profile dicts into the channel-metadata string.

    Parameters
    ----------
    profiles : list of dict
        Profiles from :func:`qos_profile`.

    Returns
    -------
    str
        The YAML string rosbag2 writes as the MCAP channel metadata ``offered_qos_profiles``.

    """
    return yaml_cpp_dump(list(profiles))


RELIABLE_PROFILES = (qos_profile('reliable', 'volatile'),)
SENSOR_DATA_PROFILES = (qos_profile('best_effort', 'volatile'),)
TRANSIENT_LOCAL_PROFILES = (qos_profile('reliable', 'transient_local'),)
RELIABLE_QOS_YAML = offered_qos_yaml(RELIABLE_PROFILES)
SENSOR_DATA_QOS_YAML = offered_qos_yaml(SENSOR_DATA_PROFILES)
TRANSIENT_LOCAL_QOS_YAML = offered_qos_yaml(TRANSIENT_LOCAL_PROFILES)

_NAMED = {
    'reliable': RELIABLE_PROFILES,
    'sensor_data': SENSOR_DATA_PROFILES,
    'best_effort': SENSOR_DATA_PROFILES,
    'transient_local': TRANSIENT_LOCAL_PROFILES,
}


def resolve_qos(qos):
    """
    Turn a QoS argument into ``(channel_yaml_string, list_of_profile_dicts)``.

    Parameters
    ----------
    qos : str or list of dict
        ``'reliable'``, ``'sensor_data'`` (alias ``'best_effort'``), ``'transient_local'``,
        a YAML string in rosbag2's format, or a list of profile dicts. An empty string or list
        means "no offered profile" (``'[]'``, what yaml-cpp makes of an empty list).

    Returns
    -------
    tuple
        ``(str, list of dict)``; the string goes into the channel metadata, the list into the
        BagMetadata. A custom string is kept verbatim, so it must describe the same profiles.

    Raises
    ------
    ValueError
        If `qos` is neither a known name nor a YAML list of profile maps.

    """
    if isinstance(qos, str) and qos in _NAMED:
        profiles = [dict(p) for p in _NAMED[qos]]
        return offered_qos_yaml(profiles), profiles
    if isinstance(qos, str):
        if not qos.strip():
            return '[]', []
        import yaml  # lazily: 0.03 s of every bag reader's start-up, needed only here
        try:
            profiles = yaml.safe_load(qos)
        except yaml.YAMLError as err:
            raise ValueError(f'`qos` is not valid YAML: {err}') from None
        if not isinstance(profiles, list) or not all(isinstance(p, dict) for p in profiles):
            raise ValueError(
                f'`qos` must be one of {sorted(_NAMED)} or a YAML list of QoS maps, got {qos!r}')
        return qos, profiles
    if isinstance(qos, (list, tuple)) and all(isinstance(p, dict) for p in qos):
        profiles = [dict(p) for p in qos]
        return offered_qos_yaml(profiles), profiles
    raise ValueError(
        f'`qos` must be one of {sorted(_NAMED)}, a YAML string or a list of dicts, got {qos!r}')
