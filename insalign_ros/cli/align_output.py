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
``insalign align --output``: the node's ``/imu/data`` and status, written batch by batch.

Each input sample is written once a solution exists, corrected by the latest solution stamped
at or before it, exactly as if the whole bag had been aligned at once: a sample is held back
until no later solution can be stamped at or before it (two filter periods after it: the
aligner stamps a solution at the last sample of its interval, and an interval spans one
period), so memory stays one batch and two periods, whatever the bag's length.
"""

import dataclasses

import numpy as np

from insalign_ros.core.nav import frames
from insalign_ros.reporting import report

OUTPUT_IMU_TOPIC = '/imu/data'
OUTPUT_STATUS_TOPIC = '/fine_alignment/status'
ROW_FIELDS = ('stamp_ns', 'angular_velocity', 'linear_acceleration',
              'angular_velocity_covariance', 'linear_acceleration_covariance')
"""The input columns an output row needs (besides the frame id)."""


class OutputBag:
    """
    The output bag of ``insalign align``, fed the input batches and the solutions they made.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.mcap`` file.
    config : AlignmentConfig
        For the status messages.
    frame_id : str
        ``frame_id`` of the ``imu/data`` messages (that of the bag's last input message).
    world_frame : {'enu', 'ned'}
        World frame of the orientations.
    overwrite : bool
        Replace an existing file.

    Raises
    ------
    OSError
        If the file cannot be created.

    """

    def __init__(self, path, config, frame_id, world_frame='enu', overwrite=False):
        from insalign_ros.bag import BagWriter
        from insalign_ros.messages import status as alignment_msgs
        self._msgs = alignment_msgs
        self._config = config
        self._world_frame = world_frame
        self._frame_id = frame_id + ('_ned' if world_frame == 'ned' else '')
        self._hold_ns = 2 * int(round(config.filter_period_s * 1e9))
        self._newest_ns = None  # newest input stamp so far
        self._held = None  # input rows not written yet
        self._solutions = []  # the one in force at the held rows, and newer ones
        self._statuses = []  # solutions whose status follows the next rows written
        self._writer = BagWriter(path, flush_period_s=None, overwrite=overwrite)
        self._writer.add_topic(OUTPUT_IMU_TOPIC, alignment_msgs.IMU_TYPE, 'reliable')
        self._writer.add_topic(OUTPUT_STATUS_TOPIC, alignment_msgs.STATUS_TYPE, 'reliable')

    def add(self, data: dict, solutions: list) -> None:
        """Take one input batch (the :data:`ROW_FIELDS` of it) and the solutions it made."""
        rows = {key: data[key] for key in ROW_FIELDS}
        if self._held is not None:
            rows = {key: np.concatenate([self._held[key], rows[key]]) for key in ROW_FIELDS}
        self._solutions += solutions
        if rows['stamp_ns'].size:
            newest = int(rows['stamp_ns'].max())
            if self._newest_ns is None or newest > self._newest_ns:
                self._newest_ns = newest
        if self._newest_ns is None:
            self._held, self._statuses = rows, self._statuses + solutions
            return
        threshold = self._newest_ns - self._hold_ns
        final = rows['stamp_ns'] <= threshold
        self._held = {key: value[~final] for key, value in rows.items()}
        self._write_rows({key: value[final] for key, value in rows.items()})
        # Statuses one batch late: with one batch, every imu/data message comes first, as
        # when the bag was aligned at once.
        self._write_statuses()
        self._statuses = list(solutions)
        if self._solutions:  # rows to come are stamped after `threshold` (in order input)
            solution_t = np.array([s.t_ns for s in self._solutions], dtype=np.int64)
            first = int(np.searchsorted(solution_t, threshold, side='right')) - 1
            del self._solutions[:max(first, 0)]

    def set_latitude(self, latitude_rad: float) -> None:
        """Use this latitude [rad] in the statuses (the gyros' when none was given)."""
        if latitude_rad != self._config.latitude_rad:
            self._config = dataclasses.replace(self._config, latitude_rad=latitude_rad)

    def close(self) -> None:
        """Write what is held back and close the file."""
        if self._held is not None:
            self._write_rows(self._held)
            self._held = None
        self._write_statuses()
        self._writer.close()

    def abort(self) -> None:
        """Close the file without writing what is held back."""
        self._writer.close()

    def _write_statuses(self):
        for solution in self._statuses:
            summary = report.summary_of(solution, self._config)
            self._writer.write_message(OUTPUT_STATUS_TOPIC, self._msgs.status_msg(
                summary, solution.t_ns, self._frame_id), solution.t_ns)
        self._statuses = []

    def _write_rows(self, rows):
        from insalign_ros.bag import encode_imu_array
        solutions = self._solutions
        t_ns = rows['stamp_ns']
        if not (solutions and t_ns.size):
            return
        outputs = report.output_arrays(solutions, self._world_frame)
        solution_t = np.array([s.t_ns for s in solutions], dtype=np.int64)
        # The solution in force at each sample: the latest one stamped at or before it.
        index = np.searchsorted(solution_t, t_ns, side='right') - 1
        keep = index >= 0
        if not np.any(keep):
            return
        index = index[keep]
        gyro = rows['angular_velocity'][keep]
        accel = rows['linear_acceleration'][keep]
        gyro_cov = rows['angular_velocity_covariance'][keep].copy()
        accel_cov = rows['linear_acceleration_covariance'][keep].copy()
        if self._world_frame == 'ned':
            gyro, accel = frames.frd_from_flu(gyro), frames.frd_from_flu(accel)
            # FLU -> FRD flips the signs of the xy/xz off-diagonals too.
            gyro_cov = frames.cov_flu_from_frd(gyro_cov.reshape(-1, 3, 3)).reshape(-1, 9)
            accel_cov = frames.cov_flu_from_frd(accel_cov.reshape(-1, 3, 3)).reshape(-1, 9)
        gyro_cov[:, [0, 4, 8]] += outputs['gyro_bias_var'][index]
        accel_cov[:, [0, 4, 8]] += outputs['accel_bias_var'][index]
        encoded = encode_imu_array(
            t_ns[keep], self._frame_id, gyro=gyro - outputs['gyro_bias'][index],
            accel=accel - outputs['accel_bias'][index],
            orientation_xyzw=outputs['orientation_xyzw'][index],
            orientation_cov=outputs['orientation_covariance'][index], gyro_cov=gyro_cov,
            accel_cov=accel_cov)
        self._writer.write_many(OUTPUT_IMU_TOPIC, encoded, t_ns[keep])
