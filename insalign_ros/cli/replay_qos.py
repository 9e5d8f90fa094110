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
The QoS ``insalign replay`` publishes a topic with: the one its publishers offered when recorded.

As rosbag2 does (``Rosbag2QoS::adapt_offer_to_recorded_offers``): the reliability, durability and
history depth of the channel's ``offered_qos_profiles``; a topic without a usable profile, or
whose publishers offered different ones, gets reliable, volatile, keep-last
:data:`DEFAULT_DEPTH`, with a warning.
"""

from insalign_ros.bag.qos import DURABILITY, HISTORY, RELIABILITY, resolve_qos

DEFAULT_DEPTH = 100
"""History depth when the recorded profile has none (``history: unknown``, depth 0)."""


def _policy(value, names):
    """Return a recorded policy (name, or rmw integer in bags of version <= 8) as a name."""
    if isinstance(value, bool):
        return 'unknown'
    if isinstance(value, int):
        return names[value] if 0 <= value < len(names) else 'unknown'
    return str(value).strip().lower()


def recorded_qos(offered_qos_profiles: str):
    """
    Playback QoS settings from a channel's ``offered_qos_profiles`` YAML.

    Returns
    -------
    settings : dict
        ``reliability`` ('reliable' / 'best_effort'), ``durability`` ('volatile' /
        'transient_local'), ``history`` ('keep_last' / 'keep_all'), ``depth`` (int).
    warning : str
        Why the default profile was used ('' if the recorded one was).

    """
    default = {'reliability': 'reliable', 'durability': 'volatile', 'history': 'keep_last',
               'depth': DEFAULT_DEPTH}
    try:
        _, profiles = resolve_qos(offered_qos_profiles or '')
    except ValueError:
        return default, 'unreadable offered_qos_profiles; using reliable, volatile, depth 100'
    if not profiles:
        return default, 'no offered QoS recorded; using reliable, volatile, depth 100'
    keys = set()
    for profile in profiles:
        keys.add((_policy(profile.get('reliability', 'unknown'), RELIABILITY),
                  _policy(profile.get('durability', 'unknown'), DURABILITY)))
    if len(keys) > 1:
        return default, ('publishers offered different QoS profiles; using reliable, volatile, '
                         'depth 100')
    reliability, durability = keys.pop()
    settings = dict(default)
    if reliability == 'best_effort':
        settings['reliability'] = 'best_effort'
    if durability == 'transient_local':
        settings['durability'] = 'transient_local'
    first = profiles[0]
    history = _policy(first.get('history', 'unknown'), HISTORY)
    depth = first.get('depth', 0)
    if history == 'keep_all':
        settings['history'] = 'keep_all'
    elif history == 'keep_last' and isinstance(depth, int) and depth > 0:
        settings['depth'] = depth
    return settings, ''


def qos_profile(settings: dict):
    """Build the rclpy ``QoSProfile`` of :func:`recorded_qos` settings."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=(HistoryPolicy.KEEP_ALL if settings['history'] == 'keep_all'
                 else HistoryPolicy.KEEP_LAST),
        depth=settings['depth'],
        reliability=(ReliabilityPolicy.BEST_EFFORT if settings['reliability'] == 'best_effort'
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL
                    if settings['durability'] == 'transient_local'
                    else DurabilityPolicy.VOLATILE))
