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
Matrix exponential of one square matrix in numpy (Higham 2005, scaling and squaring, Pade).

``scipy.linalg.expm`` is the same method (with Al-Mohy and Higham's refined choice of the
scaling), but importing ``scipy.linalg`` costs about 0.2 s of ``insalign align``'s 0.5-s goal
(its array-API layer alone 0.14 s): the Van Loan discretization calls :func:`expm` instead.
Results agree with scipy's to round-off (``test/core/test_scipy_free.py``).
"""

import math

import numpy as np

# Backward-error bounds theta_m of the Pade approximants (Higham 2005, Table 2.3).
_THETA = ((3, 1.495585217958292e-2), (5, 2.539398330063230e-1),
          (7, 9.504178996162932e-1), (9, 2.097847961257068e0))
_THETA_13 = 5.371920351148152e0
_B = {
    3: (120., 60., 12., 1.),
    5: (30240., 15120., 3360., 420., 30., 1.),
    7: (17297280., 8648640., 1995840., 277200., 25200., 1512., 56., 1.),
    9: (17643225600., 8821612800., 2075673600., 302702400., 30270240., 2162160., 110880.,
        3960., 90., 1.),
    13: (64764752532480000., 32382376266240000., 7771770303897600., 1187353796428800.,
         129060195264000., 10559470521600., 670442572800., 33522128640., 1323241920.,
         40840800., 960960., 16380., 182., 1.),
}


def _pade(A, m):
    """Return (U, V) of the degree-``m`` Pade approximant: ``exp(A) ~ (V - U)^-1 (V + U)``."""
    b = _B[m]
    eye = np.eye(A.shape[0])
    A2 = A.dot(A)
    if m == 13:
        A4 = A2.dot(A2)
        A6 = A4.dot(A2)
        U = A.dot(A6.dot(b[13] * A6 + b[11] * A4 + b[9] * A2)
                  + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
        V = (A6.dot(b[12] * A6 + b[10] * A4 + b[8] * A2)
             + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye)
        return U, V
    powers = [eye, A2]
    while len(powers) <= m // 2:
        powers.append(powers[-1].dot(A2))
    U = A.dot(sum(b[2 * k + 1] * powers[k] for k in range(m // 2 + 1)))
    V = sum(b[2 * k] * powers[k] for k in range(m // 2 + 1))
    return U, V


def expm(A):
    """Return ``exp(A)`` of a square float matrix ``A`` (n, n) [dimensionless]."""
    A = np.asarray(A, dtype=float)
    norm = float(np.abs(A).sum(axis=0).max()) if A.size else 0.0
    for m, theta in _THETA:
        if norm <= theta:
            U, V = _pade(A, m)
            return np.linalg.solve(V - U, V + U)
    s = max(0, math.ceil(math.log2(norm / _THETA_13)))
    U, V = _pade(A / 2.0 ** s, 13)
    E = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        E = E.dot(E)
    return E
