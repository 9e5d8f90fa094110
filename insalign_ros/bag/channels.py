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
The topics of a bag being written: one Schema record per type, one Channel per topic.

:class:`Channels` numbers schemas and channels from 1 in the order they are added, keeps their
records (the summary section repeats them), the message count and next sequence number of
each channel, and finds a channel by its topic with or without the leading ``/``.
"""

from insalign_ros.bag import schema as schema_mod
from insalign_ros.bag.records import channel_record, schema_record


def topic_name(topic):
    """Return `topic` with a leading ``/``; ValueError if it is not a non-empty name."""
    if not isinstance(topic, str) or not topic.strip('/'):
        raise ValueError(f'`topic` must be a non-empty topic name, got {topic!r}')
    return topic if topic.startswith('/') else '/' + topic


class Channels:
    """
    Schemas and channels of one bag.

    Attributes
    ----------
    topics : list of tuple
        ``(channel id, topic, type name, QoS profiles, type hash, Channel record)``.
    counts : dict of int to int
        Messages written per channel id.
    seq : dict of int to int
        Next sequence number per channel id (u32, wraps).

    """

    def __init__(self):
        self._schemas = {}  # type name -> (id, record bytes)
        self._ids = {}  # topic (with and without leading '/') -> channel id
        self.topics = []
        self.counts = {}
        self.seq = {}

    def add(self, name, type_name, qos_yaml, profiles, definition, type_hash, out):
        """
        Register topic `name` (with its ``/``); append new Schema/Channel records to `out`.

        `type_name` is normalized, `qos_yaml` and `profiles` are what
        :func:`insalign_ros.bag.qos.resolve_qos` returns; `definition` and `type_hash` are
        those of ``BagWriter.add_topic``. Returns the channel id (the existing one for a topic
        added before with the same type; ValueError for another type).
        """
        if name in self._ids:
            cid = self._ids[name]
            existing = next(t for t in self.topics if t[0] == cid)
            if existing[2] != type_name:
                raise ValueError(f'`topic` {name!r} already has type {existing[2]}, '
                                 f'not {type_name}')
            return cid
        if type_name not in self._schemas:
            encoding, text = (definition if definition is not None
                              else schema_mod.message_definition_with_encoding(type_name))
            sid = len(self._schemas) + 1
            rec = schema_record(sid, type_name, encoding, text)
            self._schemas[type_name] = (sid, rec)
            out += rec
        if type_hash is None:
            try:
                type_hash = schema_mod.type_hash(type_name)
            except schema_mod.DefinitionNotFoundError:
                type_hash = ''
        cid = len(self.topics) + 1
        rec = channel_record(cid, self._schemas[type_name][0], name, 'cdr',
                             (('offered_qos_profiles', qos_yaml),
                              ('topic_type_hash', type_hash)))
        out += rec
        self.topics.append((cid, name, type_name, profiles, type_hash, rec))
        self._ids[name] = cid
        self._ids[name[1:]] = cid
        self.counts[cid] = 0
        self.seq[cid] = 0
        return cid

    def id_of(self, topic):
        """Return the channel id of `topic` (leading ``/`` optional); ValueError if unknown."""
        try:
            return self._ids[topic]
        except (KeyError, TypeError):
            known = sorted(t[1] for t in self.topics)
            raise ValueError(f'`topic` {topic!r} was not added with add_topic(); '
                             f'known topics: {known}') from None

    def take_seq(self, cid, k=1):
        """Return the sequence number of the next message of `cid`, and reserve `k` of them."""
        seq = self.seq[cid]
        self.seq[cid] = (seq + k) & 0xFFFFFFFF
        return seq

    def schema_records(self):
        """Return the Schema records, in id order."""
        return [rec for _, rec in self._schemas.values()]

    def channel_records(self):
        """Return the Channel records, in id order."""
        return [t[5] for t in self.topics]

    def metadata_topics(self):
        """Return (topic, type name, QoS profiles, type hash, message count) per channel."""
        return [(name, type_name, profiles, thash, self.counts[cid])
                for cid, name, type_name, profiles, thash, _ in self.topics]
