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

import numpy as np


def from_rotvec(rotvec):
    """DCM stack (..., 3, 3) of rotation vectors (..., 3) [rad] (``Rotation.from_rotvec``)."""
    return from_quat(quat_from_rotvec(rotvec))


def quat_from_rotvec(rotvec):
    """Unit quaternions (..., 4) of rotation vectors (..., 3) [rad]."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.sqrt(np.sum(rotvec * rotvec, axis=-1))
    angle2 = angle * angle
    small = angle <= 1e-3
    with np.errstate(invalid='ignore', divide='ignore'):
        scale = np.where(small, 0.5 - angle2 / 48 + angle2 * angle2 / 3840,
                         np.sin(angle / 2) / angle)
    return np.concatenate([scale[..., None] * rotvec, np.cos(angle / 2)[..., None]], axis=-1)


def from_quat(quat):
    """DCM stack (..., 3, 3) of unit quaternions (..., 4) (``Rotation.as_matrix``)."""
    x, y, z, w = np.moveaxis(np.asarray(quat, dtype=float), -1, 0)
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    rows = [[x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
            [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
            [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def quat_from_dcm(C):
    """
    Unit quaternions (..., 4) of DCMs (..., 3, 3) (``Rotation.from_matrix``).

    A stack that is not orthogonal to 1e-12 is first projected on the nearest rotation (SVD),
    as scipy does; a non-positive determinant raises ValueError.
    """
    C = np.array(C, dtype=float)
    if np.any(np.linalg.det(C) <= 0):
        raise ValueError('non-positive determinant: not a rotation matrix')
    gram = C @ np.swapaxes(C, -1, -2)
    orthogonal = np.all(np.isclose(gram, np.eye(3), rtol=1e-5, atol=1e-12), axis=(-2, -1))
    if not np.all(orthogonal):
        U, _, Vt = np.linalg.svd(C[~orthogonal])
        C[~orthogonal] = U @ Vt
    trace = C[..., 0, 0] + C[..., 1, 1] + C[..., 2, 2]
    decision = np.stack([C[..., 0, 0], C[..., 1, 1], C[..., 2, 2], trace], axis=-1)
    choice = np.argmax(decision, axis=-1)
    quat = np.empty(C.shape[:-2] + (4,))
    for i in range(3):  # the largest diagonal element leads
        j, k = (i + 1) % 3, (i + 2) % 3
        sel = choice == i
        quat[..., i] = np.where(sel, 1 - trace + 2 * C[..., i, i], 0.0)
        quat[..., j] = np.where(sel, C[..., j, i] + C[..., i, j], 0.0)
        quat[..., k] = np.where(sel, C[..., k, i] + C[..., i, k], 0.0)
        quat[..., 3] = np.where(sel, C[..., k, j] - C[..., j, k], 0.0)
        if i == 0:
            first = quat.copy()
        else:
            first = np.where(sel[..., None], quat, first)
    lead = choice == 3  # the trace leads
    quat = np.where(lead[..., None], np.stack(
        [C[..., 2, 1] - C[..., 1, 2], C[..., 0, 2] - C[..., 2, 0], C[..., 1, 0] - C[..., 0, 1],
         1 + trace], axis=-1), first)
    return quat / np.sqrt(np.sum(quat * quat, axis=-1, keepdims=True))


def orthonormalize(C):
    """Nearest rotations of a DCM stack (``Rotation.from_matrix(C).as_matrix()``)."""
    return from_quat(quat_from_dcm(C))


def rotvec_from_quat(quat):
    """Rotation vectors (..., 3) [rad], angle in [0, pi], of unit quaternions (..., 4)."""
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
    """Rotation vectors (..., 3) [rad] of DCMs (..., 3, 3) (``as_rotvec`` of ``from_matrix``)."""
    return rotvec_from_quat(quat_from_dcm(C))


def quat_multiply(p, q):
    """Quaternions of ``p * q`` (q applied first), (..., 4) each (``Rotation.__mul__``)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    pv, pw, qv, qw = p[..., :3], p[..., 3:], q[..., :3], q[..., 3:]
    return np.concatenate([pw * qv + qw * pv + np.cross(pv, qv),
                           pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)], axis=-1)
