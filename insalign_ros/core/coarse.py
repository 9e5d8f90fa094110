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
"""Analytic coarse alignment at rest, and the physical accuracy floors of static alignment."""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core import earth, frames


def _triad(primary, secondary):
    """Orthonormal triad (as matrix columns) from two non-parallel vectors, shape (..., 3, 3)."""
    t1 = primary / np.linalg.norm(primary, axis=-1, keepdims=True)
    t2 = np.cross(primary, secondary)
    t2 = t2 / np.linalg.norm(t2, axis=-1, keepdims=True)
    return np.stack([t1, t2, np.cross(t1, t2)], axis=-1)


def coarse_align(f_b_mean, omega_ib_b_mean, latitude_rad) -> Rotation:
    """Gyrocompass-and-level attitude FRD -> NED from mean specific force and rate at rest.

    TRIAD with gravity as the primary vector (exact levelling) and Earth rate for heading.
    ``f_b_mean`` [m/s^2] and ``omega_ib_b_mean`` [rad/s] are FRD, shape ([runs,] 3).
    """
    up_b = -np.asarray(f_b_mean, dtype=float)
    up_n = np.array([0.0, 0.0, 1.0])  # -f_n / |f_n|: gravity reaction points up, NED z down
    M_b = _triad(up_b, np.asarray(omega_ib_b_mean, dtype=float))
    M_n = _triad(up_n, earth.omega_ie_n(latitude_rad))
    return Rotation.from_matrix(M_n @ np.swapaxes(M_b, -1, -2))


def level(f_b_mean, heading_rad) -> Rotation:
    """Attitude from the gravity direction alone, with a given heading [rad] (FRD -> NED)."""
    f = -np.asarray(f_b_mean, dtype=float)
    roll = np.arctan2(f[..., 1], f[..., 2])
    pitch = np.arctan2(-f[..., 0], np.hypot(f[..., 1], f[..., 2]))
    return frames.rot_nb_from_rph(roll, pitch, heading_rad)


def coarse_heading_sd(gyro_bias_sd, gyro_arw, duration_s, latitude_rad) -> float:
    """Predicted 1-sigma heading error of :func:`coarse_align` [rad] (first order).

    The horizontal Earth rate ``Omega cos L`` is sensed through a gyro error of bias plus
    the angle random walk averaged over the window, ``ARW / sqrt(T)``.
    """
    horizontal_rate = earth.OMEGA_IE * abs(math.cos(latitude_rad))
    rate_error = math.hypot(gyro_bias_sd, gyro_arw / math.sqrt(max(duration_s, 1e-9)))
    return rate_error / horizontal_rate


def heading_floor(gyro_bias_sd, latitude_rad) -> float:
    """Gyrocompass floor of heading ``D_E / (Omega cos L)`` [rad]: the east gyro drift is
    indistinguishable from the east component of Earth rate (unobservable in case 1)."""
    return gyro_bias_sd / (earth.OMEGA_IE * abs(math.cos(latitude_rad)))


def tilt_floor(accel_bias_sd, latitude_rad, height_m=0.0) -> float:
    """Levelling floor ``B / g`` [rad]: a horizontal accelerometer bias is indistinguishable
    from a tilt (B_N, B_E unobservable)."""
    return accel_bias_sd / earth.normal_gravity(latitude_rad, height_m)
