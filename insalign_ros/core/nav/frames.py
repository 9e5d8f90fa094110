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
The one place where NED/FRD (the core) meets ENU/FLU (REP-103), plus attitude angles.

Everything that crosses the ROS boundary is converted here and nowhere else:

- C_ENU_NED: takes NED vectors to ENU (swap x and y, negate z). Its own inverse.
- C_FRD_FLU: takes FLU body vectors to FRD (negate y and z). Its own inverse.
- rot_enu_flu = C_ENU_NED * rot_nb * C_FRD_FLU: the REP-145 orientation of the sensor
  (FLU) frame w.r.t. the ENU world.
- Attitude-error covariances: phi is a small rotation about world axes, so it re-expresses
  like any vector, P_enu = C_ENU_NED P_ned C_ENU_NED^T (REP-103 "fixed axes").

Heading is the compass bearing of the body x axis (clockwise from true north); ENU yaw is
counter-clockwise from east: yaw_enu = pi/2 - heading.
"""

import functools

import numpy as np

from insalign_ros.core.nav import dcm

C_ENU_NED = np.array([[0.0, 1.0, 0.0],
                      [1.0, 0.0, 0.0],
                      [0.0, 0.0, -1.0]])
"""DCM taking NED vectors to ENU (and ENU to NED: it is symmetric and orthogonal)."""

C_FRD_FLU = np.diag([1.0, -1.0, -1.0])
"""DCM taking FLU body vectors to FRD (and FRD to FLU)."""

_Q_ENU_NED = dcm.quat_from_dcm(C_ENU_NED)
_Q_FRD_FLU = dcm.quat_from_dcm(C_FRD_FLU)


@functools.lru_cache(maxsize=1)
def _rotations():
    """``Rotation`` of C_ENU_NED and C_FRD_FLU (scipy.spatial imported on first use only)."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(C_ENU_NED), Rotation.from_matrix(C_FRD_FLU)


def wrap_to_pi(angle_rad):
    """Wrap angles [rad] to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


def wrap_to_2pi(angle_rad):
    """Wrap angles [rad] to [0, 2 pi)."""
    return np.asarray(angle_rad) % (2.0 * np.pi)


def rot_nb_from_rph(roll_rad, pitch_rad, heading_rad):
    """Rotation FRD body -> NED from aerospace roll, pitch, heading [rad] (scalars or arrays)."""
    from scipy.spatial.transform import Rotation  # lazily: 0.2 s of start-up
    angles = np.stack(np.broadcast_arrays(heading_rad, pitch_rad, roll_rad), axis=-1)
    return Rotation.from_euler('ZYX', angles)


def C_nb_from_rph(roll_rad, pitch_rad, heading_rad):
    """Return the DCM(s) (..., 3, 3) of :func:`rot_nb_from_rph`: ``Rz(h) Ry(p) Rx(r)``."""
    h, p, r = (np.asarray(a, dtype=float) for a in np.broadcast_arrays(
        heading_rad, pitch_rad, roll_rad))
    zero = np.zeros_like(h)
    axis = [np.stack([np.sin(a / 2) if i == k else zero for i in range(3)] + [np.cos(a / 2)],
                     axis=-1) for k, a in ((2, h), (1, p), (0, r))]
    return dcm.from_quat(dcm.quat_multiply(dcm.quat_multiply(axis[0], axis[1]), axis[2]))


def rph_from_C_nb(C_nb):
    """
    Aerospace roll, pitch, heading [rad] of DCMs FRD body -> NED (..., 3, 3).

    :func:`rph_from_rot_nb` of ``Rotation.from_matrix(C_nb)`` bit for bit (scipy's quaternion
    and Euler algorithms in ``dcm``): roll in [-pi, pi], pitch in [-pi/2, pi/2], heading in
    [0, 2 pi); at pitch +-90 deg roll is 0.
    """
    angles = dcm.euler_zyx_from_dcm(C_nb)
    return angles[..., 2], angles[..., 1], wrap_to_2pi(angles[..., 0])


def rph_from_rot_nb(rot_nb):
    """
    Aerospace roll, pitch, heading [rad] of a rotation FRD body -> NED.

    Returns
    -------
    roll, pitch, heading : float or ndarray
        Roll and pitch in [-pi, pi) and [-pi/2, pi/2]; heading in [0, 2 pi).

    """
    heading, pitch, roll = np.moveaxis(rot_nb.as_euler('ZYX'), -1, 0)
    return roll, pitch, wrap_to_2pi(heading)


def heading_from_rot_nb(rot_nb):
    """Heading of the body x axis [rad] in [-pi, pi), well defined for any tilt below 90 deg."""
    return heading_from_C_nb(rot_nb.as_matrix())


def heading_from_C_nb(C_nb):
    """Return :func:`heading_from_rot_nb` of DCMs FRD -> NED (..., 3, 3) [rad], [-pi, pi)."""
    C_nb = np.asarray(C_nb)
    return np.arctan2(C_nb[..., 1, 0], C_nb[..., 0, 0])


def enu_yaw_from_heading(heading_rad):
    """ENU yaw (counter-clockwise from east) [rad] in [-pi, pi) from a compass heading [rad]."""
    return wrap_to_pi(np.pi / 2.0 - np.asarray(heading_rad))


def heading_from_enu_yaw(yaw_enu_rad):
    """Compass heading (clockwise from true north) [rad] in [0, 2 pi) from an ENU yaw [rad]."""
    return wrap_to_2pi(np.pi / 2.0 - np.asarray(yaw_enu_rad))


def flu_from_frd(v_frd):
    """Re-express body vectors, shape (..., 3), from FRD to FLU (negate y and z)."""
    return np.asarray(v_frd) * np.array([1.0, -1.0, -1.0])


def frd_from_flu(v_flu):
    """Re-express body vectors, shape (..., 3), from FLU to FRD (negate y and z)."""
    return np.asarray(v_flu) * np.array([1.0, -1.0, -1.0])


def enu_from_ned(v_ned):
    """Re-express world vectors, shape (..., 3), from NED to ENU."""
    return np.asarray(v_ned) @ C_ENU_NED.T


def ned_from_enu(v_enu):
    """Re-express world vectors, shape (..., 3), from ENU to NED."""
    return np.asarray(v_enu) @ C_ENU_NED.T


def rot_enu_flu_from_rot_nb(rot_nb):
    """REP-145 orientation (FLU sensor w.r.t. ENU world) from the core's FRD -> NED rotation."""
    enu_ned, frd_flu = _rotations()
    return enu_ned * rot_nb * frd_flu


def quat_enu_flu_from_C_nb(C_nb):
    """Return the quaternions (x, y, z, w) of :func:`rot_enu_flu_from_rot_nb` from DCMs (bits)."""
    return dcm.quat_compose(dcm.quat_compose(_Q_ENU_NED, dcm.quat_from_dcm(C_nb)), _Q_FRD_FLU)


def C_nb_from_quat_enu_flu(xyzw):
    """
    Return the core's DCM FRD -> NED of a REP-145 orientation quaternion (x, y, z, w).

    ``Rotation.from_quat`` (normalized first) then :func:`rot_nb_from_rot_enu_flu`, as DCMs
    (no scipy: the node must not import it for a heading pose).
    """
    q = np.asarray(xyzw, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return C_ENU_NED @ dcm.from_quat(q) @ C_FRD_FLU


def rot_nb_from_rot_enu_flu(rot_enu_flu):
    """Return the core's FRD -> NED rotation from a REP-145 orientation (FLU w.r.t. ENU)."""
    enu_ned, frd_flu = _rotations()
    return enu_ned * rot_enu_flu * frd_flu


def rot_ned_flu_from_rot_nb(rot_nb):
    """Orientation of the FLU sensor frame w.r.t. NED (world_frame: ned output)."""
    return rot_nb * _rotations()[1]


def cov_enu_from_ned(P_ned):
    """Re-express 3x3 covariances of world vectors or small world-axis rotations NED -> ENU."""
    return C_ENU_NED @ np.asarray(P_ned) @ C_ENU_NED.T


def cov_flu_from_frd(P_frd):
    """Re-express 3x3 covariances of body vectors FRD -> FLU."""
    return C_FRD_FLU @ np.asarray(P_frd) @ C_FRD_FLU.T
