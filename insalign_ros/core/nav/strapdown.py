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
Strapdown mechanization (the paper's eq. 1-5) in a two-speed form for numpy.

The fast loop is vectorized: for each filter interval the body angle increments and velocity
increments of its IMU samples are combined with coning and sculling sums (Savage's
formulation, carried to second order in the body rotation within the interval). The slow
loop then applies one attitude and one velocity update per interval. With one sample per
interval this is the plain per-sample integration, which the tests compare against.
"""

import numpy as np

from insalign_ros.core.nav import dcm, earth


def segment_increments(omega_ib_b, f_b, dt_s, starts):
    """
    Rotation vector and velocity increment of each segment of consecutive samples.

    Sample k holds a constant rate and specific force over ``dt_s[k]``; within a segment the
    body's rotation since the segment start is the running rotation vector
    ``phi = alpha + beta`` (angle sum plus coning sum). The sums are consistent to second
    order in that rotation, which matters under sway (a 3 deg sway moves the body ~0.07 rad in
    a 1 s interval: a first-order velocity sum is then off by ~phi^2 g / 2 = 0.02 m/s)::

        rotvec = sum dth + 1/2 phi x dth + 1/12 (phi x (phi x dth) + dth x (dth x phi))
        w      = dv + 1/2 dth x dv + 1/6 dth x (dth x dv)      (rotation within the sample)
        dv_b   = sum w + phi x w + 1/2 phi x (phi x w)          (to the segment-start frame)

    Parameters
    ----------
    omega_ib_b : ndarray, shape ([runs,] N, 3)
        Angular rate w.r.t. inertial space, FRD [rad/s].
    f_b : ndarray, shape ([runs,] N, 3)
        Specific force, FRD [m/s^2].
    dt_s : ndarray, shape (N,)
        Time each sample covers [s].
    starts : ndarray of int, shape (K,)
        Index of the first sample of each segment (increasing, ``starts[0] == 0``); segment
        ``i`` runs to ``starts[i + 1]`` (or to ``N``).

    Returns
    -------
    rotvec_b : ndarray, shape ([runs,] K, 3)
        Body rotation vector over each segment [rad].
    dv_b : ndarray, shape ([runs,] K, 3)
        Velocity increment in the body frame at the segment start [m/s].
    duration_s : ndarray, shape (K,)
        Time each segment covers [s].

    """
    dt = np.asarray(dt_s, dtype=float)
    starts = np.asarray(starts)
    counts = np.diff(np.append(starts, dt.shape[0]))
    # Component by component on contiguous (runs, N) arrays: the same operations as on the
    # (runs, N, 3) layout, without its stride-3 access (the aligner's largest per-sample cost).
    dtheta = [np.ascontiguousarray(omega_ib_b[..., i]) * dt for i in range(3)]
    dv = [np.ascontiguousarray(f_b[..., i]) * dt for i in range(3)]
    alpha_prev = [_exclusive_segment_sum(c, starts, counts) for c in dtheta]
    half = [0.5 * c for c in _cross3(alpha_prev, dtheta)]
    phi_prev = [a + _exclusive_segment_sum(h, starts, counts) for a, h in zip(alpha_prev, half)]
    first = _cross3(phi_prev, dtheta)
    second = _cross3(phi_prev, first)
    third = _cross3(dtheta, _cross3(dtheta, phi_prev))
    rot_terms = [d + 0.5 * f + (s + t) / 12.0 for d, f, s, t in zip(dtheta, first, second, third)]
    theta_dv = _cross3(dtheta, dv)
    w = [d + 0.5 * t + c / 6.0 for d, t, c in zip(dv, theta_dv, _cross3(dtheta, theta_dv))]
    phi_w = _cross3(phi_prev, w)
    dv_terms = [x + p + 0.5 * q for x, p, q in zip(w, phi_w, _cross3(phi_prev, phi_w))]
    return (np.stack([np.add.reduceat(c, starts, axis=-1) for c in rot_terms], axis=-1),
            np.stack([np.add.reduceat(c, starts, axis=-1) for c in dv_terms], axis=-1),
            np.add.reduceat(dt, starts))


def _exclusive_segment_sum(values, starts, counts):
    """
    Return the run sum of ``values`` along the last axis, shape of ``values``.

    The sum restarts at each segment and excludes the current sample.
    """
    cumulative = np.cumsum(values, axis=-1)
    before_start = np.take(cumulative, starts, axis=-1) - np.take(values, starts, axis=-1)
    return cumulative - values - np.repeat(before_start, counts, axis=-1)


def _cross3(a, b):
    """Cross product of vectors given as three component arrays each."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def cross(a, b):
    """Cross product over the last axis; np.cross costs ~40 us per call on small arrays."""
    if np.shape(a) != np.shape(b):
        a, b = np.broadcast_arrays(a, b)
    out = np.empty(np.shape(a))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def transport_rate_n(v_n, latitude_rad, height_m, radii=None):
    """
    Turn rate of NED w.r.t. the Earth, omega_en_n [rad/s], shape ([runs,] 3).

    ``radii`` are the meridian and prime-vertical radii [m] if already known.
    """
    r_n, r_e = earth.radii_of_curvature(latitude_rad) if radii is None else radii
    v_n = np.asarray(v_n)
    return np.stack([v_n[..., 1] / (r_e + height_m),
                     -v_n[..., 0] / (r_n + height_m),
                     -v_n[..., 1] * np.tan(latitude_rad) / (r_e + height_m)], axis=-1)


def update_attitude(C_nb, rotvec_b, omega_in_n, duration_s, C_bb=None, C_nn=None):
    """
    Eq. 5 over one interval: ``C_nb <- C_nn C_nb C_bb``, shape ([runs,] 3, 3).

    ``rotvec_b`` is the body rotation over the interval [rad], ``omega_in_n`` the turn rate of
    NED w.r.t. inertial space (Earth plus transport rate) [rad/s]. ``C_bb`` and ``C_nn``, the
    exponential maps of ``rotvec_b`` and ``-omega_in_n T``, may be passed in when the caller
    has them (the aligner computes every interval's ``C_bb`` in one call);
    otherwise both come from one ``dcm.from_rotvec`` call.
    """
    shape = np.shape(C_nb)
    if C_bb is None or C_nn is None:
        rotvec_b = np.asarray(rotvec_b, dtype=float)
        zeta_n = np.broadcast_to(np.asarray(omega_in_n) * np.asarray(duration_s)[..., None],
                                 rotvec_b.shape)
        both = dcm.from_rotvec(np.concatenate([-zeta_n.reshape(-1, 3), rotvec_b.reshape(-1, 3)]))
        half = both.shape[0] // 2
        C_nn = both[:half] if C_nn is None else C_nn
        C_bb = both[half:] if C_bb is None else C_bb
    return (C_nn @ np.reshape(C_nb, (-1, 3, 3)) @ np.reshape(C_bb, (-1, 3, 3))).reshape(shape)


def update_velocity(v_n, C_nb, dv_b, g_n, omega_ie_n, omega_en_n, duration_s):
    """
    Eq. 4 over one interval: specific-force, Coriolis and gravity terms [m/s], NED.

    ``C_nb`` is the attitude at the start of the interval; the half-interval rotation of
    the navigation frame is compensated to first order.
    """
    T = np.asarray(duration_s)[..., None]
    omega_ie_n = np.asarray(omega_ie_n)
    dv_n = (C_nb @ dv_b[..., None])[..., 0]
    v_n = np.asarray(v_n, dtype=float)
    # Both cross products in one call: the half-interval frame rotation and Coriolis.
    left = np.empty((2,) + dv_n.shape)
    left[0] = (omega_ie_n + omega_en_n) * T
    left[1] = 2.0 * omega_ie_n + omega_en_n
    right = np.empty_like(left)
    right[0], right[1] = dv_n, v_n
    rotation, coriolis = cross(left, right)
    return v_n + dv_n - 0.5 * rotation + (np.asarray(g_n) - coriolis) * T


def update_position(latitude_rad, longitude_rad, height_m, v_n, duration_s, radii=None):
    """Eq. 1-3 over one interval (rectangular rule) [rad, rad, m]."""
    r_n, r_e = earth.radii_of_curvature(latitude_rad) if radii is None else radii
    T = np.asarray(duration_s)
    v_n = np.asarray(v_n)
    latitude = latitude_rad + v_n[..., 0] / (r_n + height_m) * T
    longitude = longitude_rad + v_n[..., 1] / ((r_e + height_m) * np.cos(latitude_rad)) * T
    return latitude, longitude, height_m - v_n[..., 2] * T


def propagate_attitude(C_nb, omega_ib_b, dt_s, omega_ie_n):
    """
    Carry an attitude over one sample with the gyro alone: ``C_nb exp([omega_nb dt x])``.

    ``omega_ib_b`` is the (bias-corrected) rate w.r.t. inertial space, FRD [rad/s]; the Earth
    rate ``omega_ie_n`` (NED [rad/s]) is taken out, the transport rate and the turn of the
    navigation frame are left out (< 1e-6 rad over the second between two filter steps at a
    few m/s). Shapes: ``C_nb`` (3, 3), ``omega_ib_b`` (3,). Returns the new (3, 3) DCM.
    """
    C_nb = np.asarray(C_nb, dtype=float)
    omega_nb_b = np.asarray(omega_ib_b, dtype=float) - C_nb.T @ np.asarray(omega_ie_n)
    return C_nb @ dcm.from_rotvec(omega_nb_b * float(dt_s))
