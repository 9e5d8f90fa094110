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
Shared simulation helpers for the core tests (test/core/test_*.py of the alignment core).

Import as ``from helpers import ...``: pytest puts test/core on sys.path (rootdir
conftest, no __init__.py), so this module is found next to the tests that use it.
"""

import math

import numpy as np
from scipy import stats
from scipy.spatial.transform import Rotation

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import earth, frames, units

PAPER_LATITUDE_RAD = math.radians(35.7)
"""Latitude of the paper's covariance analysis (the issue's table)."""
T0_NS = 1_000_000_000
"""Stamp of the first sample (a non-zero stamp: zero stamps are rejected)."""


def stamps_ns(n, rate_hz, t0_ns=T0_NS):
    """``n`` evenly spaced integer stamps [ns] at ``rate_hz`` starting at ``t0_ns``."""
    period_ns = int(round(1e9 / rate_hz))
    return t0_ns + period_ns * np.arange(n, dtype=np.int64)


def perfect_measurements(rot_nb, latitude_rad, height_m=0.0):
    """
    Error-free specific force and rate of an IMU at rest, FRD, shape ([runs,] 3).

    ``f_b = C_bn (-g_n)`` and ``omega_ib_b = C_bn omega_ie_n``.
    """
    rot_bn = rot_nb.inv()
    g_n = earth.gravity_n(latitude_rad, height_m)
    return rot_bn.apply(-g_n), rot_bn.apply(earth.omega_ie_n(latitude_rad))


def perfect_imu(rph_rad, latitude_rad, duration_s, rate_hz, accel_bias_b=None,
                gyro_bias_b=None, height_m=0.0):
    """
    Make a noise-free static record with constant biases.

    ``accel_bias_b``/``gyro_bias_b`` of shape (runs, 3) give a batched record of shape
    (runs, n, 3); without them the record has shape (n, 3).

    Returns ``t_ns, f_b, omega_ib_b``.
    """
    rot_nb = frames.rot_nb_from_rph(*rph_rad)
    f, w = perfect_measurements(rot_nb, latitude_rad, height_m)
    n = int(round(duration_s * rate_hz))
    t_ns = stamps_ns(n, rate_hz)
    if accel_bias_b is None and gyro_bias_b is None:
        return t_ns, np.tile(f, (n, 1)), np.tile(w, (n, 1))
    ba = np.zeros(3) if accel_bias_b is None else np.asarray(accel_bias_b, dtype=float)
    bg = np.zeros(3) if gyro_bias_b is None else np.asarray(gyro_bias_b, dtype=float)
    ba, bg = np.broadcast_arrays(np.atleast_2d(ba), np.atleast_2d(bg))
    runs = ba.shape[0]
    f_b = np.broadcast_to(f, (runs, n, 3)) + ba[:, None, :]
    w_b = np.broadcast_to(w, (runs, n, 3)) + bg[:, None, :]
    return t_ns, f_b, w_b


def paper_config(latitude_rad=PAPER_LATITUDE_RAD, **overrides):
    """
    Return the paper's defaults for a fine alignment from a given attitude.

    No motion gate, no zero-rate aid (the paper's filter: the figures pinned against it need
    it off).
    """
    kwargs = {'latitude_rad': latitude_rad, 'coarse_duration_s': 0.0,
              'initial_rph_rad': (0.0, 0.0, 0.0), 'zupt_gate_nis': 0.0, 'zero_rate': 'off'}
    kwargs.update(overrides)
    return AlignmentConfig(**kwargs)


def solutions_at(solutions, times_s):
    """Pick the solutions whose elapsed fine-alignment time is nearest each of ``times_s``."""
    elapsed = np.array([s.elapsed_s for s in solutions])
    out = []
    for t in times_s:
        k = int(np.argmin(np.abs(elapsed - t)))
        assert abs(elapsed[k] - t) < 1e-6, f'no solution at {t} s (closest {elapsed[k]} s)'
        out.append(solutions[k])
    return out


def rph_errors(solution, rot_nb_true):
    """Estimated minus true roll, pitch, heading [rad] (wrapped), shape (runs, 3)."""
    true = np.stack(frames.rph_from_rot_nb(rot_nb_true), axis=-1)
    return frames.wrap_to_pi(solution.rph - true)


def phi_errors(solution, rot_nb_true):
    """Attitude error phi about NED axes [rad] (``rot_true = exp(phi) rot_est``), (runs, 3)."""
    return (rot_nb_true * solution.rot_nb.inv()).as_rotvec()


def nees(errors, P):
    """``e^T P^-1 e`` over the leading axis: errors (runs, m), P (runs, m, m)."""
    return np.einsum('ri,rij,rj->r', errors, np.linalg.inv(P), errors)


def rms_ratio_band(runs, confidence=0.95):
    """Chi-square band of RMS(error / sigma) over ``runs`` independent consistent runs."""
    lo, hi = stats.chi2.ppf([(1 - confidence) / 2, (1 + confidence) / 2], runs)
    return math.sqrt(lo / runs), math.sqrt(hi / runs)


def mean_nees_band(runs, dof, confidence=0.95):
    """Chi-square band of the mean NEES (``dof`` each) over ``runs`` independent runs."""
    lo, hi = stats.chi2.ppf([(1 - confidence) / 2, (1 + confidence) / 2], runs * dof)
    return lo / runs, hi / runs


def initial_rot_with_errors(rot_nb_true, sd_rad, rng, runs):
    """
    Per-run initial attitudes whose errors phi are drawn from N(0, diag(sd^2)).

    ``rot_true = exp(phi) rot_est``, i.e. ``rot_est = exp(-phi) rot_true``; returns the
    estimates (a Rotation stack) and phi, shape (runs, 3).
    """
    phi = rng.standard_normal((runs, 3)) * np.asarray(sd_rad, dtype=float)
    return Rotation.from_rotvec(-phi) * rot_nb_true, phi


def run_aligner(config, t_ns, f_b, omega_ib_b, runs=None, initial_rot_nb=None, heading=None):
    """
    Feed a record to a new StaticAligner in one batch; returns (aligner, solutions).

    ``heading`` is an optional ``(heading_rad, sigma_rad, model)`` given before the data.
    """
    aligner = StaticAligner(config, runs=runs, initial_rot_nb=initial_rot_nb)
    if heading is not None:
        aligner.set_heading(*heading)
    return aligner, aligner.add_samples(t_ns, f_b, omega_ib_b)


MICRO_G = units.MICRO_G
DEG = units.DEG
DEG_PER_HOUR = units.DEG_PER_HOUR


def rest_motion_specific_force(rng, runs, intervals, per_interval, period_s, sd_mps, rot_bn):
    """
    Specific force of the rest motion the paper's ZUPT noise stands for (eq. 28, 34).

    The body's true velocity at each filter update (every ``per_interval`` samples after
    sample 0, ``period_s`` apart) is white, N(0, sd^2) per NED axis, and linear in between;
    sample ``j >= 1`` covers interval ``(j - 1) // per_interval``. Returns the extra FRD
    specific force, shape (runs, 1 + intervals * per_interval, 3).
    """
    v = rng.standard_normal((runs, intervals, 3)) * sd_mps
    a_n = np.diff(np.concatenate([np.zeros((runs, 1, 3)), v], axis=1), axis=1) / period_s
    a_b = rot_bn.apply(a_n.reshape(-1, 3)).reshape(a_n.shape)
    n = 1 + intervals * per_interval
    extra = np.zeros((runs, n, 3))
    extra[:, 1:] = a_b[:, (np.arange(1, n) - 1) // per_interval]
    return extra


def perfect_filter_run(config, steps, heading=None, rot=None,
                       record=lambda filt: filt.P[0].copy()):
    """
    Drive a FineAlignmentFilter with perfect increments; ``record(filter)`` after each step.

    Level and facing north unless ``rot`` (FRD -> NED) is given; ``heading`` is
    ``(heading_rad, sigma_rad[, model])`` for a heading reference. Returns the filter and the
    records as an array.
    """
    from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
    rot = Rotation.identity(1) if rot is None else rot
    filt = FineAlignmentFilter(config, rot)
    if heading is not None:
        filt.set_heading(*heading)
    f, w = perfect_measurements(rot, config.latitude_rad)
    T = config.filter_period_s
    history = []
    for _ in range(steps):
        filt.step(w * T, f * T, T)
        history.append(record(filt))
    return filt, np.array(history)
