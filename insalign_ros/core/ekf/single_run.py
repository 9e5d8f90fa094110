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
The fine filter's single-run fast paths: small 3-D maths on Python floats.

With one run, a numpy call on a 3-vector costs 1-2 us and scipy's ``Rotation`` 20-30 us, far
more than the arithmetic. Each function here does the same arithmetic on floats:

- :func:`heading_jacobian` is bit for bit what :mod:`insalign_ros.core.nav.error_model`
  computes (the same element-wise operations in the same order; ``test/core/test_single_run.py``
  compares the bits on random inputs; scipy's DCM on floats is
  :func:`insalign_ros.core.nav.rotvec.rotvec_to_dcm`);
- :func:`mechanize`, :func:`update_position` and :func:`quadratic_form` are the strapdown
  and covariance formulas summed in their own order (last-bit differences from numpy's);
- :func:`accelerating` and :func:`zupt_nis` feed only yes/no decisions (a threshold): they
  sum in their own order, which can move a result by an ulp, so a decision could differ only
  when a value ties its threshold to 1e-16.
"""

import math

import numpy as np


def heading_jacobian(C_nb):
    """Return ``error_model.heading_jacobian`` of one DCM (nested lists or array) as a list."""
    c00, c10, c20 = float(C_nb[0][0]), float(C_nb[1][0]), float(C_nb[2][0])
    scale = c20 / (c00 * c00 + c10 * c10)
    return [c00 * scale, c10 * scale, -1.0]


def accelerating(C_nb, dv_b, T, g_n, threshold_mps2):
    """
    Return whether ``|C_nb dv_b / T + g_n|`` exceeds ``threshold_mps2``.

    ``C_nb`` (3, 3) and ``dv_b`` (3,) [m/s] over ``T`` [s]: the interval's mean specific force
    in NED against gravity ``g_n`` [m/s^2].
    """
    (a, b, c), (d, e, f), (g, h, k) = C_nb
    x, y, z = dv_b
    e0 = (a * x + b * y + c * z) / T + g_n[0]
    e1 = (d * x + e * y + f * z) / T + g_n[1]
    e2 = (g * x + h * y + k * z) / T + g_n[2]
    return math.sqrt(0.0 + e0 * e0 + e1 * e1 + e2 * e2) > threshold_mps2


def zupt_nis(S, nu):
    """Return ``nu^T S^-1 nu`` of a symmetric 3 x 3 ``S`` (nested lists) and a 3-vector."""
    (a, b, c), (_, d, e), (_, _, f) = S
    # The adjugate of a symmetric matrix: S^-1 = adj / det.
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    x, y, z = nu
    return (x * (A * x + B * y + C * z) + y * (B * x + D * y + E * z)
            + z * (C * x + E * y + F * z)) / det


def mechanize(v_n, C_nb, dv_b, g_n, omega_ie_n, tan_latitude, radii_h, T):
    """
    One run's velocity update and transport rate (``nav.strapdown``, eq. 4) on floats.

    ``v_n`` (3,) NED [m/s] and ``C_nb`` (3 x 3) at the interval's start, ``dv_b`` (3,) FRD
    [m/s], ``g_n`` and ``omega_ie_n`` (3,) NED [m/s^2, rad/s], ``tan_latitude`` of the
    configured site, ``radii_h`` its meridian and prime-vertical radii plus the height [m],
    ``T`` [s]. Returns the new ``v_n`` and ``omega_en_n`` [rad/s] (lists of 3): the same
    equations as :func:`~insalign_ros.core.nav.strapdown.update_velocity` and
    :func:`~insalign_ros.core.nav.strapdown.transport_rate_n`, summed in their own order.
    """
    v0, v1, v2 = v_n
    r_n, r_e = radii_h
    wn0, wn1, wn2 = v1 / r_e, -v0 / r_n, -v1 * tan_latitude / r_e
    (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = C_nb
    x, y, z = dv_b
    d0 = c00 * x + c01 * y + c02 * z
    d1 = c10 * x + c11 * y + c12 * z
    d2 = c20 * x + c21 * y + c22 * z
    ie0, ie1, ie2 = omega_ie_n
    a0, a1, a2 = (ie0 + wn0) * T, (ie1 + wn1) * T, (ie2 + wn2) * T  # frame turn over T
    c0, c1, c2 = 2.0 * ie0 + wn0, 2.0 * ie1 + wn1, 2.0 * ie2 + wn2  # Coriolis rate
    return [v0 + d0 - 0.5 * (a1 * d2 - a2 * d1) + (g_n[0] - (c1 * v2 - c2 * v1)) * T,
            v1 + d1 - 0.5 * (a2 * d0 - a0 * d2) + (g_n[1] - (c2 * v0 - c0 * v2)) * T,
            v2 + d2 - 0.5 * (a0 * d1 - a1 * d0) + (g_n[2] - (c0 * v1 - c1 * v0)) * T], \
        [wn0, wn1, wn2]


def frame_turn(C_ie, omega_en_n, T):
    """Return ``C_ie (I - [omega_en_n T x])`` (3 x 3 array): the navigation frame's turn."""
    x, y, z = omega_en_n[0] * T, omega_en_n[1] * T, omega_en_n[2] * T
    return C_ie.dot(np.array([[1.0, z, -y], [-z, 1.0, x], [y, -x, 1.0]]))


def update_position(latitude_rad, longitude_rad, height_m, v_n, T, radii):
    """:func:`~insalign_ros.core.nav.strapdown.update_position` of one run on floats."""
    r_n, r_e = radii
    return (latitude_rad + v_n[0] / (r_n + height_m) * T,
            longitude_rad + v_n[1] / ((r_e + height_m) * math.cos(latitude_rad)) * T,
            height_m - v_n[2] * T)


def quadratic_form(h, M):
    """Return ``h^T M h`` of a 3-vector and a 3 x 3 matrix (nested lists)."""
    (a, b, c), (d, e, f), (g, k, m) = M
    x, y, z = h
    return x * (a * x + b * y + c * z) + y * (d * x + e * y + f * z) + z * (g * x + k * y + m * z)
