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
ROS messages of the aligner's outputs (AlignmentStatus) from report summaries.

No frame conversion happens here: :mod:`insalign_ros.reporting.report` (through
:mod:`insalign_ros.core.nav.frames`) has already put everything on REP-103 axes.
"""

import math

from geometry_msgs.msg import Vector3
from insalign_interfaces.msg import AlignmentStatus

from insalign_ros.messages import imu as messages

STATUS_TYPE = 'insalign_interfaces/msg/AlignmentStatus'
IMU_TYPE = 'sensor_msgs/msg/Imu'


def _vector3(values) -> Vector3:
    return Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def status_msg(summary, stamp_ns: int, frame_id: str) -> AlignmentStatus:
    """
    Build an AlignmentStatus from an :class:`~insalign_ros.reporting.summary.AlignmentSummary`.

    Of a solution (:func:`~insalign_ros.reporting.report.summary_of`) or a waiting one.
    """
    msg = AlignmentStatus()
    msg.header = messages.header(stamp_ns, frame_id)
    msg.phase = int(summary.phase)
    msg.heading_aided = bool(summary.heading_aided)
    msg.heading_observable = bool(summary.heading_observable)
    msg.stationary = bool(summary.stationary)
    for name in ('roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
                 'heading_sigma_deg', 'heading_floor_deg', 'tilt_floor_deg', 'last_nis',
                 'elapsed_s'):
        setattr(msg, name, float(getattr(summary, name)))
    msg.accel_bias = _vector3(summary.accel_bias_mps2)
    msg.accel_bias_sigma = _vector3(summary.accel_bias_sigma_mps2)
    msg.gyro_bias = _vector3(summary.gyro_bias_radps)
    msg.gyro_bias_sigma = _vector3(summary.gyro_bias_sigma_radps)
    msg.velocity_error = _vector3(summary.velocity_error_enu_mps)
    msg.last_nis_dof = int(summary.last_nis_dof)
    msg.zero_rate_active = bool(summary.zero_rate_active)
    sigma = summary.zero_rate_sigma_urad
    msg.zero_rate_sigma_urad = math.nan if sigma is None else float(sigma)
    msg.samples_processed = int(summary.samples)
    msg.samples_rejected = int(summary.rejected_samples)
    msg.message = summary.message
    if hasattr(msg, 'moving'):  # interfaces built from this tree (make rebuilds them)
        msg.moving = bool(summary.moving)
        msg.motion_events = int(summary.motion_events)
        msg.motion_duration_s = float(summary.motion_s)
    return msg
