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
The hand-over from coarse to fine alignment: the filter's initial attitude and priors.

The attitude comes from the coarse window (levelled, with its heading if resolved), from a
given initial attitude, or from both (a given heading on the window's levelling); the window's
gyro scatter primes the zero-rate estimator.
"""

import dataclasses

import numpy as np

from insalign_ros.core.alignment.gyrocompass import joint_prior
from insalign_ros.core.ekf import zero_rate
from insalign_ros.core.nav import error_model, frames


def initial_attitude(cfg, window, runs, initial_rot_nb):
    """
    Return (C_nb (runs, 3, 3), filter configuration, heading_known) for a fine filter now.

    ``window``: the coarse window (None when coarse alignment is off); ``initial_rot_nb``:
    an initial attitude stack overriding ``cfg.initial_rph_rad`` without a window (or None).
    """
    sd = list(cfg.initial_attitude_sd_rad)
    heading_known = True
    if window is None:
        C_nb = (_C_from_rph(cfg.initial_rph_rad, runs) if initial_rot_nb is None
                else initial_rot_nb.as_matrix().reshape(-1, 3, 3))
    elif cfg.initial_rph_rad is not None:
        C_nb = window.level_dcm(cfg.initial_rph_rad[2])
    elif window.heading_sd <= cfg.heading_resolvable_sd_rad:
        C_nb = window.attitude_dcm()
        # The window's own honest sigma (its data are not filtered again); ``paper``
        # keeps at least eq. 35's prior, as before the zero-rate work.
        sd[2] = (window.heading_sd if cfg.coarse_prior == 'window'
                 else max(sd[2], window.heading_sd))
    else:
        C_nb = window.level_dcm(0.0)
        heading_known = False
    return C_nb, dataclasses.replace(cfg, initial_attitude_sd_rad=tuple(sd)), heading_known


def correlate_window_heading(fine_filter, cfg, window):
    """
    Give a heading the window resolved its covariance with the biases it came through.

    The window's heading error is mostly ``D_E / (Omega cos L)``: the east gyro bias the filter
    also carries as a state. Taken as independent, the filter counts that bias twice and its
    heading sigma ends below what the bias allows (HG4930-class preset, 50 runs: heading RMS
    error/sigma 1.37). The heading rows of :func:`~.gyrocompass.joint_prior` of the window's
    means are put in P (its variance at least the window's); the tilt rows stay the prior's.
    """
    if window is None or cfg.initial_rph_rad is not None:
        return
    # A swaying window is aligned in inertial frames, but its heading error is the same east
    # gyro bias over Earth rate (preset stim300 rocking in a parked vehicle, counted twice:
    # heading RMS(error/sigma) 1.58, 4 sigma); its variance stays at least the window's.
    jp = joint_prior(window.f_mean, window.omega_mean, window.averaging_s, fine_filter.config)
    P = fine_filter.P.copy()
    d = error_model.PHI_D
    biases = np.arange(error_model.BA.start, error_model.BG.stop)
    P[:, d, d] = np.maximum(P[:, d, d], jp[:, d, d])
    P[:, d, biases] = jp[:, d, biases]
    P[:, biases, d] = jp[:, biases, d]
    fine_filter.P = P


def prime_zero_rate(fine_filter, cfg, window, C_nb):
    """Prime the filter's zero-rate estimator with a still coarse window's gyro scatter."""
    if window is not None and cfg.zero_rate == 'auto' and not window.angular_motion:
        # The coarse window's gyro scatter is the first evidence of the body's stillness.
        dt_s = window.duration_s / max(window.t_ns.size - 1, 1)
        fine_filter.zero_rate_estimator.prime(zero_rate.window_increments_n(
            np.reshape(C_nb, (-1, 3, 3)), window.omega_ib_b[:, 1:], dt_s,
            cfg.filter_period_s))


def _C_from_rph(rph_rad, runs):
    rph = np.broadcast_to(np.asarray(rph_rad, dtype=float), (runs, 3))
    return frames.C_nb_from_rph(rph[:, 0], rph[:, 1], rph[:, 2])
