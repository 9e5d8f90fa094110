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
"""What the live node publishes through a short drive: imu/data keeps flowing and honest."""

import dataclasses
import math

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim, motion_profile as mp
from insalign_ros.node.live_alignment import LiveAlignment

L = math.radians(35.7)
RATE = 50.0


def test_imu_data_follows_a_drive_with_an_honest_covariance():
    profile = mp.MotionProfile([mp.Segment.make('drive', 5.0, 60.0, accel_mps2=0.5),
                                mp.Segment.make('drive', 10.0, None, turn_deg=-90.0),
                                mp.Segment.make('drive', 5.0, None, accel_mps2=-0.5)])
    spec = imu_errors.GRADES['paper']
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([4.0, -3.0, 137.0]), 100.0,
                                       RATE, spec, 8, motion=profile)
    config = dataclasses.replace(AlignmentConfig(latitude_rad=L).with_sensor(spec),
                                 stationarity_detector=True, max_motion_s=30.0)
    live = LiveAlignment(config)
    t_ns = 1_700_000_000 * 10 ** 9 + np.round(data.t_s * 1e9).astype(np.int64)
    accel, gyro = frames.flu_from_frd(data.f_b), frames.flu_from_frd(data.omega_ib_b)
    doubles = [0.0] * 37
    worst, outputs, moving_summaries = 0.0, 0, 0
    for k in range(t_ns.size):
        _, _, event = live.feed(int(t_ns[k]), accel[k], gyro[k])
        assert event is None or event[0] != 'reset'
        out = live.output_doubles(doubles)
        if outputs == 0 and out is None:  # before the first fine solution
            continue
        assert out is not None  # never dropped once fine alignment runs
        outputs += 1
        moving_summaries += bool(live.summary.moving)
        if not 59.0 <= data.t_s[k] <= 85.0:
            continue
        rot_true = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(*data.rph_true[k]))
        phi = (rot_true * Rotation.from_quat(out[:4]).inv()).as_rotvec()
        P = np.reshape(out[4:13], (3, 3))
        worst = max(worst, float(phi @ np.linalg.solve(P, phi)))
    assert outputs > 80 * RATE
    assert moving_summaries > 15 * RATE
    # NEES of 3 dof below its 99.99 % point (21.1) at every sample through the drive
    assert worst < 21.1, worst
    assert live.summary.motion_events >= 1 and not live.summary.moving
