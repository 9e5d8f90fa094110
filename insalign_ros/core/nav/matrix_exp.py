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
Matrix exponential of one square matrix in numpy: ``scipy.linalg.expm``'s algorithm.

Importing ``scipy.linalg`` costs about 0.2 s of ``insalign align``'s 0.5-s goal (its
array-API layer alone 0.14 s, issue 16): the Van Loan discretization calls :func:`expm`
instead. This is scipy 1.17's method step for step (Al-Mohy and Higham 2009: the Pade degree
and the scaling from exact 1-norms of the powers and of ``|A|^(2m+1)``; scipy's grouping of
the polynomial terms; ``I + 2 (V - U)^-1 U``; squaring), without scipy's special case for
triangular input. Only the order of the sums inside the products differs, so the results
agree with scipy's to round-off (``test/core/test_scipy_free.py``).
"""

import math

import numpy as np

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


def _norm1(A):
    return float(np.abs(A).sum(axis=0).max())


def _ell(value, norm, coeff, m):
    """Extra squarings the truncation term ``||  |A|^(2m+1) ||_1 = value`` asks for (>= 0)."""
    if value <= 0.0 or norm <= 0.0:
        return 0
    return max(0, math.ceil(math.log2(value / norm / coeff) / (2 * m)))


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
    s = max(0, math.ceil(math.log2(eta / _THETA[4]))) if eta > 0.0 else 0
    if s:
        abs_a *= 2.0 ** -s
        v *= 2.0 ** (-19.0 * s)  # spun 19 times so far
        norm *= 2.0 ** -s
    s += _ell(spin(8), norm, _COEFF[4], 13)
    if s:
        powers = [P * f ** -s for P, f in zip(powers[:4], (2.0, 4.0, 16.0, 64.0))] + [None]
    return 13, s, powers


def _pade(m, powers):
    """Return (U, V) of the degree-``m`` Pade approximant, scipy's grouping of the terms."""
    A, A2, A4, A6, A8 = powers
    b = _B[m]
    eye = np.eye(A.shape[0])
    if m == 3:
        return A.dot(A2) + b[1] * A, b[2] * A2 + b[0] * eye
    if m == 5:
        return A.dot(A4 + b[3] * A2 + b[1] * eye), b[4] * A4 + b[2] * A2 + b[0] * eye
    if m == 7:
        return (A.dot(A6 + b[5] * A4 + b[3] * A2 + b[1] * eye),
                b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye)
    if m == 9:
        return (A.dot(A8 + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye),
                b[8] * A8 + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye)
    inner = A6 + b[11] * A4 + b[9] * A2
    U = A.dot(A6.dot(inner) + (b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye))
    V = A6.dot(b[12] * A6 + b[10] * A4 + b[8] * A2) + (b[6] * A6 + b[4] * A4 + b[2] * A2
                                                       + b[0] * eye)
    return U, V


def expm(A):
    """Return ``exp(A)`` of a square float matrix ``A`` (n, n) [dimensionless]."""
    A = np.asarray(A, dtype=float)
    if A.shape == (1, 1):
        return np.exp(A)
    if np.count_nonzero(A) == np.count_nonzero(np.diagonal(A)):  # diagonal
        return np.diag(np.exp(np.diagonal(A)))
    m, s, powers = _structure(A)
    U, V = _pade(m, powers)
    E = 2.0 * np.linalg.solve(V - U, U)
    E[np.diag_indices_from(E)] += 1.0
    for _ in range(s):
        E = E.dot(E)
    return E
