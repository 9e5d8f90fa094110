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
The ``rosbag2`` Metadata record: rosbag2's ``metadata.yaml`` (BagMetadata version 9) in MCAP.

rosbag2_storage_mcap stores the bag's metadata in one Metadata record named ``rosbag2`` whose
``serialized_metadata`` value is the YAML that ``ros2 bag info`` and ``ros2 bag play`` read.
:func:`metadata_record` writes it the way yaml-cpp does (see
:func:`insalign_ros.bag.qos.yaml_cpp_dump`); :func:`ros_distro` reads back the one field the
reader reports.
"""

from insalign_ros.bag import qos as qos_mod
from insalign_ros.bag import records

RECORD_NAME = 'rosbag2'


def metadata_record(file_name, topics, message_count, start, end, custom_data, ros_distro):
    """
    Return the ``rosbag2`` Metadata record of a single-file bag.

    Parameters
    ----------
    file_name : str
        Base name of the ``.mcap`` file.
    topics : list of tuple
        ``(name, type name, offered QoS profiles (list of dict), type hash, message count)``.
    message_count : int
        Messages in the bag.
    start, end : int or None
        Earliest and latest log time [ns since the epoch]; None for an empty bag.
    custom_data : dict of str to str or None
        rosbag2 ``custom_data``.
    ros_distro : str
        e.g. ``'jazzy'``.

    Returns
    -------
    bytes
        The record.

    """
    start_ns = start if start is not None else 0
    duration = (end - start) if start is not None else 0
    text = qos_mod.yaml_cpp_dump({
        'version': 9,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start_ns},
        'message_count': message_count,
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': name,
                'type': type_name,
                'serialization_format': 'cdr',
                'offered_qos_profiles': profiles,
                'type_description_hash': thash,
            },
            'message_count': count,
        } for name, type_name, profiles, thash, count in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start_ns},
                   'duration': {'nanoseconds': duration},
                   'message_count': message_count}],
        'custom_data': custom_data,
        'ros_distro': ros_distro,
    })
    return records.metadata_record(RECORD_NAME, (('serialized_metadata', text),))


def ros_distro(metadata):
    """Return the ``ros_distro`` of a decoded ``rosbag2`` Metadata record ('' if absent)."""
    text = metadata.get('serialized_metadata', '')
    for line in text.splitlines():
        if line.startswith('ros_distro:'):
            return line.split(':', 1)[1].strip().strip('"')
    return metadata.get('ROS_DISTRO', '')
