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
Kalman-filter building blocks, batched over any leading axes (filterpy vocabulary).

Shapes: ``x`` (..., n), ``P`` (..., n, n), ``H`` (..., m, n), ``R`` (..., m, m).
"""

import functools

import numpy as np
from numpy.linalg import _umath_linalg

from insalign_ros.core.nav.matrix_exp import expm


def van_loan(F, Qc, T):
    """
    Exact discretization of ``dx/dt = F x + w``, ``E[w w^T] = Qc delta(t)`` over ``T``.

    Van Loan (1978): with ``M = [[-F, Qc], [0, F^T]] T``, ``expm(M) = [[., Phi^-1 Qd],
    [0, Phi^T]]``.

    Returns
    -------
    Phi, Qd : ndarray, shape (..., n, n)
        State transition matrix and discrete process-noise covariance.

    """
    F = np.asarray(F, dtype=float)
    n = F.shape[-1]
    T = np.asarray(T, dtype=float)[..., None, None]
    M = np.zeros(np.broadcast_shapes(F.shape[:-2], np.shape(Qc)[:-2], T.shape[:-2])
                 + (2 * n, 2 * n))
    M[..., :n, :n] = -F * T
    M[..., :n, n:] = np.asarray(Qc) * T
    M[..., n:, n:] = np.swapaxes(F, -1, -2) * T
    E = np.empty_like(M)
    for index in np.ndindex(M.shape[:-2]):
        E[index] = expm(M[index])
    Phi = np.swapaxes(E[..., n:, n:], -1, -2)
    Qd = Phi @ E[..., :n, n:]
    return Phi, 0.5 * (Qd + np.swapaxes(Qd, -1, -2))


def predict(x, P, Phi, Qd):
    """Propagate mean and covariance: ``x <- Phi x``, ``P <- Phi P Phi^T + Qd``."""
    if x.ndim == 2 and x.shape[0] == 1 and Phi.ndim == 3:  # one run: 2-D BLAS, no einsum
        Phi0 = Phi[0]
        P0 = Phi0.dot(P[0]).dot(Phi0.T)
        P0 += Qd[0] if Qd.ndim == 3 else Qd
        return Phi0.dot(x[0])[None], symmetrized(P0)[None]
    x = np.einsum('...ij,...j->...i', Phi, x)
    P = Phi @ P @ np.swapaxes(Phi, -1, -2) + Qd
    return x, 0.5 * (P + np.swapaxes(P, -1, -2))


@functools.lru_cache(maxsize=8)
def _identity(n):
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


def update(x, P, innovation, H, R, accept=None, gain_map=None):
    """
    Measurement update in Joseph form.

    ``P = (I - K H) P (I - K H)^T + K R K^T`` stays symmetric positive semi-definite under
    round-off and is valid for any gain, which the gated (rejected) runs rely on.

    Parameters
    ----------
    x, P : ndarray, shape (..., n) and (..., n, n)
        Prior mean and covariance.
    innovation : ndarray, shape (..., m)
        Measurement minus its prediction ``z - H x``.
    H, R : ndarray, shape (..., m, n) and (..., m, m)
        Measurement matrix and measurement noise covariance.
    accept : ndarray of bool, shape (...), optional
        Runs whose update is applied; the others keep ``x`` and ``P`` (zero gain).
    gain_map : ndarray, shape (..., n, n), optional
        The gain used is ``gain_map K`` (a constrained, suboptimal gain; ``P`` is then the
        covariance of the estimate it gives).

    Returns
    -------
    x, P : updated mean and covariance.
    nis : ndarray, shape (...)
        Normalized innovation squared ``innovation^T S^-1 innovation`` (chi-square with m
        degrees of freedom when the filter is consistent).

    """
    if x.ndim == 2 and x.shape[0] == 1 and gain_map is None:
        return _update_one(x[0], P[0], innovation[0], H[0] if H.ndim == 3 else H,
                           R[0] if R.ndim == 3 else R,
                           None if accept is None else bool(np.asarray(accept).reshape(-1)[0]))
    PHt = P @ np.swapaxes(H, -1, -2)
    S_inv = _inv(H @ PHt + R)
    nis = np.einsum('...i,...ij,...j->...', innovation, S_inv, innovation)
    K = PHt @ S_inv
    if gain_map is not None:
        K = gain_map @ K
    if accept is not None:
        K = K * np.asarray(accept, dtype=float)[..., None, None]
    I_KH = _identity(P.shape[-1]) - K @ H
    P = I_KH @ P @ np.swapaxes(I_KH, -1, -2) + K @ R @ np.swapaxes(K, -1, -2)
    x = x + np.einsum('...ij,...j->...i', K, innovation)
    return x, 0.5 * (P + np.swapaxes(P, -1, -2)), nis


def _inv(S):
    """
    ``np.linalg.inv`` of a square matrix (stack) without its wrapper (the same LAPACK gufunc).

    The wrapper's checks and ``errstate`` cost 5 us of an 8 us call; ``S = H P H^T + R`` with
    R positive definite is never singular (a singular one would give NaN, not LinAlgError).
    """
    return _umath_linalg.inv(S, signature='d->d')


def _update_one(x, P, innovation, H, R, accept):
    """
    :func:`update` of one run on 2-D arrays: the same operations, without the batch loops.

    Returns the batched shapes (leading axis 1).
    """
    if accept is False:  # zero gain: the prior, as the general path gives it
        S_inv = _inv(H.dot(P.dot(H.T)) + R)
        nis = np.array([innovation.dot(S_inv.dot(innovation))])
        return x[None].copy(), symmetrized(P)[None], nis
    x, P, nis = update_one(x, P, innovation, H, R, x.shape[-1])
    return x[None], P[None], np.array([nis])


def update_one(x, P, innovation, H, R, keep):
    """
    One run's :func:`update` on 2-D arrays, the result cut to its first ``keep`` states.

    ``x`` (n,), ``P`` (n, n), ``innovation`` (m,), ``H`` (m, n), ``R`` (m, m). Returns ``x``
    (keep,) and ``P`` (keep, keep), both new contiguous arrays, and the NIS (a float): the
    same BLAS calls as :func:`update` (``ndarray.dot`` on 2-D arrays is ``@``'s call, with
    less overhead), the symmetrization on the kept block only (element by element the same).
    """
    PHt = P.dot(H.T)
    S = H.dot(PHt)
    S += R
    S_inv = _inv(S)
    nis = float(innovation.dot(S_inv.dot(innovation)))
    K = PHt.dot(S_inv)
    I_KH = _identity(P.shape[-1]) - K.dot(H)
    P = I_KH.dot(P).dot(I_KH.T)
    P += K.dot(R).dot(K.T)
    x = x[:keep] + K.dot(innovation)[:keep]
    return x, symmetrized(P[:keep, :keep]), nis


def symmetrized(P):
    """Return ``0.5 * (P + P.T)`` of a square 2-D ``P`` as a new contiguous array (its bits)."""
    # A transposed copy and in-place operations: the same sums and halvings, less overhead
    # than a ufunc over a transposed (strided) operand.
    S = P.T.copy()
    S += P
    S *= 0.5
    return S
