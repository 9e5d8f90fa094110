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
"""Without a heading, no update splits the tilt from a horizontal accelerometer bias."""

import dataclasses
import math

import numpy as np

from helpers import perfect_measurements
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import tilt_bias
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import earth, error_model, frames, imu_errors

L = math.radians(51.08)
G = float(np.linalg.norm(earth.gravity_n(L)))
RPH = np.radians([3.0, -2.0, 40.0])


def test_the_mapped_gain_keeps_what_the_zupt_sees_and_moves_no_horizontal_bias():
    rng = np.random.default_rng(3)
    C = frames.rot_nb_from_rph(*RPH).as_matrix()[None]
    M = tilt_bias.gain_map(C, G, 13, [True])[0]
    np.testing.assert_array_equal(tilt_bias.gain_map(C, G, 13, [False])[0], np.eye(13))
    dx = rng.normal(size=(13, 20))  # any corrections
    mapped = M @ dx
    bias_n = C[0] @ mapped[error_model.BA]  # NED projection of the bias corrections
    np.testing.assert_allclose(bias_n[:2], 0.0, atol=1e-12)
    np.testing.assert_allclose(bias_n[2], (C[0] @ dx[error_model.BA])[2], atol=1e-12)
    # What the ZUPT sees at rest: g phi_E + (C B)_N, -g phi_N + (C B)_E, unchanged.
    for x in (dx, mapped):
        seen = np.array([G * x[4] + (C[0] @ x[error_model.BA])[0],
                         -G * x[3] + (C[0] @ x[error_model.BA])[1]])
        if x is dx:
            expected = seen
    np.testing.assert_allclose(seen, expected, atol=1e-12)
    np.testing.assert_array_equal(mapped[error_model.BG], dx[error_model.BG])
    np.testing.assert_array_equal(mapped[error_model.DV], dx[error_model.DV])


def drifting_gyro_run(heading_known):
    """MEMS at rest whose x gyro steps by 0.05 deg/s (one ADIS16405 LSB) for 60 s."""
    config = dataclasses.replace(AlignmentConfig(latitude_rad=L).with_sensor(
        imu_errors.GRADES['mems']), initial_attitude_sd_rad=(0.02, 0.02, 0.1))
    rot = frames.rot_nb_from_rph(*RPH)
    filt = FineAlignmentFilter(config, rot, heading_known)
    filt.earth_rate_blind = np.array([True])  # an offset removed (the aligner sets it)
    f_b, w_b = perfect_measurements(rot, L)
    bias_n = []
    for k in range(600):
        w = w_b + (np.radians([0.05, 0.0, 0.0]) if 100 <= k < 160 else 0.0)
        filt.step(w[None] * 1.0, f_b[None] * 1.0, 1.0)
        bias_n.append(filt.C_nb[0] @ filt.x[0, error_model.BA])
    C, P = filt.C_nb[0], filt.P[0, error_model.BA, error_model.BA]
    variance = np.array([C[0] @ P @ C[0], C[1] @ P @ C[1]]) / config.accel_bias_sd ** 2
    return np.array(bias_n), variance


def test_a_gyro_drift_moves_the_bias_estimate_only_with_a_heading():
    # The step's tilt excursion is seen by the ZUPTs: without a heading none of it goes to the
    # horizontal bias estimate, nor does its variance (the prior) shrink; with a heading the
    # filter splits the two (gyrocompass couplings), as it may.
    bias_unknown, variance_unknown = drifting_gyro_run(False)
    bias_known, variance_known = drifting_gyro_run(True)
    # (projected with the estimate's attitude; the map uses the linearization's: 1e-8 apart)
    np.testing.assert_allclose(bias_unknown[:, :2], 0.0, atol=1e-6)
    assert np.max(np.abs(bias_known[:, :2])) > 1e-4
    assert np.all(variance_unknown >= 1.0 - 1e-3)  # the prior (its walk adds 4e-4)
    assert np.all(variance_known < 0.99)  # measured 0.94
