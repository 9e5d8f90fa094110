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
The IEEE-952-style reading of one axis's Allan deviation (see :mod:`.allan`).

- white noise ``N``: the line of slope -1/2 through the longest run (at least :data:`MIN_RUN`
  points) whose local slope is -1/2 +- :data:`SLOPE_TOLERANCE`, read at tau = 1 s;
- bias instability ``B``: the floor, i.e. the first local minimum of the smoothed curve past
  the white region, divided by :data:`FLICKER_FLOOR` (0.664). It counts as seen when the curve
  beyond it rises 2 sigma above the white-noise line, or when the curve stays flat (local
  slope within +- :data:`FLAT_TOLERANCE`) for a decade (flicker noise);
- rate random walk ``K``: the line of slope +1/2 through the points past the floor whose local
  slope is +1/2 (at least :data:`MIN_RUN`, rising 2 sigma above the white line), read at 3 s.

A term the record does not show is a 2-sigma upper bound instead (``*_resolved`` False): no
term can exceed the measured curve anywhere, so e.g. ``B <= min(adev exp(2 sigma_rel)) / 0.664``
(the curve's own scatter must not make the bound too tight). Local slopes are weighted line
fits in log-log over +- :data:`SLOPE_HALF_WIDTH` points.
"""

import dataclasses
import math

import numpy as np

FLICKER_FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
"""Allan deviation floor of flicker (bias instability) noise per unit B (0.664)."""
SLOPE_TOLERANCE = 0.15
"""A point is on a -1/2 or +1/2 line if its local log-log slope is within this much."""
FLAT_TOLERANCE = 0.25
"""A point is in the flat (bias instability) region if |local slope| is within this."""
SLOPE_HALF_WIDTH = 2
"""Local slope: weighted line fit over this many points either side (0.4 decade in all)."""
MIN_RUN = 5
"""Fewest points (half a decade) a -1/2 or +1/2 region must hold to be read as one."""
WHITE_READ_TAU_S = 1.0
"""The white-noise line is read at this cluster time [s]."""
RRW_READ_TAU_S = 3.0
"""The rate-random-walk line is read at this cluster time [s]."""


@dataclasses.dataclass(frozen=True)
class AxisNoise:
    """
    Identified noise of one sensor axis; units for gyro [rad, s], accel [m, s].

    ``white_noise``: gyro ARW [rad/sqrt(s)], accel VRW [m/s/sqrt(s)]. ``bias_instability``:
    [rad/s] or [m/s^2]. ``rate_random_walk``: [rad/s/sqrt(s)] or [m/s^2/sqrt(s)]. The
    densities at the time scales are in the unit of ``white_noise``. Every ``*_sigma`` is the
    1-sigma fit uncertainty in the figure's unit.
    """

    white_noise: float
    white_noise_sigma: float
    white_noise_resolved: bool
    bias_instability: float
    bias_instability_sigma: float
    bias_instability_resolved: bool
    bias_instability_tau_s: float
    """Cluster time of the flat-region minimum (or of the bound) [s]."""
    rate_random_walk: float
    rate_random_walk_sigma: float
    rate_random_walk_resolved: bool
    density_at_sample: float
    """Equivalent white-noise density at the IMU interval, adev(dt) sqrt(dt)."""
    density_at_sample_sigma: float
    density_at_filter_period: float
    """Equivalent white-noise density at the filter period, adev(T) sqrt(T)."""
    density_at_filter_period_sigma: float
    tau_s: np.ndarray = dataclasses.field(repr=False)
    """Cluster times [s], shape (k,)."""
    adev: np.ndarray = dataclasses.field(repr=False)
    """Overlapping Allan deviation at ``tau_s`` [rad/s] or [m/s^2], shape (k,)."""
    adev_sigma: np.ndarray = dataclasses.field(repr=False)
    """1-sigma of ``adev`` (same unit), shape (k,)."""
    slope: np.ndarray = dataclasses.field(repr=False)
    """Local log-log slope of ``adev`` at ``tau_s``, shape (k,)."""

    def figures(self) -> dict:
        """Return the scalar results, without the curves, as a plain dict (e.g. for JSON)."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)
                if field.name not in ('tau_s', 'adev', 'adev_sigma', 'slope')}


def relative_sigma(samples: int, m) -> np.ndarray:
    """Relative 1-sigma of an Allan deviation from ``samples`` at cluster sizes ``m``."""
    clusters = samples / np.asarray(m, dtype=float)
    return 1.0 / np.sqrt(2.0 * np.maximum(clusters - 1.0, 1.0))


def local_slopes(tau_s, adev, rel_sigma) -> tuple:
    """Local log-log slope and smoothed log adev: weighted line fits over nearby points."""
    x, z, w = np.log10(tau_s), np.log(adev), 1.0 / np.square(rel_sigma)
    slope, smooth = np.zeros_like(x), np.zeros_like(x)
    for i in range(x.size):
        lo, hi = max(0, i - SLOPE_HALF_WIDTH), min(x.size, i + SLOPE_HALF_WIDTH + 1)
        if hi - lo < 2:
            smooth[i] = z[i]
            continue
        xs, zs, ws = x[lo:hi] - x[i], z[lo:hi], w[lo:hi]
        a = np.array([[ws.sum(), (ws * xs).sum()], [(ws * xs).sum(), (ws * xs * xs).sum()]])
        b = np.array([(ws * zs).sum(), (ws * xs * zs).sum()])
        intercept, gradient = np.linalg.solve(a, b)
        smooth[i], slope[i] = intercept, gradient / math.log(10.0)
    return slope, smooth


def _line_fit(log_values, rel_sigma):
    """Weighted mean of log values and its relative 1-sigma (no averaging credit)."""
    w = 1.0 / np.square(rel_sigma)
    mean = float(np.sum(w * log_values) / np.sum(w))
    scatter = float(np.sqrt(np.sum(w * np.square(log_values - mean)) / np.sum(w)))
    return math.exp(mean), math.hypot(float(rel_sigma.min()), scatter)


def _bound(log_values, rel):
    """2-sigma upper bound of a term from the point that bounds it most tightly."""
    j = int(np.argmin(log_values + 2.0 * rel))
    return math.exp(log_values[j] + 2.0 * rel[j]), float(rel[j])


def _longest_run(mask) -> np.ndarray:
    """Return the indices of the longest run of True values of mask (empty if none)."""
    best, start = np.empty(0, dtype=int), None
    for i, value in enumerate(np.append(np.asarray(mask, dtype=bool), False)):
        if value and start is None:
            start = i
        elif not value and start is not None:
            if i - start > best.size:
                best = np.arange(start, i)
            start = None
    return best


def _plateau(tau_s, slope) -> np.ndarray:
    """Return the longest run of flat points if it spans a decade of tau, else none."""
    run = _longest_run(np.abs(slope) <= FLAT_TOLERANCE)
    return run if run.size and tau_s[run[-1]] >= 10.0 * tau_s[run[0]] else run[:0]


def _first_minimum(slope, smooth, start) -> int:
    """
    Return the index of the first local minimum of the smoothed curve from ``start`` on.

    The search starts in the white-noise region, so that the ripple a sinusoid leaves at the
    shortest cluster times is not taken for a floor. The last index if the curve never turns
    up, ``start`` if it never falls.
    """
    if slope[start] >= 0.0:  # the curve rises from the start (a random walk, no white noise)
        return start
    turns = np.flatnonzero((slope[start:-1] < 0.0) & (slope[start + 1:] >= 0.0)) + start + 1
    if not turns.size:
        return slope.size - 1
    i = int(turns[0])
    return i - 1 if smooth[i - 1] < smooth[i] else i


def fit_axis(tau_s, adev, samples: int, rate_hz: float, filter_period_s: float = 1.0) \
        -> AxisNoise:
    """IEEE-952-style reading of one axis's Allan deviation (see the module notes)."""
    tau_s, adev = np.asarray(tau_s, dtype=float), np.asarray(adev, dtype=float)
    positive = adev > 0.0
    if not np.any(positive):
        raise ValueError('the signal is constant: its Allan deviation is zero at every tau')
    tau_s, adev = tau_s[positive], adev[positive]
    m = np.round(tau_s * rate_hz)
    rel = relative_sigma(samples, m)
    slope, smooth_log = local_slopes(tau_s, adev, rel)
    smooth = np.exp(smooth_log)
    index = np.arange(tau_s.size)
    # The white region is the longest run of -1/2 slopes: a sinusoid's ripple at short
    # cluster times or a Gauss-Markov tail far beyond its correlation time gives short ones.
    white = _longest_run(np.abs(slope + 0.5) <= SLOPE_TOLERANCE)
    if white.size < MIN_RUN:
        white = white[:0]
    i_floor = _first_minimum(slope, smooth, int(white[0]) if white.size else 0)
    white_values = np.log(adev * np.sqrt(tau_s / WHITE_READ_TAU_S))
    if white.size:
        n_white, n_rel = _line_fit(white_values[white], rel[white])
    else:  # no -1/2 region: the largest white noise the curve allows (2 sigma)
        n_white, n_rel = _bound(white_values, rel)

    # A floor is seen when the curve turns up and, beyond it, rises clearly (2 sigma) above
    # the white-noise line, or when it stays flat for a decade (neither white noise nor a
    # random walk is flat); otherwise the lowest point bounds any bias instability.
    white_line = n_white * np.sqrt(WHITE_READ_TAU_S / tau_s)
    beyond = index > i_floor
    plateau = _plateau(tau_s, slope)
    floor_resolved = bool(
        i_floor < tau_s.size - 1 and abs(slope[i_floor]) <= FLAT_TOLERANCE
        and np.any(adev[beyond] > white_line[beyond] * np.exp(2.0 * rel[beyond])))
    if not floor_resolved and plateau.size:
        floor_resolved, i_floor = True, int(plateau[np.argmin(smooth[plateau])])
    if floor_resolved:
        j_floor = i_floor
        b_value = float(smooth[j_floor] / FLICKER_FLOOR)
    else:  # the largest flicker floor the curve allows (2 sigma)
        j_floor = int(np.argmin(smooth * np.exp(2.0 * rel)))
        b_value = float(smooth[j_floor] * math.exp(2.0 * rel[j_floor]) / FLICKER_FLOOR)

    # A +1/2 region past the floor counts when it, too, rises clearly above the white line.
    rrw = np.flatnonzero((np.abs(slope - 0.5) <= SLOPE_TOLERANCE) & (index >= i_floor))
    if rrw.size < MIN_RUN:
        rrw = rrw[:0]
    rrw_resolved = bool(rrw.size and np.any(
        adev[rrw] > white_line[rrw] * np.exp(2.0 * rel[rrw])))
    rrw_values = np.log(adev * np.sqrt(RRW_READ_TAU_S / tau_s))
    if rrw_resolved:
        k_value, k_rel = _line_fit(rrw_values[rrw], rel[rrw])
    else:  # no +1/2 region: the largest rate random walk the curve allows (2 sigma)
        k_value, k_rel = _bound(rrw_values, rel)

    d_sample = adev[0] * math.sqrt(tau_s[0])
    m_filter = round(filter_period_s * rate_hz)
    at_filter = np.flatnonzero(m == m_filter)
    if at_filter.size:
        k = int(at_filter[0])
        d_filter, d_filter_rel = adev[k] * math.sqrt(tau_s[k]), float(rel[k])
    else:  # the record holds fewer than MIN_CLUSTERS filter periods
        d_filter, d_filter_rel = math.nan, math.nan
    return AxisNoise(
        white_noise=n_white, white_noise_sigma=n_white * n_rel,
        white_noise_resolved=bool(white.size),
        bias_instability=b_value, bias_instability_sigma=b_value * float(rel[j_floor]),
        bias_instability_resolved=floor_resolved,
        bias_instability_tau_s=float(tau_s[j_floor]),
        rate_random_walk=k_value, rate_random_walk_sigma=k_value * k_rel,
        rate_random_walk_resolved=rrw_resolved,
        density_at_sample=float(d_sample), density_at_sample_sigma=float(d_sample * rel[0]),
        density_at_filter_period=float(d_filter),
        density_at_filter_period_sigma=float(d_filter * d_filter_rel),
        tau_s=tau_s, adev=adev, adev_sigma=adev * rel, slope=slope)
