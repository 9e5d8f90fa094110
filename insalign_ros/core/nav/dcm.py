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
Rotation formulas on DCM and quaternion stacks in numpy: scipy ``Rotation``'s algorithms.

``insalign align`` must not import ``scipy.spatial`` (0.2 s of start-up, with scipy's array-API
layer more than the whole 0.5-s goal, issue 16): the alignment path converts with these and
builds a ``Rotation`` only where an API returns one. Each is the algorithm scipy 1.17 uses
(``_rotation_xp``), batched over leading axes; results agree with ``Rotation``'s to round-off
(``test/core/test_scipy_free.py``). Quaternions are (x, y, z, w), scalar last, as scipy's.
"""

import math

import numpy as np


def from_rotvec(rotvec):
    """Return the DCMs (..., 3, 3) of rotation vectors (..., 3) [rad] (``from_rotvec``)."""
    return from_quat(quat_from_rotvec(rotvec))


def quat_from_rotvec(rotvec):
    """Return the unit quaternions (..., 4) of rotation vectors (..., 3) [rad]."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.sqrt(np.sum(rotvec * rotvec, axis=-1))
    angle2 = angle * angle
    small = angle <= 1e-3
    with np.errstate(invalid='ignore', divide='ignore'):
        scale = np.where(small, 0.5 - angle2 / 48 + angle2 * angle2 / 3840,
                         np.sin(angle / 2) / angle)
    return np.concatenate([scale[..., None] * rotvec, np.cos(angle / 2)[..., None]], axis=-1)


def from_quat(quat):
    """Return the DCMs (..., 3, 3) of unit quaternions (..., 4) (``Rotation.as_matrix``)."""
    quat = np.asarray(quat, dtype=float)
    if quat.size == 4:  # one: the same operations on floats
        x, y, z, w = quat.ravel().tolist()
        return np.array(_rows(x, y, z, w)).reshape(quat.shape[:-1] + (3, 3))
    x, y, z, w = np.moveaxis(quat, -1, 0)
    return np.stack([np.stack(row, axis=-1) for row in _rows(x, y, z, w)], axis=-2)


def _rows(x, y, z, w):
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return [[x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
            [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
            [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2]]


def quat_from_dcm(C):
    """
    Return the unit quaternions (..., 4) of DCMs (..., 3, 3) (``Rotation.from_matrix``).

    A stack that is not orthogonal to 1e-12 is first projected on the nearest rotation (SVD),
    as scipy does; a non-positive determinant raises ValueError.
    """
    C = np.array(C, dtype=float)
    if C.size == 9:  # one matrix: floats (numpy calls on 3 x 3 cost more than the maths)
        quat = _quat_one(C.reshape(3, 3).tolist())
        if quat is not None:
            return np.array(quat).reshape(C.shape[:-2] + (4,))
    if np.any(np.linalg.det(C) <= 0):
        raise ValueError('non-positive determinant: not a rotation matrix')
    gram = C @ np.swapaxes(C, -1, -2)
    eye = np.eye(3)
    orthogonal = np.all(np.abs(gram - eye) <= 1e-12 + 1e-5 * eye, axis=(-2, -1))  # isclose
    if not np.all(orthogonal):
        U, _, Vt = np.linalg.svd(C[~orthogonal])
        C[~orthogonal] = U @ Vt
    m = [[C[..., i, j] for j in range(3)] for i in range(3)]
    trace = m[0][0] + m[1][1] + m[2][2]
    # The four candidates; the largest of the diagonal and the trace leads (scipy's choice).
    candidates = np.stack([
        np.stack([1 - trace + 2 * m[0][0], m[1][0] + m[0][1], m[2][0] + m[0][2],
                  m[2][1] - m[1][2]], axis=-1),
        np.stack([m[0][1] + m[1][0], 1 - trace + 2 * m[1][1], m[2][1] + m[1][2],
                  m[0][2] - m[2][0]], axis=-1),
        np.stack([m[0][2] + m[2][0], m[1][2] + m[2][1], 1 - trace + 2 * m[2][2],
                  m[1][0] - m[0][1]], axis=-1),
        np.stack([m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1], 1 + trace],
                 axis=-1)], axis=-2)
    choice = np.argmax(np.stack([m[0][0], m[1][1], m[2][2], trace], axis=-1), axis=-1)
    quat = np.take_along_axis(candidates, choice[..., None, None], axis=-2)[..., 0, :]
    return quat / np.sqrt(np.sum(quat * quat, axis=-1, keepdims=True))


def _quat_one(m):
    """Return the same for one matrix (nested lists); None unless proper and orthogonal."""
    for i in range(3):
        for j in range(3):
            g = m[i][0] * m[j][0] + m[i][1] * m[j][1] + m[i][2] * m[j][2]
            if abs(g - (1.0 if i == j else 0.0)) > 1e-12 + (1e-5 if i == j else 0.0):
                return None
    det = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
           - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
           + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    if det <= 0.0:
        return None
    trace = m[0][0] + m[1][1] + m[2][2]
    decision = [m[0][0], m[1][1], m[2][2], trace]
    choice = decision.index(max(decision))  # the first of equal ones, as argmax
    if choice == 0:
        q = [1 - trace + 2 * m[0][0], m[1][0] + m[0][1], m[2][0] + m[0][2], m[2][1] - m[1][2]]
    elif choice == 1:
        q = [m[0][1] + m[1][0], 1 - trace + 2 * m[1][1], m[2][1] + m[1][2], m[0][2] - m[2][0]]
    elif choice == 2:
        q = [m[0][2] + m[2][0], m[1][2] + m[2][1], 1 - trace + 2 * m[2][2], m[1][0] - m[0][1]]
    else:
        q = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1], 1 + trace]
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return [q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm]


def orthonormalize(C):
    """Return the nearest rotations of DCMs (``Rotation.from_matrix(C).as_matrix()``)."""
    return from_quat(quat_from_dcm(C))


def rotvec_from_quat(quat):
    """Return the rotation vectors (..., 3) [rad], angle in [0, pi], of quaternions (..., 4)."""
    quat = np.asarray(quat, dtype=float)
    quat = np.where(quat[..., 3:] < 0, -quat, quat)
    norm = np.sqrt(np.sum(quat[..., :3] ** 2, axis=-1))
    angle = 2 * np.arctan2(norm, quat[..., 3])
    angle2 = angle * angle
    small = angle <= 1e-3
    with np.errstate(invalid='ignore', divide='ignore'):
        scale = np.where(small, 2 + angle2 / 12 + 7 * angle2 * angle2 / 2880,
                         angle / np.sin(angle / 2))
    return scale[..., None] * quat[..., :3]


def rotvec_from_dcm(C):
    """Return the rotation vectors (..., 3) [rad] of DCMs (..., 3, 3) (``as_rotvec``)."""
    return rotvec_from_quat(quat_from_dcm(C))


def quat_multiply(p, q):
    """Return the quaternions of ``p * q`` (q applied first), (..., 4) (``__mul__``)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    pv, pw, qv, qw = p[..., :3], p[..., 3:], q[..., :3], q[..., 3:]
    return np.concatenate([pw * qv + qw * pv + np.cross(pv, qv),
                           pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)], axis=-1)
