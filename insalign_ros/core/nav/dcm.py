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
builds a ``Rotation`` only where an API returns one. Each is scipy 1.17's code for numpy
stacks (its Cython backend ``_rotation_cy``) operation for operation, batched over leading axes
and on floats for a few rotations: ``Rotation``'s bits (``test/core/test_scipy_free.py``).
Quaternions are (x, y, z, w), scalar last, as scipy's.
"""

import math

import numpy as np

_FEW = 8
"""Up to this many rotations are converted on Python floats, one by one (faster than numpy)."""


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
    if C.size <= 9 * _FEW:  # a few matrices: floats (numpy on 3 x 3 costs more than the maths)
        quats = [_quat_one(m) for m in C.reshape(-1, 3, 3).tolist()]
        if None not in quats:
            return np.array(quats).reshape(C.shape[:-2] + (4,))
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


_DIAGONAL_TOL = 1e-12 + 1e-5
"""``np.isclose(gram, eye, atol=1e-12)`` on the diagonal: atol + rtol |1|."""


def _quat_one(m):
    """Return the same for one matrix (nested lists); None unless proper and orthogonal."""
    (a, b, c), (d, e, f), (g, h, k) = m  # the Gramian (symmetric: six elements), unrolled
    if (abs(a * a + b * b + c * c - 1.0) > _DIAGONAL_TOL
            or abs(d * d + e * e + f * f - 1.0) > _DIAGONAL_TOL
            or abs(g * g + h * h + k * k - 1.0) > _DIAGONAL_TOL
            or abs(a * d + b * e + c * f) > 1e-12 or abs(a * g + b * h + c * k) > 1e-12
            or abs(d * g + e * h + f * k) > 1e-12):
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
    """
    Return the quaternions of ``p * q`` (q applied first), (..., 4), not normalized.

    scipy's ``compose_quat`` operation for operation (its ``from_euler`` composes with it), so
    bit for bit; ``Rotation.__mul__`` normalizes the product: :func:`quat_compose`.
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    if p.size == 4 and q.size == 4:  # one pair: floats
        shape = np.broadcast_shapes(p.shape, q.shape)
        return np.array(_product(*p.ravel().tolist(), *q.ravel().tolist())).reshape(shape)
    return np.stack(_product(*np.moveaxis(p, -1, 0), *np.moveaxis(q, -1, 0)), axis=-1)


def _product(p0, p1, p2, p3, q0, q1, q2, q3):
    """Return scipy's ``_compose_quat_single``: its cross product, then its sums in order."""
    c0, c1, c2 = p1 * q2 - p2 * q1, p2 * q0 - p0 * q2, p0 * q1 - p1 * q0
    return [p3 * q0 + q3 * p0 + c0, p3 * q1 + q3 * p1 + c1, p3 * q2 + q3 * p2 + c2,
            p3 * q3 - p0 * q0 - p1 * q1 - p2 * q2]


def quat_compose(p, q):
    """
    Return the unit quaternions of ``Rotation(p) * Rotation(q)``, (..., 4): bit for bit.

    scipy's product divided by its norm (``Rotation(quat, normalize=True)``), with no sign
    canonicalization (``as_quat(canonical=False)``).
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    if p.size + q.size <= 4 * (_FEW + 1) and (p.size == 4 or q.size == 4):  # a few: floats
        shape = np.broadcast_shapes(p.shape, q.shape)
        ps, qs = p.reshape(-1, 4).tolist(), q.reshape(-1, 4).tolist()
        pairs = zip(ps * len(qs), qs) if len(ps) == 1 else zip(ps, qs * len(ps))
        return np.array([_unit(_product(*a, *b)) for a, b in pairs]).reshape(shape)
    r = quat_multiply(p, q)
    r0, r1, r2, r3 = np.moveaxis(r, -1, 0)
    return r / np.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)[..., None]  # _normalize4's sum


def _unit(r):
    """Return r / |r| as scipy's ``_normalize4`` (its sum's order)."""
    norm = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])
    return [r[0] / norm, r[1] / norm, r[2] / norm, r[3] / norm]


def euler_zyx_from_quat(quat):
    """
    Return the intrinsic Z-Y-X angles [rad] (..., 3) of quaternions: ``as_euler('ZYX')``.

    scipy's quaternion algorithm (Bernardes & Viollet 2022) for this sequence operation for
    operation, so bit for bit: first and third angle in [-pi, pi], second in [-pi/2, pi/2]; at
    gimbal lock (second angle within 1e-7 rad of +-pi/2) the third is 0, without scipy's warning.
    """
    quat = np.asarray(quat, dtype=float)
    if quat.size <= 4 * _FEW:
        return _euler_few(quat.reshape(-1, 4).tolist(), quat.shape[:-1])
    a, b, c, d = _abcd(*np.moveaxis(quat, -1, 0))
    second = 2 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    lock_zero, lock_pi = np.abs(second) <= 1e-7, np.abs(second - math.pi) <= 1e-7
    half_sum, half_diff = np.arctan2(b, a), np.arctan2(d, c)
    first = np.where(lock_zero, 2 * half_sum,
                     np.where(lock_pi, 2 * half_diff, half_sum + half_diff))
    third = np.where(lock_zero | lock_pi, 0.0, half_sum - half_diff)
    angles = np.stack([first, second - math.pi / 2, third], axis=-1)
    return np.where(angles < -math.pi, angles + 2 * math.pi,
                    np.where(angles > math.pi, angles - 2 * math.pi, angles))


def euler_zyx_from_dcm(C):
    """Return :func:`euler_zyx_from_quat` of :func:`quat_from_dcm` [rad] (..., 3) of DCMs."""
    C = np.asarray(C, dtype=float)
    if C.size <= 9 * _FEW:
        quats = [_quat_one(m) for m in C.reshape(-1, 3, 3).tolist()]
        if None not in quats:
            return _euler_few(quats, C.shape[:-2])
    return euler_zyx_from_quat(quat_from_dcm(C))


def _euler_few(quats, shape):
    """Return the angles (shape + (3,)) of quaternions (lists) on floats, with libm's hypot."""
    abcd = [_abcd(*q) for q in quats]
    hyp = np.hypot([v for x in abcd for v in (x[2], x[0])],  # math.hypot is not libm's
                   [v for x in abcd for v in (x[3], x[1])]).tolist()
    return np.array([_euler_one(*x, hyp[2 * n], hyp[2 * n + 1])
                     for n, x in enumerate(abcd)]).reshape(shape + (3,))


def _abcd(q0, q1, q2, q3):
    """Return the paper's a, b, c, d: 'ZYX' reversed is extrinsic 'xyz', an even permutation."""
    return q3 - q1, q0 + q2, q1 + q3, q2 - q0


def _euler_one(a, b, c, d, hypot_cd, hypot_ab):
    """Return scipy's ``_get_angles`` (intrinsic, asymmetric, sign 1) on floats."""
    second = 2 * math.atan2(hypot_cd, hypot_ab)
    half_sum, half_diff = math.atan2(b, a), math.atan2(d, c)
    if abs(second) <= 1e-7:
        first, third = 2 * half_sum, 0.0
    elif abs(second - math.pi) <= 1e-7:
        first, third = 2 * half_diff, 0.0
    else:
        first, third = half_sum + half_diff, half_sum - half_diff
    angles = [first, second - math.pi / 2, third]
    return [x + 2 * math.pi if x < -math.pi else x - 2 * math.pi if x > math.pi else x
            for x in angles]
