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
Hand-worked cases for every function of insalign_ros.core.nav.frames.

Expected values are written out from the geometry (which way each body axis points), not
computed with the functions under test.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from insalign_ros.core.nav import frames

D = math.radians
S45 = math.sqrt(0.5)


def c_nb_hand(roll, pitch, heading):
    """C_nb = Rz(heading) Ry(pitch) Rx(roll), written out by hand [rad]."""
    cr, sr, cp, sp, ch, sh = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(heading), math.sin(heading))
    rz = np.array([[ch, -sh, 0], [sh, ch, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


# (name, roll, pitch, heading [deg], columns of C_enu_flu: where FLU x, y, z point in ENU)
CASES = [
    ('level north', 0, 0, 0, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]),
    ('level east', 0, 0, 90, [[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
    ('level 45', 0, 0, 45, [[S45, S45, 0], [-S45, S45, 0], [0, 0, 1]]),
    ('level 137', 0, 0, 137, [[math.sin(D(137)), math.cos(D(137)), 0],
                              [-math.cos(D(137)), math.sin(D(137)), 0], [0, 0, 1]]),
    # Roll 10 (right side down), pitch -5 (nose down), facing north: forward points north and
    # 5 deg down; the left axis points west and up by cos(5) sin(10).
    ('tilted', 10, -5, 0, [[0, math.cos(D(5)), -math.sin(D(5))],
                           [-math.cos(D(10)), -math.sin(D(-5)) * math.sin(D(10)),
                            math.cos(D(5)) * math.sin(D(10))],
                           None]),
    # Upside down facing north: forward north, left east, up down.
    ('upside down', 180, 0, 0, [[0, 1, 0], [1, 0, 0], [0, 0, -1]]),
]


@pytest.mark.parametrize('name,roll,pitch,heading,columns', CASES, ids=[c[0] for c in CASES])
def test_rot_enu_flu_axes(name, roll, pitch, heading, columns):
    rot_nb = frames.rot_nb_from_rph(D(roll), D(pitch), D(heading))
    np.testing.assert_allclose(rot_nb.as_matrix(), c_nb_hand(D(roll), D(pitch), D(heading)),
                               atol=1e-12)
    C = frames.rot_enu_flu_from_rot_nb(rot_nb).as_matrix()
    for axis, expected in enumerate(columns):
        if expected is not None:
            np.testing.assert_allclose(C[:, axis], expected, atol=1e-12, err_msg=name)
    # The third axis completes the right-handed triad.
    np.testing.assert_allclose(C[:, 2], np.cross(C[:, 0], C[:, 1]), atol=1e-12)


def canonical(q):
    """Return the one of +-q (x, y, z, w) whose first non-zero of (w, x, y, z) is > 0."""
    q = np.asarray(q, dtype=float)
    for value in (q[3], q[0], q[1], q[2]):
        if abs(value) > 1e-12:
            return q * np.sign(value)
    return q


def test_quaternions_of_named_attitudes():
    east = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(0.0, 0.0, D(90)))
    # Level facing east: FLU coincides with ENU, the identity.
    np.testing.assert_allclose(canonical(east.as_quat()), [0, 0, 0, 1], atol=1e-12)
    north = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(0.0, 0.0, 0.0))
    # Facing north: ENU yaw +90 deg.
    np.testing.assert_allclose(canonical(north.as_quat()), [0, 0, S45, S45], atol=1e-12)
    assert north.as_euler('ZYX', degrees=True)[0] == pytest.approx(90.0)
    h137 = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(0.0, 0.0, D(137)))
    assert h137.as_euler('ZYX', degrees=True)[0] == pytest.approx(-47.0)
    upside = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(D(180), 0.0, 0.0))
    # Upside down facing north: 180 deg about (1, 1, 0) / sqrt(2).
    np.testing.assert_allclose(canonical(upside.as_quat()), [S45, S45, 0, 0], atol=1e-12)


def test_rot_ned_flu_level_north():
    C = frames.rot_ned_flu_from_rot_nb(Rotation.identity()).as_matrix()
    np.testing.assert_allclose(C, np.diag([1.0, -1.0, -1.0]), atol=1e-15)


def test_rot_round_trip_random():
    rot_nb = Rotation.random(50, random_state=1)
    back = frames.rot_nb_from_rot_enu_flu(frames.rot_enu_flu_from_rot_nb(rot_nb))
    np.testing.assert_allclose((back * rot_nb.inv()).magnitude(), 0.0, atol=1e-12)


@pytest.mark.parametrize('roll,pitch,heading', [(0, 0, 0), (10, -5, 0), (-30, 20, 137),
                                                (179, 1, 359), (0, 0, 200)])
def test_rph_round_trip(roll, pitch, heading):
    rot_nb = frames.rot_nb_from_rph(D(roll), D(pitch), D(heading))
    r, p, h = frames.rph_from_rot_nb(rot_nb)
    assert (math.degrees(r), math.degrees(p), math.degrees(h)) == pytest.approx(
        (roll, pitch, heading), abs=1e-9)
    assert 0.0 <= h < 2 * math.pi


def test_rot_nb_from_rph_arrays():
    rot = frames.rot_nb_from_rph(np.zeros(3), np.zeros(3), np.radians([0.0, 90.0, 180.0]))
    assert len(rot) == 3
    np.testing.assert_allclose(rot.apply([1.0, 0.0, 0.0]), [[1, 0, 0], [0, 1, 0], [-1, 0, 0]],
                               atol=1e-12)


def test_heading_from_rot_nb():
    assert frames.heading_from_rot_nb(frames.rot_nb_from_rph(0, 0, D(137))) == pytest.approx(
        D(137))
    assert frames.heading_from_rot_nb(frames.rot_nb_from_rph(0, 0, D(200))) == pytest.approx(
        D(-160))
    # Tilt does not change the heading of the body x axis.
    assert frames.heading_from_rot_nb(
        frames.rot_nb_from_rph(D(10), D(-5), D(30))) == pytest.approx(D(30))


@pytest.mark.parametrize('heading,yaw', [(0, 90), (90, 0), (45, 45), (137, -47), (180, -90),
                                         (270, -180), (-90, -180), (360, 90)])
def test_enu_yaw_from_heading(heading, yaw):
    assert math.degrees(frames.enu_yaw_from_heading(D(heading))) == pytest.approx(yaw)


@pytest.mark.parametrize('yaw,heading', [(90, 0), (0, 90), (-47, 137), (180, 270), (-90, 180),
                                         (-180, 270), (450, 0)])
def test_heading_from_enu_yaw(yaw, heading):
    h = float(frames.heading_from_enu_yaw(D(yaw)))
    assert math.degrees(h) == pytest.approx(heading, abs=1e-9) or \
        math.degrees(h) == pytest.approx(heading + 360, abs=1e-9)


def test_heading_yaw_round_trip():
    headings = np.linspace(0.0, 2 * np.pi, 73, endpoint=False)
    back = frames.heading_from_enu_yaw(frames.enu_yaw_from_heading(headings))
    np.testing.assert_allclose(frames.wrap_to_pi(back - headings), 0.0, atol=1e-12)


def test_frd_flu():
    np.testing.assert_array_equal(frames.flu_from_frd([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    np.testing.assert_array_equal(frames.frd_from_flu([1.0, -2.0, -3.0]), [1.0, 2.0, 3.0])
    v = np.arange(12.0).reshape(4, 3)
    np.testing.assert_array_equal(frames.frd_from_flu(frames.flu_from_frd(v)), v)
    # Level: specific force (0, 0, -g) in FRD is +g on z in FLU (REP-145).
    assert frames.flu_from_frd([0.0, 0.0, -9.8])[2] == 9.8
    np.testing.assert_array_equal(frames.C_FRD_FLU @ [1.0, 2.0, 3.0], [1.0, -2.0, -3.0])


def test_enu_ned():
    np.testing.assert_array_equal(frames.enu_from_ned([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_array_equal(frames.ned_from_enu([2.0, 1.0, -3.0]), [1.0, 2.0, 3.0])
    v = np.arange(12.0).reshape(4, 3)
    np.testing.assert_array_equal(frames.ned_from_enu(frames.enu_from_ned(v)), v)
    np.testing.assert_array_equal(frames.C_ENU_NED @ frames.C_ENU_NED, np.eye(3))


def test_cov_enu_from_ned():
    # A north-only variance becomes a y-only (north) variance in ENU.
    np.testing.assert_array_equal(frames.cov_enu_from_ned(np.diag([4.0, 0.0, 0.0])),
                                  np.diag([0.0, 4.0, 0.0]))
    P_ned = np.array([[1.0, 0.2, 0.3],
                      [0.2, 2.0, 0.4],
                      [0.3, 0.4, 3.0]])
    P_enu = np.array([[2.0, 0.2, -0.4],
                      [0.2, 1.0, -0.3],
                      [-0.4, -0.3, 3.0]])
    np.testing.assert_allclose(frames.cov_enu_from_ned(P_ned), P_enu, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(frames.cov_enu_from_ned(P_ned)) > 0)


def test_cov_flu_from_frd():
    P = np.array([[1.0, 0.2, 0.3],
                  [0.2, 2.0, 0.4],
                  [0.3, 0.4, 3.0]])
    expected = np.array([[1.0, -0.2, -0.3],
                         [-0.2, 2.0, 0.4],
                         [-0.3, 0.4, 3.0]])
    np.testing.assert_allclose(frames.cov_flu_from_frd(P), expected, atol=1e-15)
    np.testing.assert_allclose(frames.cov_flu_from_frd(frames.cov_flu_from_frd(P)), P)
    # Stacks of covariances, shape (n, 3, 3).
    np.testing.assert_allclose(frames.cov_flu_from_frd(np.stack([P, P])), [expected] * 2)


def test_wrap_to_pi():
    values = np.array([0.0, math.pi, -math.pi, 1.5 * math.pi, -1.5 * math.pi, 7.0])
    expected = np.array([0.0, -math.pi, -math.pi, -0.5 * math.pi, 0.5 * math.pi,
                         7.0 - 2 * math.pi])
    np.testing.assert_allclose(frames.wrap_to_pi(values), expected, atol=1e-12)
    assert float(frames.wrap_to_pi(0.5)) == 0.5


def test_wrap_to_2pi():
    values = np.array([0.0, -0.5 * math.pi, 2 * math.pi, 5 * math.pi, 1.0])
    expected = np.array([0.0, 1.5 * math.pi, 0.0, math.pi, 1.0])
    np.testing.assert_allclose(frames.wrap_to_2pi(values), expected, atol=1e-12)


def test_C_nb_from_quat_enu_flu():
    # Hand-worked: the identity ENU/FLU quaternion is a level IMU facing east (heading 90 deg);
    # 90 deg about ENU up (x toward north) faces north (heading 0).
    C_east = frames.C_nb_from_quat_enu_flu([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(C_east, [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    s = math.sqrt(0.5)
    C_north = frames.C_nb_from_quat_enu_flu([0.0, 0.0, s, s])
    np.testing.assert_allclose(C_north, np.eye(3), atol=1e-15)
    # Any quaternion, normalized or not: scipy's Rotation path to round-off.
    rng = np.random.default_rng(11)
    q = rng.normal(size=(200, 4)) * rng.uniform(0.5, 2.0, size=(200, 1))
    expected = frames.rot_nb_from_rot_enu_flu(Rotation.from_quat(q)).as_matrix()
    np.testing.assert_allclose(frames.C_nb_from_quat_enu_flu(q), expected, rtol=0, atol=2e-15)
