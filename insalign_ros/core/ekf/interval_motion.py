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
Find the runs that moved over a filter interval and the specific force of their error model.

At rest the error model linearizes about the rest specific force ``-g_n``. Where the body moved
(the caller says it was not at rest, or its mean acceleration is beyond the rest motion a ZUPT
allows) :func:`specific_force_n` gives the interval's own mean specific force instead, so the
covariance grows by what the motion does to the attitude errors.
"""

import math

import numpy as np

from insalign_ros.core.ekf import single_run


_rest_cache = [None]  # (config, T, g_n, terms) of the last call


def _rest_terms(config, T, g_n):
    """Return the rest check's constant variance term, ``g_z^2`` and ``g_n`` as a list."""
    entry = _rest_cache[0]
    if entry is None or entry[0] is not config or entry[1] != T or entry[2] is not g_n:
        terms = (config.accel_vrw ** 2 / T + 2.0 * (config.zupt_sigma_mps / T) ** 2,
                 float(g_n[2]) ** 2, g_n.tolist())
        entry = _rest_cache[0] = (config, T, g_n, terms)
    return entry[3]


def specific_force_n(config, C_nb, P, dv_b, T, g_n, at_rest):
    """
    Return the specific force for F and the normalized rest decision of one interval.

    ``at_rest`` is bool (runs,) or None (all at rest); ``dv_b`` (runs, 3) [m/s] over ``T``
    [s]; ``C_nb`` the attitude at the start of the interval, ``P`` the covariance before
    it. Returns ``(f_n, at_rest)``: ``f_n`` (runs, 3) NED [m/s^2] or None (all at rest and
    not accelerating), ``at_rest`` as bool (runs,) or None when all runs were at rest.
    """
    runs = C_nb.shape[0]
    f_n = None
    if at_rest is None:
        return f_n, at_rest
    if not (type(at_rest) is np.ndarray and at_rest.dtype == bool
            and at_rest.shape == (runs,)):  # the aligner's own: as it is
        at_rest = np.broadcast_to(np.asarray(at_rest, dtype=bool), (runs,))
    # The interval's mean specific force in NED (dv_b is in the start-of-interval
    # frame). It replaces the rest value -g_n in F where the body moved: the runs not
    # at rest, and those whose mean acceleration is beyond the rest motion a ZUPT
    # allows (a constant acceleration the detector may not see; the gate rejects it).
    # The INS's own tilt error shows up as g phi in f_meas: it is budgeted too.
    if runs == 1 and at_rest[0]:
        rest_var, g_z2, g_list = _rest_terms(config, T, g_n)
        rest_sd = math.sqrt(rest_var + g_z2 * (float(P[0, 3, 3]) + float(P[0, 4, 4])))
        if not single_run.accelerating(C_nb[0].tolist(), dv_b[0].tolist(), T, g_list,
                                       5.0 * rest_sd):
            return None, None  # at rest, not accelerating: the rest F
        moved = np.ones(1, dtype=bool)
    else:
        tilt_var = P[:, 3, 3] + P[:, 4, 4]
        rest_sd = np.sqrt(config.accel_vrw ** 2 / T + 2.0 * (config.zupt_sigma_mps / T) ** 2
                          + g_n[2] ** 2 * tilt_var)
        f_meas = (C_nb @ dv_b[..., None])[..., 0] / T
        accelerating = np.linalg.norm(f_meas + g_n, axis=-1) > 5.0 * rest_sd
        moved = ~at_rest | accelerating
    if moved.any():
        f_meas = (C_nb @ dv_b[..., None])[..., 0] / T
        f_n = np.where(moved[:, None], f_meas, -g_n)
    if at_rest.all():
        at_rest = None
    return f_n, at_rest
