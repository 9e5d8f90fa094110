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
The fine filter's prediction and update of one run with a known heading, on 2-D arrays.

:func:`predict_update` is the middle of
:meth:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter.step` (predict with or without
the zero-rate clone, ZUPT [+ heading] [+ zero-rate] rows, Joseph update, motion gate) for
``runs == 1`` and a known heading: the same floating-point operations on the same operands as
the step's general code takes with one run (``ndarray.dot`` is ``@``'s BLAS call on 2-D
arrays), without its per-step building: the clone's blocks written in place, the zero-rate rows
and R kept from step to step, the decisions on Python bools, one-element flag arrays shared
(read only). ``test/core/test_single_run_step.py`` holds the two bit for bit
(``FineAlignmentFilter.one_run_path``), ``test/core/test_single_run.py`` against two runs.
"""

import numpy as np

from insalign_ros.core.ekf import N_STATES, single_run, zero_rate
from insalign_ros.core.nav import kalman

_N = N_STATES
_TRUE, _FALSE = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)
_TRUE.flags.writeable = False
_FALSE.flags.writeable = False


def flag(value):
    """Return the shared read-only one-run bool array of ``value``."""
    return _TRUE if value else _FALSE


class OneRunBlocks:
    """The augmented R of the zero-rate rows by row count, kept while the stacked R holds."""

    def __init__(self):
        self._noise = {}  # rows m -> (the R it holds, the (m + 3, m + 3) buffer)

    def noise(self, R, variance):
        """Return the (m + 3, m + 3) R with ``R`` (m, m) in its corner, ``variance`` after."""
        m = R.shape[-1]
        entry = self._noise.get(m)
        if entry is None or (entry[0] is not R and not np.array_equal(entry[0], R)):
            buffer = np.zeros((m + 3, m + 3))
            buffer[:m, :m] = R
            entry = self._noise[m] = (R, buffer)
        buffer = entry[1]
        buffer[m, m], buffer[m + 1, m + 1], buffer[m + 2, m + 2] = variance
        return buffer


def predict_update(f, C_start, zr_variance, rest):
    """
    Predict and update filter ``f`` (one run, heading known) over the newest interval.

    ``C_start`` (1, 3, 3) is the attitude before the mechanization, ``zr_variance`` the
    zero-rate variance (1, 3) or None, ``rest`` bool (1,) or None (at rest). Sets ``f.x`` and
    ``f.P``; returns ``velocity_n``, ``nis`` (1,), its degrees of freedom, the gain flag and
    the zero-rate flag (bool (1,) each).
    """
    cfg = f.config
    last = f._discretizer.last
    augmented = None
    if zr_variance is None:
        f.x, f.P = kalman.predict(f.x, f.P, last.Phi, last.Qd)
    else:
        augmented = zero_rate.predict_with_clone_one(f.x[0], f.P[0], last.Phi[0], last.Qd[0])
        f.x, f.P = augmented[0][None, :_N], augmented[1][None, :_N, :_N]
    at_rest = True if rest is None else bool(rest[0])
    velocity_n = f.v_n.copy()
    x, P = f.x[0], f.P[0]
    if f.heading_reference is None:  # ZuptRows.stack of the ZUPT alone
        H, R, innovation = f.zupt.H, f.zupt.R, velocity_n[0] - x[:3]
    else:  # ZUPT and heading rows (fine_filter._measurements)
        H_psi, R_psi, nu_psi = f.heading_reference.row_one(f.x, f.C_nb, f.heading_rad)
        H, R = f.zupt.stack_one(H_psi, R_psi)
        innovation = np.empty(4)
        innovation[:3] = velocity_n[0] - x[:3]
        innovation[3] = nu_psi
    zr_active = False
    if augmented is not None:
        aid = f.zero_rate_aid
        nu, zr_active = aid.decide_one(C_start[0], f.C_nb[0], augmented[0], augmented[1],
                                       zr_variance, rest)
        if zr_active:
            x, P = augmented
            H = aid.rows(H)
            R = f._one_run_blocks.noise(R, zr_variance[0].tolist())
            innovation = np.array(innovation.tolist() + nu)
    new_x, new_P, nis = kalman.update_one(x, P, innovation, H, R, _N)
    accepted = True
    if cfg.zupt_gate_nis > 0.0:
        # The ZUPT part alone (measurements.ZuptRows.gate_nis), from the prior P.
        zupt_nis = nis if H.shape[0] == 3 else single_run.zupt_nis(
            (P[:3, :3] + f.zupt.R).tolist(), innovation[:3].tolist())  # P_a's corner is P's
        accepted = zupt_nis <= cfg.zupt_gate_nis
    gain = accepted and at_rest
    if not gain:  # zero gain: the prior (kalman.update with accept False)
        new_x, new_P = x[:_N].copy(), kalman.symmetrized(P[:_N, :_N])
    f.x, f.P = new_x[None], new_P[None]
    if f.heading_reference is not None and not at_rest:
        f._heading_only_update(f.C_nb, ~rest)
    return velocity_n, np.array([nis]), H.shape[0], flag(gain), flag(zr_active and gain)
