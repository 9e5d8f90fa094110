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
Noise identification of an IMU at rest: Allan deviation and the IEEE-952-style fit.

Per axis, the overlapping Allan deviation (``allantools.oadev``) on log-spaced cluster times
is read the way IEEE Std 952 Annex C, allan_variance_ros, imu_utils and kalibr_allan read it:

- white noise ``N`` (ARW [rad/sqrt(s)], VRW [m/s/sqrt(s)]): the line of slope -1/2 through the
  longest run of points whose local slope is -1/2 (+-:data:`SLOPE_TOLERANCE`), read at
  tau = 1 s;
- bias instability ``B`` ([rad/s], [m/s^2]): the minimum of the flat region (local slope
  within +-:data:`FLAT_TOLERANCE`) divided by :data:`FLICKER_FLOOR` = sqrt(2 ln 2 / pi) = 0.664;
- rate random walk ``K`` ([rad/s/sqrt(s)], [m/s^2/sqrt(s)]): the line of slope +1/2 through the
  points whose local slope is +1/2, read at tau = 3 s.

A region the record does not show gives an upper bound instead (``*_resolved`` False): no
term can exceed the measured curve anywhere, so e.g. ``B <= min(adev exp(2 sigma_rel)) / 0.664``
(a 2-sigma bound: the curve's own scatter must not make the bound too tight).

The filter does not see the sensor's asymptotes but its data at two time scales: each IMU
interval (the strapdown increments) and each filter period (the ZUPT). Vibration, aliased
engine harmonics or quantization that look white there are what the filter must model, so the
equivalent white-noise densities ``adev(tau) sqrt(tau)`` at tau = IMU interval and tau =
filter period are returned too (they equal ``N`` for pure white noise).

1-sigma uncertainties: the relative 1-sigma of an Allan deviation estimated from ``n``
samples at cluster size ``m`` is about ``1 / sqrt(2 (n/m - 1))`` (Lawrence / Greenhall's
approximation from the number of independent clusters; conservative for the overlapping
estimator). Neighbouring points share data, so a fit over a region earns no averaging credit:
its relative sigma is that of its best-determined point, combined with the region's scatter
about the fitted line. The inputs are axis-agnostic (FRD or FLU alike).
"""

import dataclasses
import math

import numpy as np

FLICKER_FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
"""Allan deviation floor of flicker (bias instability) noise per unit B (0.664)."""
POINTS_PER_DECADE = 10
"""Log-spaced cluster times per decade."""
MIN_CLUSTERS = 4
"""The longest cluster time leaves at least this many clusters (n/m >= 4, about 41 %)."""
SLOPE_TOLERANCE = 0.15
"""A point is on a -1/2 or +1/2 line if its local log-log slope is within this much."""
FLAT_TOLERANCE = 0.25
"""A point is in the flat (bias instability) region if |local slope| is within this."""
SLOPE_HALF_WIDTH = 2
"""Local slope: weighted line fit over this many points either side (0.4 decade in all)."""
MIN_RUN = 5
"""Fewest points (half a decade) a -1/2 or +1/2 region must hold to be read as one."""
MIN_DURATION_S = 60.0
"""Shortest record identified [s]: 60 clusters at a 1 s filter period (about 9 % 1-sigma)."""
MIN_SAMPLES = 100
"""Fewest samples identified."""
MAX_GAP_FRACTION = 0.01
"""Largest share of the record's duration lost in gaps (intervals > 1.5 x the median)."""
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


@dataclasses.dataclass(frozen=True)
class ImuNoise:
    """Identified noise of an IMU: three accelerometer and three gyro axes (input order)."""

    accel: tuple
    """Three :class:`AxisNoise`, specific force axes [m/s^2 based units]."""
    gyro: tuple
    """Three :class:`AxisNoise`, angular rate axes [rad/s based units]."""
    rate_hz: float
    """Sample rate [Hz] (from the median interval)."""
    duration_s: float
    """Record length [s]."""
    samples: int
    """Number of samples."""
    filter_period_s: float
    """Filter period the densities were evaluated at [s]."""

    @property
    def gyro_arw(self) -> float:
        """Largest gyro white noise over the axes [rad/sqrt(s)] (the safe figure)."""
        return max(axis.white_noise for axis in self.gyro)

    @property
    def accel_vrw(self) -> float:
        """Largest accelerometer white noise over the axes [m/s/sqrt(s)]."""
        return max(axis.white_noise for axis in self.accel)

    def noise_class(self):
        """Return the :class:`~insalign_ros.core.noise_classes.NoiseClass` of the gyro ARW."""
        from insalign_ros.core import noise_classes
        return noise_classes.classify(self.gyro_arw, self.accel_vrw)


def relative_sigma(samples: int, m) -> np.ndarray:
    """Relative 1-sigma of an Allan deviation from ``samples`` at cluster sizes ``m``."""
    clusters = samples / np.asarray(m, dtype=float)
    return 1.0 / np.sqrt(2.0 * np.maximum(clusters - 1.0, 1.0))


def cluster_sizes(samples: int, rate_hz: float, filter_period_s: float = 1.0) -> np.ndarray:
    """Log-spaced cluster sizes 1 .. samples / MIN_CLUSTERS, plus the filter period's."""
    m_max = max(1, samples // MIN_CLUSTERS)
    count = max(2, int(math.log10(max(m_max, 1)) * POINTS_PER_DECADE) + 1)
    m = np.unique(np.round(np.logspace(0.0, math.log10(m_max), count)).astype(np.int64))
    m_filter = int(round(filter_period_s * rate_hz))
    if 1 <= m_filter <= m_max:
        m = np.union1d(m, [m_filter])
    return m


def allan_deviation(y, rate_hz: float, m) -> tuple:
    """
    Overlapping Allan deviation of a uniformly sampled rate signal.

    Parameters
    ----------
    y : array_like, shape (n,)
        Rate samples (angular rate [rad/s] or specific force [m/s^2]).
    rate_hz : float
        Sample rate [Hz].
    m : array_like of int
        Cluster sizes (cluster time m / rate_hz).

    Returns
    -------
    tau_s, adev : numpy.ndarray
        Cluster times [s] and Allan deviation [unit of y] (allantools drops sizes that leave
        no cluster).

    """
    # Imported here: allantools pulls in scipy.interpolate and more (0.3-0.5 s measured on
    # the 2-core dev box), which importing the core for alignment alone should not pay.
    import allantools
    y = np.asarray(y, dtype=float)
    # The mean does not change the Allan deviation; removing it keeps the cumulative sum
    # (phase) small, so 1e7-sample records lose no precision to gravity or Earth rate.
    tau_s, adev, _, _ = allantools.oadev(y - y.mean(), rate=rate_hz, data_type='freq',
                                         taus=np.asarray(m, dtype=float) / rate_hz)
    return np.asarray(tau_s, dtype=float), np.asarray(adev, dtype=float)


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


def sample_rate(t_s) -> tuple:
    """
    Sample rate [Hz] from the median interval and the duration [s]; ValueError if unusable.

    Allan deviation needs uniform sampling: times must increase, and gaps (intervals beyond
    1.5 median intervals) may lose at most :data:`MAX_GAP_FRACTION` of the record.
    """
    t_s = np.asarray(t_s, dtype=float)
    if t_s.ndim != 1 or t_s.size < MIN_SAMPLES:
        raise ValueError(f'noise identification needs at least {MIN_SAMPLES} samples, got '
                         f'{t_s.size}')
    dt = np.diff(t_s)
    if not np.all(np.isfinite(t_s)) or np.any(dt <= 0.0):
        raise ValueError('sample times must be finite and strictly increasing')
    dt_median = float(np.median(dt))
    duration_s = float(t_s[-1] - t_s[0]) + dt_median
    gaps = dt[dt > 1.5 * dt_median]
    lost_s = float(np.sum(gaps - dt_median))
    if lost_s > MAX_GAP_FRACTION * duration_s:
        raise ValueError(f'{gaps.size} gaps lose {lost_s:.3g} s of {duration_s:.3g} s '
                         f'(> {MAX_GAP_FRACTION:.0%}): Allan deviation needs uniform sampling')
    if duration_s < MIN_DURATION_S:
        raise ValueError(f'the record lasts {duration_s:.1f} s; noise identification needs '
                         f'at least {MIN_DURATION_S:g} s at rest (1 h or more to see the '
                         'bias instability)')
    return 1.0 / dt_median, duration_s


def identify_noise(t_s, f_b, omega_b, filter_period_s: float = 1.0, progress=None) \
        -> ImuNoise:
    """
    Identify the noise of an IMU at rest, per axis.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times [s], uniformly spaced.
    f_b : array_like, shape (n, 3)
        Specific force [m/s^2], body axes (FRD or FLU: the figures are per axis).
    omega_b : array_like, shape (n, 3)
        Angular rate [rad/s], the same body axes.
    filter_period_s : float
        Filter period whose time scale is evaluated [s] (the filter's 1 s by default).
    progress : callable, optional
        Called with 1 after each of the six channels (e.g. ``tqdm.update``).

    Returns
    -------
    ImuNoise
        Per-axis :class:`AxisNoise` of the accelerometers and gyros.

    Raises
    ------
    ValueError
        On a record too short, not uniformly sampled, of the wrong shape or non-finite.

    """
    rate_hz, duration_s = sample_rate(t_s)
    f_b, omega_b = np.asarray(f_b, dtype=float), np.asarray(omega_b, dtype=float)
    n = len(t_s)
    for name, value in (('f_b', f_b), ('omega_b', omega_b)):
        if value.shape != (n, 3):
            raise ValueError(f'`{name}` must have shape ({n}, 3), got {value.shape}')
        if not np.all(np.isfinite(value)):
            raise ValueError(f'`{name}` holds non-finite values')
    longest_s = duration_s / MIN_CLUSTERS
    if not (math.isfinite(filter_period_s) and 0.0 < filter_period_s <= longest_s):
        raise ValueError(f'`filter_period_s` must be positive seconds, at most 1/{MIN_CLUSTERS} '
                         f'of the record ({duration_s:.1f} s), got {filter_period_s}')
    m = cluster_sizes(n, rate_hz, filter_period_s)
    axes = []
    for name, signal in (('f_b', f_b), ('omega_b', omega_b)):
        for axis in range(3):
            tau_s, adev = allan_deviation(signal[:, axis], rate_hz, m)
            try:
                axes.append(fit_axis(tau_s, adev, n, rate_hz, filter_period_s))
            except ValueError as err:
                raise ValueError(f'`{name}` axis {axis}: {err}') from None
            if progress is not None:
                progress(1)
    return ImuNoise(accel=tuple(axes[:3]), gyro=tuple(axes[3:]), rate_hz=rate_hz,
                    duration_s=duration_s, samples=n, filter_period_s=filter_period_s)
