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
The fine phase's solutions: one Solution per filter step, and whether it is aligned.

The builder keeps what a fine phase needs besides the filter: when it started (the solutions'
elapsed time) and the turn advisor of a single run.
"""

import functools
import math

import numpy as np

from insalign_ros.core.alignment.solution import PHASE_ALIGNED, PHASE_FINE, Solution
from insalign_ros.core.alignment.turn_advice import TurnAdvisor
from insalign_ros.core.nav import dcm, earth
from insalign_ros.core.nav.rotvec import rotvec_to_dcm


class SolutionBuilder:
    """Build the Solution of each fine filter step from the filter and the monitors."""

    def __init__(self, config, runs, rate_offset, motion, gate, noise):
        """Keep the configuration (the aligned thresholds) and the parts a solution reports."""
        self._config = config
        self._runs = runs
        self._rate_offset = rate_offset
        self._motion = motion
        self._gate = gate
        self._noise = noise
        self._turn_advisor = None
        self._fine_start_ns = 0

    def start(self, filter_config, t_ns):
        """Start a fine phase at ``t_ns`` with a filter configured by ``filter_config``."""
        self._turn_advisor = TurnAdvisor(filter_config) if self._runs == 1 else None
        self._fine_start_ns = int(t_ns)

    def make(self, fine_filter, t_ns, result, stationary, at_rest, samples) -> Solution:
        """Return the solution of a filter step, its phase PHASE_ALIGNED or PHASE_FINE."""
        f = fine_filter
        solution = Solution(
            t_ns=t_ns, phase=PHASE_FINE, C_nb=f.C_nb, P=f.P.copy(),
            accel_bias_b=f.accel_bias_b,
            gyro_bias_b=f.gyro_bias_b + self._rate_offset.total_b,  # the removed offset too
            velocity_n=result.velocity_n, nis=result.nis, nis_dof=result.nis_dof,
            stationary=stationary, heading_known=f.heading_known,
            heading_aided=f.heading_ref_rad is not None,
            elapsed_s=(t_ns - self._fine_start_ns) * 1e-9, samples=samples,
            rejected=self._gate.counters.rejected, moving=self._motion.moving,
            motion_events=self._motion.events, motion_s=self._motion.current_s,
            at_rest=at_rest, zupt_applied=result.accepted,
            zero_rate_active=result.zero_rate_active,
            zero_rate_variance=result.zero_rate_variance, noise=self._noise.summary())
        solution.turn_advice = (None if self._turn_advisor is None else
                                self._turn_advisor.deferred(f, solution.elapsed_s))
        solution.phase = PHASE_ALIGNED if self._is_aligned(f, solution) else PHASE_FINE
        return solution

    def _is_aligned(self, fine_filter, solution) -> bool:
        """
        Return whether the heading and tilt sigmas are below the thresholds.

        Tilt is bounded by the largest horizontal attitude-error eigenvalue, which bounds both roll
        and pitch sigmas.
        """
        if not (solution.heading_known and solution.stationary):
            return False
        cfg = self._config
        if self._runs == 1:  # the same on floats (numpy calls cost more than the maths)
            (a, b), (_, d) = solution.P[0, 3:5, 3:5].tolist()
            tilt_sd = math.sqrt(0.5 * (a + d) + math.hypot(0.5 * (a - d), b))
            heading_sd = math.sqrt(fine_filter.heading_variance()[0])
            return tilt_sd < cfg.aligned_tilt_sd_rad and heading_sd < cfg.aligned_heading_sd_rad
        P_h = solution.phi_cov_n[:, :2, :2]
        half_trace = 0.5 * (P_h[:, 0, 0] + P_h[:, 1, 1])
        spread = np.hypot(0.5 * (P_h[:, 0, 0] - P_h[:, 1, 1]), P_h[:, 0, 1])
        tilt_sd = np.sqrt(half_trace + spread)
        heading_sd = np.sqrt(fine_filter.heading_variance())
        return bool(np.all(tilt_sd < cfg.aligned_tilt_sd_rad)
                    and np.all(heading_sd < cfg.aligned_heading_sd_rad))


@functools.lru_cache(maxsize=16)
def _omega_ie_n(latitude_rad):
    """Return ``earth.omega_ie_n`` (read-only: cached for the one latitude of a record)."""
    omega = earth.omega_ie_n(latitude_rad)
    omega.flags.writeable = False
    return omega


def at_stamp(solution, omega_ib_b, dt_s, latitude_rad, nominal_dt_s=None):
    """
    Move a solution's attitude back half a sample, to the instant of its stamp.

    A ROS ``Imu`` sample is the rate at its stamp, but the strapdown sums take sample k as
    constant over ``(t[k-1], t[k]]`` (a rectangle): the attitude they give at ``t[k]`` is the
    body's at ``t[k] + dt/2``. A body rocking at 0.8 deg/s (a parked vehicle: 0.1 deg at 1.3
    Hz) put a navigation-grade tilt 15 arcsec off against a 6.4 arcsec sigma. ``C_nb
    Exp(-omega_nb_b dt / 2)`` is the attitude at the stamp (``omega_nb_b`` from the last
    sample's rate ``omega_ib_b`` (runs, 3) FRD [rad/s], offset removed, less Earth rate; its
    noise moves it by ``ARW sqrt(dt) / 2``, below a microradian at every grade).
    ``nominal_dt_s``: the regular sample period, the most ``dt_s`` counts for.
    """
    dt_s = _half_sample_dt(dt_s, nominal_dt_s)
    omega_ie_n = _omega_ie_n(float(latitude_rad))
    C_nb = solution.C_nb
    if C_nb.shape[0] == 1:  # the CLI and the node: floats (numpy calls cost more)
        C = C_nb[0]
        w = (np.asarray(omega_ib_b[0]) - C.T.dot(omega_ie_n)) * (-0.5 * dt_s)
        solution.C_nb = C.dot(np.array(rotvec_to_dcm(*w.tolist())))[None]
        return solution
    omega_nb_b = np.asarray(omega_ib_b) - np.einsum('rji,j->ri', C_nb, omega_ie_n)
    solution.C_nb = C_nb @ dcm.from_rotvec(omega_nb_b * (-0.5 * dt_s))
    return solution


def at_stamps(pending, latitude_rad):
    """
    Apply :func:`at_stamp` to the solutions ``pending`` in one batched product.

    ``pending``: ``[(solution, omega_ib_b (runs, 3), dt_s, nominal_dt_s), ...]``. Bit for bit
    :func:`at_stamp` on each (``test_at_stamp.py``), at a tenth of its cost per solution.
    """
    if not pending:
        return
    C_nb = np.stack([s.C_nb for s, _, _, _ in pending])  # (solutions, runs, 3, 3)
    count, runs = C_nb.shape[:2]
    C_nb = C_nb.reshape(-1, 3, 3)
    w = np.stack([np.asarray(omega) for _, omega, _, _ in pending]).reshape(-1, 3)
    dt = np.repeat([_half_sample_dt(dt, nominal) for _, _, dt, nominal in pending], runs)
    omega_nb_b = w - np.einsum('rji,j->ri', C_nb, _omega_ie_n(float(latitude_rad)))
    moved = (C_nb @ dcm.from_rotvec(omega_nb_b * (-0.5 * dt)[:, None])).reshape(
        count, runs, 3, 3)
    for (solution, _, _, _), C in zip(pending, moved):
        solution.C_nb = C


def _half_sample_dt(dt_s, nominal_dt_s):
    """
    Return the time [s] the rectangle held the last sample for, at most a regular period.

    After dropped samples the last one held its rate over the gap: the half sample the
    rectangle added is still that of a regular period (``nominal_dt_s``; None: no cap).
    """
    return min(float(dt_s), float(nominal_dt_s)) if nominal_dt_s else float(dt_s)
