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
"""WGS-84 Earth model: radii of curvature, normal gravity with height, Earth rate in NED."""

import numpy as np

A = 6378137.0
"""WGS-84 semi-major axis [m]."""
F = 1.0 / 298.257223563
"""WGS-84 flattening [-]."""
E2 = F * (2.0 - F)
"""WGS-84 first eccentricity squared [-]."""
OMEGA_IE = 7.292115e-5
"""Earth rotation rate w.r.t. inertial space [rad/s]."""
GM = 3.986004418e14
"""WGS-84 gravitational constant [m^3/s^2]."""

_GAMMA_E = 9.7803253359  # normal gravity at the equator [m/s^2]
_K_SOMIGLIANA = 0.00193185265241
_M = OMEGA_IE ** 2 * A ** 2 * A * (1.0 - F) / GM


def check_latitude(latitude_rad: float) -> float:
    """Return the latitude as float after checking it is finite and within +-90 deg."""
    latitude_rad = float(latitude_rad)
    if not np.isfinite(latitude_rad) or abs(latitude_rad) > np.pi / 2:
        raise ValueError(
            f'`latitude` must be finite and within [-90, 90] deg, got '
            f'{np.degrees(latitude_rad)} deg')
    return latitude_rad


def radii_of_curvature(latitude_rad: float) -> tuple[float, float]:
    """Meridian (north-south) and prime-vertical (east-west) radii of curvature [m]."""
    s2 = np.sin(latitude_rad) ** 2
    w = np.sqrt(1.0 - E2 * s2)
    return A * (1.0 - E2) / w ** 3, A / w


def normal_gravity(latitude_rad: float, height_m: float = 0.0) -> float:
    """
    Magnitude of WGS-84 normal gravity (gravitation plus centrifugal) [m/s^2].

    Somigliana's formula on the ellipsoid with the second-order height correction
    (NIMA TR8350.2, eq. 4-1 and 4-3).
    """
    s2 = np.sin(latitude_rad) ** 2
    gamma0 = _GAMMA_E * (1.0 + _K_SOMIGLIANA * s2) / np.sqrt(1.0 - E2 * s2)
    h = float(height_m)
    return float(gamma0 * (1.0 - 2.0 / A * (1.0 + F + _M - 2.0 * F * s2) * h
                           + 3.0 / A ** 2 * h ** 2))


def gravity_n(latitude_rad: float, height_m: float = 0.0) -> np.ndarray:
    """Return the normal gravity vector in NED [m/s^2], shape (3,): (0, 0, +g), down."""
    return np.array([0.0, 0.0, normal_gravity(latitude_rad, height_m)])


def omega_ie_n(latitude_rad: float) -> np.ndarray:
    """Earth rate w.r.t. inertial space in NED [rad/s], shape (3,)."""
    return OMEGA_IE * np.array([np.cos(latitude_rad), 0.0, -np.sin(latitude_rad)])
