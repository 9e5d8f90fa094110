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
The ROS message boundary for IMU data: core arrays <-> ROS messages, ns <-> Time.

The core works in NED/FRD (see :mod:`insalign_ros.core`); messages follow REP-103/145 (FLU
body, ENU world). Every frame change below goes through :mod:`insalign_ros.core.nav.frames`.
Only message types are imported from ROS (no rclpy node machinery), so this module is cheap to
import in tools.

sensor_msgs/Imu produced here (REP-145, ``imu/data_raw``):

- ``linear_acceleration``: specific force, FLU [m/s^2] (about (0, 0, +9.8) when level);
- ``angular_velocity``: rate w.r.t. inertial space, FLU [rad/s] (Earth rate included);
- ``orientation``: identity with ``orientation_covariance[0] = -1`` (no estimate);
- ``*_covariance``: diagonal, the per-sample white-noise variance of the sensor.
"""

from builtin_interfaces.msg import Time
from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Header, String

from insalign_ros.core.nav import frames

NO_ORIENTATION_COVARIANCE = np.array([-1.0] + [0.0] * 8)
"""REP-145 marker of an unreported orientation, row-major 3x3 flattened."""

IDENTITY_XYZW = np.array([0.0, 0.0, 0.0, 1.0])
"""Identity quaternion, scalar last."""

_NS_PER_S = 1_000_000_000


def stamp_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds since the epoch (floor division)."""
    sec, nanosec = divmod(int(stamp_ns), _NS_PER_S)
    if not -2 ** 31 <= sec < 2 ** 31:
        raise ValueError(f'`stamp_ns` does not fit an int32 number of seconds, got {stamp_ns}')
    return Time(sec=sec, nanosec=nanosec)


def ns_from_stamp(stamp: Time) -> int:
    """Integer nanoseconds since the epoch from a builtin_interfaces/Time."""
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def header(stamp_ns: int, frame_id: str) -> Header:
    """std_msgs/Header with the stamp [ns] and frame id."""
    return Header(stamp=stamp_from_ns(stamp_ns), frame_id=frame_id)


def rep145_imu_arrays(f_b, omega_ib_b, accel_noise_sd: float, gyro_noise_sd: float) -> dict:
    """
    REP-145 field arrays (FLU) from core measurements (FRD), vectorized.

    Parameters
    ----------
    f_b : array_like, shape (n, 3)
        Specific force, FRD [m/s^2].
    omega_ib_b : array_like, shape (n, 3)
        Angular rate w.r.t. inertial space, FRD [rad/s].
    accel_noise_sd, gyro_noise_sd : float
        Per-sample white-noise sigma [m/s^2], [rad/s] (the covariance diagonals).

    Returns
    -------
    dict
        ``accel`` (n, 3) FLU [m/s^2], ``gyro`` (n, 3) FLU [rad/s], ``accel_cov`` (9,)
        [m^2/s^4], ``gyro_cov`` (9,) [rad^2/s^2], ``orientation_xyzw`` (4,) identity,
        ``orientation_cov`` (9,) with -1 first; the keywords of
        :func:`insalign_ros.bag.imu_cdr.encode_imu`.

    """
    accel_cov = frames.cov_flu_from_frd(np.eye(3) * accel_noise_sd ** 2)
    gyro_cov = frames.cov_flu_from_frd(np.eye(3) * gyro_noise_sd ** 2)
    return {
        'accel': frames.flu_from_frd(f_b),
        'gyro': frames.flu_from_frd(omega_ib_b),
        'accel_cov': accel_cov.reshape(9),
        'gyro_cov': gyro_cov.reshape(9),
        'orientation_xyzw': IDENTITY_XYZW.copy(),
        'orientation_cov': NO_ORIENTATION_COVARIANCE.copy(),
    }


def _fill_vector(vector, values):
    vector.x, vector.y, vector.z = (float(v) for v in values)


def imu_msg(stamp_ns: int, frame_id: str, accel_flu, gyro_flu, accel_cov, gyro_cov,
            orientation_xyzw=IDENTITY_XYZW, orientation_cov=NO_ORIENTATION_COVARIANCE) -> Imu:
    """
    One sensor_msgs/Imu from FLU arrays (no frame change here).

    Parameters
    ----------
    stamp_ns : int
        header.stamp [ns since the epoch].
    frame_id : str
        header.frame_id (the FLU sensor frame).
    accel_flu : array_like, shape (3,)
        linear_acceleration, FLU [m/s^2].
    gyro_flu : array_like, shape (3,)
        angular_velocity, FLU [rad/s].
    accel_cov, gyro_cov, orientation_cov : array_like, shape (9,) or (3, 3)
        Row-major covariances, FLU / ENU axes.
    orientation_xyzw : array_like, shape (4,)
        orientation, scalar last.

    """
    msg = Imu(header=header(stamp_ns, frame_id))
    _fill_vector(msg.linear_acceleration, accel_flu)
    _fill_vector(msg.angular_velocity, gyro_flu)
    q = msg.orientation
    q.x, q.y, q.z, q.w = (float(v) for v in orientation_xyzw)
    msg.linear_acceleration_covariance = np.asarray(accel_cov, dtype=float).reshape(9)
    msg.angular_velocity_covariance = np.asarray(gyro_cov, dtype=float).reshape(9)
    msg.orientation_covariance = np.asarray(orientation_cov, dtype=float).reshape(9)
    return msg


def imu_msgs(stamps_ns, frame_id: str, f_b, omega_ib_b, accel_noise_sd: float,
             gyro_noise_sd: float) -> list:
    """
    REP-145 sensor_msgs/Imu messages from core measurements (FRD), one per stamp.

    ``stamps_ns`` has shape (n,) [ns]; ``f_b`` [m/s^2] and ``omega_ib_b`` [rad/s] shape (n, 3),
    FRD. Returns a list of n Imu (FLU).
    """
    fields = rep145_imu_arrays(f_b, omega_ib_b, accel_noise_sd, gyro_noise_sd)
    return [imu_msg(int(stamp), frame_id, accel, gyro, fields['accel_cov'], fields['gyro_cov'])
            for stamp, accel, gyro in zip(np.asarray(stamps_ns).tolist(), fields['accel'],
                                          fields['gyro'])]


def imu_arrays_from_msgs(msgs) -> dict:
    """
    Core arrays (FRD) from a sequence of sensor_msgs/Imu (FLU, REP-145).

    Returns
    -------
    dict
        ``stamp_ns`` int64 (n,); ``f_b`` (n, 3) FRD [m/s^2]; ``omega_ib_b`` (n, 3) FRD [rad/s];
        ``accel_cov_b``, ``gyro_cov_b`` (n, 3, 3) FRD; ``accel_flu``, ``gyro_flu`` (n, 3) as
        received; ``orientation_xyzw`` (n, 4) and ``orientation_cov`` (n, 9) as received;
        ``frame_id`` list of n str.

    """
    n = len(msgs)
    stamp_ns = np.array([ns_from_stamp(m.header.stamp) for m in msgs], dtype=np.int64)
    accel = np.array([[m.linear_acceleration.x, m.linear_acceleration.y,
                       m.linear_acceleration.z] for m in msgs], dtype=float).reshape(n, 3)
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for m in msgs], dtype=float).reshape(n, 3)
    accel_cov = np.array([m.linear_acceleration_covariance for m in msgs],
                         dtype=float).reshape(n, 3, 3)
    gyro_cov = np.array([m.angular_velocity_covariance for m in msgs],
                        dtype=float).reshape(n, 3, 3)
    return {
        'stamp_ns': stamp_ns,
        'f_b': frames.frd_from_flu(accel),
        'omega_ib_b': frames.frd_from_flu(gyro),
        'accel_cov_b': frames.cov_flu_from_frd(accel_cov),  # the same sign flips both ways
        'gyro_cov_b': frames.cov_flu_from_frd(gyro_cov),
        'accel_flu': accel,
        'gyro_flu': gyro,
        'orientation_xyzw': np.array([[m.orientation.x, m.orientation.y, m.orientation.z,
                                       m.orientation.w] for m in msgs], dtype=float).reshape(n, 4),
        'orientation_cov': np.array([m.orientation_covariance for m in msgs],
                                    dtype=float).reshape(n, 9),
        'frame_id': [m.header.frame_id for m in msgs],
    }


def orientation_msg(stamp_ns: int, frame_id: str, rot_nb) -> QuaternionStamped:
    """
    Return a geometry_msgs/QuaternionStamped: the FLU sensor w.r.t. ENU (REP-103).

    ``rot_nb``: the core's attitude, a scipy ``Rotation`` FRD -> NED (the simulator's truth).
    """
    msg = QuaternionStamped(header=header(stamp_ns, frame_id))
    q = frames.rot_enu_flu_from_rot_nb(rot_nb).as_quat()
    x, y, z, w = -q if q[3] < 0 else q  # the same rotation; w >= 0 reads better
    msg.quaternion.x, msg.quaternion.y, msg.quaternion.z, msg.quaternion.w = (
        float(x), float(y), float(z), float(w))
    return msg


def rot_nb_from_orientation_msg(msg):
    """Return the core rot_nb (FRD -> NED, a ``Rotation``) of a Quaternion(Stamped) (FLU, ENU)."""
    from scipy.spatial.transform import Rotation  # lazily: 0.36 s of a node's start-up
    q = getattr(msg, 'quaternion', msg)
    return frames.rot_nb_from_rot_enu_flu(Rotation.from_quat([q.x, q.y, q.z, q.w]))


def body_vector_msg(stamp_ns: int, frame_id: str, v_b) -> Vector3Stamped:
    """geometry_msgs/Vector3Stamped in FLU from a body vector in FRD, shape (3,)."""
    msg = Vector3Stamped(header=header(stamp_ns, frame_id))
    _fill_vector(msg.vector, frames.flu_from_frd(v_b))
    return msg


def body_vector_from_msg(msg) -> np.ndarray:
    """Body vector in FRD, shape (3,), from a geometry_msgs/Vector3(Stamped) in FLU."""
    v = getattr(msg, 'vector', msg)
    return frames.frd_from_flu(np.array([v.x, v.y, v.z]))


def clock_msg(stamp_ns: int) -> Clock:
    """rosgraph_msgs/Clock at stamp [ns]."""
    return Clock(clock=stamp_from_ns(stamp_ns))


def string_msg(text: str) -> String:
    """std_msgs/String."""
    return String(data=text)
