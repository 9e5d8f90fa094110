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
Observability of the alignment error model (the paper's section "Observability Analyses").

``O(F, H) = [H; H F; ...; H F^(n-1)]`` for a time-invariant segment, and the stripped
observability matrix of Meskin and Bar-Itzhack (1992) for piecewise-constant segments, which
stacks the segments' own ``O_j`` (valid when each null(O_j) lies in null(F_j), as it does here).

The entries span many decades (Earth rate 7e-5 rad/s to g = 9.8 m/s^2), so the rank is taken
after equilibrating rows and columns, and the unobservable states are named the way the paper
names B_N, B_E and D_E: the sensor errors that, once fixed, leave every other state observable.
"""

import dataclasses
import itertools

import numpy as np

from insalign_ros.core.nav import earth, error_model

_RANK_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class ObservabilityResult:
    """Rank of an observability matrix and the names of the states it cannot see."""

    name: str
    rank: int
    unobservable: tuple

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {'name': self.name, 'rank': self.rank, 'unobservable': list(self.unobservable)}


def observability_matrix(F, H):
    """``[H; H F; ...; H F^(n-1)]``, shape (m n, n)."""
    F = np.asarray(F, dtype=float)
    blocks = [np.asarray(H, dtype=float)]
    for _ in range(F.shape[0] - 1):
        blocks.append(blocks[-1] @ F)
    return np.vstack(blocks)


def stripped_observability_matrix(segments):
    """Stack ``O(F_j, H_j)`` of piecewise-constant segments ``[(F_1, H_1), ...]``."""
    return np.vstack([observability_matrix(F, H) for F, H in segments])


def _equilibrate(O):  # noqa: E741 (O: observability matrix)
    """Scale rows then columns of O to unit infinity norm (rank is invariant)."""
    O = np.asarray(O, dtype=float)  # noqa: E741 (O: observability matrix)
    row = np.abs(O).max(axis=1)
    O = O[row > 0] / row[row > 0, None]  # noqa: E741 (O: observability matrix)
    col = np.abs(O).max(axis=0)
    return O / np.where(col > 0, col, 1.0)


def _rank(M, threshold) -> int:
    """Return the number of singular values of M above ``threshold``."""
    return int(np.sum(np.linalg.svd(M, compute_uv=False) > threshold)) if M.size else 0


def numerical_rank(O, tol=_RANK_TOL) -> int:  # noqa: E741 (O: observability matrix)
    """Rank of O after equilibration, singular values below ``tol * s_max`` dropped."""
    O_eq = _equilibrate(O)
    return _rank(O_eq, tol * np.linalg.norm(O_eq, 2)) if O_eq.size else 0


def unobservable_states(O, names=error_model.STATE_NAMES, tol=_RANK_TOL):  # noqa: E741
    """
    Return the first set of ``n - rank`` states whose removal leaves the rest observable.

    At rest almost no state is observable on its own: only combinations such as
    ``g phi_E + B_N`` are. Like the paper, we name the sensor errors that cannot be
    calibrated: fixing them at their prior makes every other state observable. Candidate sets
    are tried with the bias states first, each group in state order (eq. 20); the navigation
    states are tried only when no set of biases will do.
    """
    O_eq = _equilibrate(O)
    n = O_eq.shape[1]
    threshold = tol * np.linalg.norm(O_eq, 2)
    deficiency = n - _rank(O_eq, threshold)
    if deficiency == 0:
        return ()
    biases = [i for i in range(n) if names[i][0] in 'BD']
    order = biases + [i for i in range(n) if i not in biases]
    for removed in itertools.combinations(order, deficiency):
        kept = [i for i in range(n) if i not in removed]
        if _rank(O_eq[:, kept], threshold) == len(kept):
            return tuple(names[i] for i in sorted(removed))
    raise AssertionError('a rank-deficient matrix always has a removable set of columns')


def analyse(name, O, names=error_model.STATE_NAMES) -> ObservabilityResult:  # noqa: E741
    """Rank and unobservable states of an observability matrix."""
    return ObservabilityResult(name, numerical_rank(O), unobservable_states(O, names))


def paper_model(latitude_rad, height_m=0.0):
    """F of the paper's level, north-facing case at rest (eq. 22), shape (12, 12)."""
    g = earth.normal_gravity(latitude_rad, height_m)
    return error_model.system_matrix(np.eye(3), np.array([0.0, 0.0, -g]),
                                     latitude_rad, height_m)


def measurement_matrix(heading: bool, C_nb=None):
    """H of case 1 (ZUPT, eq. 31) or case 2 (ZUPT and heading, eq. 32)."""
    H = error_model.zupt_matrix()
    if not heading:
        return H
    row = np.zeros((1, error_model.N_STATES))
    row[0, error_model.PHI] = error_model.heading_jacobian(np.eye(3) if C_nb is None
                                                           else C_nb)
    return np.vstack([H, row])


def paper_cases(latitude_rad, height_m=0.0):
    """Observability of the paper's two cases: ZUPT, and ZUPT plus a known heading."""
    F = paper_model(latitude_rad, height_m)
    return [analyse('zupt', observability_matrix(F, measurement_matrix(False))),
            analyse('zupt_heading', observability_matrix(F, measurement_matrix(True)))]
