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
Matrix exponential of one square matrix in numpy: ``scipy.linalg.expm``'s bits.

Importing ``scipy.linalg`` costs about 0.2 s of ``insalign align``'s 0.5-s goal (issue 16):
the Van Loan discretization calls :func:`expm` instead. This is scipy 1.17's method operation
for operation (``scipy/linalg/src/_matfuncs_expm.c`` and ``_matfuncs.py``: Al-Mohy and Higham
2009's degree and scaling from exact 1-norms; the same element-wise sums in the same order; the
same BLAS products, which numpy's ``dot`` computes with the same kernels; LAPACK ``getrf`` of
``(V - U)^T`` and ``getrs('T')``, called through ctypes in numpy's own LAPACK because numpy has
no transposed solve; squaring; the triangular special case), so the results are scipy's bit for
bit on this machine's libraries (``test/core/test_scipy_free.py``). Where numpy's LAPACK is not
found the solve falls back to ``numpy.linalg.solve`` (scipy's result to round-off).
"""

import ctypes
import functools
import math
import threading

import numpy as np
from numpy.linalg import _umath_linalg

_THETA = (1.495585217958292e-002, 2.539398330063230e-001, 9.504178996162932e-001,
          2.097847961257068e+000, 4.25)
"""Largest ``eta`` of each degree 3, 5, 7, 9, 13 (scipy's ``pick_pade_structure_d``)."""
_COEFF = (1.1191048088221578e-11, 1.1167770708198077e-06, 4.9826124310493469e-01,
          6.5662862500000000e+05, 1.2573361865339437e+19)
"""Its bounds on the truncation term of each degree (``ell`` of Al-Mohy and Higham)."""
_B = {
    3: (120.0, 60.0, 12.0),
    5: (30240.0, 15120.0, 3360.0, 420.0, 30.0),
    7: (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0),
    9: (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
        110880.0, 3960.0, 90.0),
    13: (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
         129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
         40840800.0, 960960.0, 16380.0, 182.0),
}
"""Pade coefficients ``b_0 .. b_(m-1)`` (``b_m = 1``)."""


def _find_lapack():
    """Return (getrf, getrs, ctypes int type) of numpy's LAPACK, or None if not found."""
    try:
        lib = ctypes.CDLL(_umath_linalg.__file__)  # its symbols and those it links
    except OSError:
        return None
    # ILP64 builds of numpy always suffix their symbols; unsuffixed LAPACK takes 32-bit ints
    for prefix, suffix, integer in (('scipy_', '_64_', ctypes.c_int64),
                                    ('', '_64_', ctypes.c_int64), ('', '64_', ctypes.c_int64),
                                    ('scipy_', '_', ctypes.c_int32), ('', '_', ctypes.c_int32)):
        try:
            getrf = getattr(lib, prefix + 'dgetrf' + suffix)
            getrs = getattr(lib, prefix + 'dgetrs' + suffix)
        except AttributeError:
            continue
        getrf.restype = getrs.restype = None
        getrf.argtypes = [ctypes.c_void_p] * 6
        getrs.argtypes = [ctypes.c_void_p] * 9 + [ctypes.c_size_t]  # + TRANS's length
        return getrf, getrs, integer
    return None


_LAPACK = _find_lapack()


class _Workspace(threading.local):
    """Per-thread LAPACK buffers of each size: ``.ctypes.data`` costs 2 us per call."""

    def get(self, n):
        """Return (W, X, ipiv, the ctypes n and info, their and the buffers' addresses)."""
        found = self.__dict__.get(n)
        if found is None:
            getrf, getrs, integer = _LAPACK
            W, X = np.empty((n, n)), np.empty((n, n))
            ipiv = np.empty(n, dtype=np.int64 if integer is ctypes.c_int64 else np.int32)
            size, info = integer(n), integer(0)
            found = self.__dict__[n] = (W, X, info, ctypes.addressof(size),
                                        ctypes.addressof(info), W.ctypes.data, X.ctypes.data,
                                        ipiv.ctypes.data, size, ipiv)
        return found


_WORKSPACE = _Workspace()


def _solve_transposed(V, U):
    """
    Return ``2 (V - U)^-1 U`` (n, n) C-contiguous, as scipy computes it.

    ``getrf`` of the memory of ``V - U`` (its transpose, column-major) and ``getrs('T')``.
    """
    if _LAPACK is None:
        return 2.0 * np.linalg.solve(V - U, U)
    getrf, getrs, _ = _LAPACK
    W, X, info, n, info_ref, w, x, ipiv = _WORKSPACE.get(V.shape[0])[:8]
    np.subtract(V, U, out=W)  # scipy's daxpy(-1)
    X[...] = U.T  # column-major U
    getrf(n, n, w, n, ipiv, info_ref)
    getrs(b'T', n, n, w, n, ipiv, x, n, info_ref, 1)
    if info.value:
        raise np.linalg.LinAlgError(f'expm: getrf/getrs failed (info {info.value})')
    return np.multiply(X.T, 2.0, order='C')  # scipy's dscal(2), back to row-major


@functools.lru_cache(maxsize=None)
def _off_diagonal(n):
    """Flat indices of the strictly lower and the strictly upper entries of an (n, n)."""
    lower = np.flatnonzero(np.tri(n, n, -1, dtype=bool))
    return lower, np.flatnonzero(np.tri(n, n, -1, dtype=bool).T)


def _norm1(A):
    # column sums row after row, as scipy's loop (numpy reduces axis 0 in that order)
    return float(np.abs(A).sum(axis=0).max())


def _ceil_int(x):
    """C's ``(int) ceil(x)`` clamped at 0 as scipy uses it (-inf, inf, nan give INT_MIN: 0)."""
    return max(0, math.ceil(x)) if math.isfinite(x) else 0


def _ell(value, norm, coeff, m):
    """Extra squarings the truncation term ``||  |A|^(2m+1) ||_1 = value`` asks for (>= 0)."""
    if value <= 0.0 or norm <= 0.0:  # log2 of 0: -inf
        return 0
    return _ceil_int(math.log2(value / norm / coeff) / (2 * m))


def _structure(A):
    """Return the Pade degree m, the scaling s and the scaled powers [A, A^2, A^4, A^6, A^8]."""
    abs_a = np.abs(A)
    v = np.ones(A.shape[0]).dot(abs_a)  # ones times |A|^k: ||  |A|^k ||_1 = max(v)

    def spin(times):
        nonlocal v
        for _ in range(times):
            v = v.dot(abs_a)
        return float(v.max())

    norm = float(v.max())
    A2 = A.dot(A)
    A4 = A2.dot(A2)
    A6 = A2.dot(A4)
    powers = [A, A2, A4, A6, None]
    d6 = _norm1(A6) ** (1.0 / 6.0)
    eta = max(_norm1(A4) ** 0.25, d6)
    if _ell(spin(6), norm, _COEFF[0], 3) == 0 and eta < _THETA[0]:
        return 3, 0, powers
    if _ell(spin(4), norm, _COEFF[1], 5) == 0 and eta < _THETA[1]:
        return 5, 0, powers
    powers[4] = A8 = A4.dot(A4)
    d8 = _norm1(A8) ** 0.125
    eta = max(d6, d8)
    if _ell(spin(4), norm, _COEFF[2], 7) == 0 and eta < _THETA[2]:
        return 7, 0, powers
    if _ell(spin(4), norm, _COEFF[3], 9) == 0 and eta < _THETA[3]:
        return 9, 0, powers
    eta = min(eta, max(d8, _norm1(A4.dot(A6)) ** 0.1))
    s = _ceil_int(math.log2(eta / _THETA[4])) if eta > 0.0 else 0
    if s:
        abs_a *= 2.0 ** -s
        v *= 2.0 ** (-19.0 * s)  # spun 19 times so far
        norm *= 2.0 ** -s
    s += _ell(spin(8), norm, _COEFF[4], 13)
    if s:
        powers = [P * f ** -s for P, f in zip(powers[:4], (2.0, 4.0, 16.0, 64.0))] + [None]
    return 13, s, powers


def _plus_diagonal(M, value):
    """Add ``value`` to the diagonal only, as scipy does (no ``+ 0.0`` turning -0.0 into 0.0)."""
    M.flat[::M.shape[0] + 1] += value
    return M


def _pade(m, powers):
    """Return (U, V) of the degree-``m`` Pade approximant: scipy's sums in scipy's order."""
    A, A2, A4, A6, A8 = powers
    b = _B[m]
    if m == 3:
        return A.dot(A2) + b[1] * A, _plus_diagonal(b[2] * A2, b[0])
    if m == 5:
        return (A.dot(_plus_diagonal(A4 + b[3] * A2, b[1])),
                _plus_diagonal(b[4] * A4 + b[2] * A2, b[0]))
    if m == 7:
        return (A.dot(_plus_diagonal(A6 + b[5] * A4 + b[3] * A2, b[1])),
                _plus_diagonal(b[6] * A6 + b[4] * A4 + b[2] * A2, b[0]))
    if m == 9:
        return (A.dot(_plus_diagonal(A8 + b[7] * A6 + b[5] * A4 + b[3] * A2, b[1])),
                _plus_diagonal(b[8] * A8 + b[6] * A6 + b[4] * A4 + b[2] * A2, b[0]))
    N = _plus_diagonal(b[7] * A6 + b[5] * A4 + b[3] * A2, b[1])
    R = _plus_diagonal(b[6] * A6 + b[4] * A4 + b[2] * A2, b[0])
    V = A6.dot(b[12] * A6 + b[10] * A4 + b[8] * A2) + R
    # scipy 1.17's last gemm has beta = 1 on the buffer holding A6 (its real-valued code; the
    # complex one has 0): U gets + A6, a relative change of order 1e-16 (b_1 A ~ 3e16 A)
    U = A.dot(A6.dot(A6 + b[11] * A4 + b[9] * A2) + N) + A6
    return U, V


def _exp_sinch(x):
    """Divided differences of exp on neighbours of ``x`` (Higham's (10.42), scipy's form)."""
    lexp_diff = np.diff(np.exp(x))
    l_diff = np.diff(x)
    zero = l_diff == 0.0
    lexp_diff[~zero] /= l_diff[~zero]
    lexp_diff[zero] = np.exp(x[:-1][zero])
    return lexp_diff


def expm(A):
    """Return ``exp(A)`` of a square float matrix ``A`` (n, n) [dimensionless]."""
    A = np.asarray(A, dtype=float)
    if A.shape == (1, 1):
        return np.exp(A)
    below, above = _off_diagonal(A.shape[0])
    flat = A.ravel()
    upper, lower = not flat[below].any(), not flat[above].any()
    if upper and lower:  # diagonal
        return np.diag(np.exp(np.diagonal(A)))
    m, s, powers = _structure(A)
    U, V = _pade(m, powers)
    E = _plus_diagonal(_solve_transposed(V, U), 1.0)
    if s and (upper or lower):  # Code Fragment 2.1 of Al-Mohy and Higham: exact diagonals
        diag = np.diagonal(A)
        off = np.diagonal(A, 1 if upper else -1)
        k = np.arange(A.shape[0] - 1)
        E.flat[::E.shape[0] + 1] = np.exp(diag * 2 ** -s)
        for i in range(s - 1, -1, -1):
            E = E @ E
            E.flat[::E.shape[0] + 1] = np.exp(diag * 2.0 ** -i)
            exp_off = _exp_sinch(diag * 2.0 ** -i) * (off * 2 ** -i)
            E[(k, k + 1) if upper else (k + 1, k)] = exp_off
    else:
        for _ in range(s):
            E = E @ E
    if upper or lower:  # scipy zeroes the other triangle
        return np.triu(E) if upper else np.tril(E)
    return E
