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
ROS 2 MCAP bags without rosbag2: schemas, a crash-safe writer, a fast reader, an Imu codec.

Nothing here imports rclpy at import time (only :meth:`BagWriter.write_message` does), so the
offline tools can read and write bags in any Python with numpy and zstandard.
"""

from insalign_ros.bag.imu_cdr import CdrDecodeError, decode_imu, decode_imu_buffer
from insalign_ros.bag.imu_cdr import decode_imu_segments, encode_imu, encode_imu_array
from insalign_ros.bag.qos import qos_profile, RELIABLE_QOS_YAML, resolve_qos
from insalign_ros.bag.qos import SENSOR_DATA_QOS_YAML, TRANSIENT_LOCAL_QOS_YAML
from insalign_ros.bag.reader import bag_summary, BagReadError, BagSummary, iter_bag
from insalign_ros.bag.reader import read_imu, ReadReport, TopicSummary
from insalign_ros.bag.schema import DefinitionNotFoundError, message_definition, type_hash
from insalign_ros.bag.writer import BagWriteError, BagWriter

__all__ = [
    'BagReadError', 'BagSummary', 'BagWriteError', 'BagWriter', 'CdrDecodeError',
    'DefinitionNotFoundError', 'RELIABLE_QOS_YAML', 'ReadReport', 'SENSOR_DATA_QOS_YAML',
    'TRANSIENT_LOCAL_QOS_YAML', 'TopicSummary', 'bag_summary', 'decode_imu', 'decode_imu_buffer',
    'decode_imu_segments', 'encode_imu', 'encode_imu_array', 'iter_bag', 'message_definition',
    'qos_profile', 'read_imu', 'resolve_qos', 'type_hash',
]
