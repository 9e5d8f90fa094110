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
Stationarity detection on the raw IMU: a window-level GLRT after Skog et al. (2010).

Skog, Handel, Nilsson and Rantakokko, "Zero-velocity detection - an algorithm evaluation",
IEEE TBME 57(11), 2010: the SHOE detector tests, per window, the likelihood ratio of "at rest"
(specific force = gravity in a fixed direction, rate = 0) against "moving", with white sensor
noise; its statistic is chi-square under rest, so a threshold follows from a false-alarm rate.

Three things differ here, because the aligner's "rest" is wider than a foot's stance phase:

- **Rest is the filter's rest**: the ZUPT says the velocity is zero to ``zupt_sigma_mps``
  (the paper's rest motion), so velocities of that size at the window ends are budgeted in
  every test; what the detector calls moving is what the ZUPT cannot absorb.
- **The window is the test unit, and its noise is the noise of a window mean.** Engine
  vibration (tens of Hz) averages out over the window (the filter interval, 1 s), while a
  per-sample test flags every vibrating vehicle. The noise of the mean specific force over
  ``T`` is ``accel_vrw / sqrt(T)`` per axis, of the mean rate ``gyro_arw / sqrt(T)``: the
  thresholds come from the configured noise figures and the false-alarm rate only.
- **Rotation is compensated, not tested against zero.** Sway turns gravity in the body
  frame; the gyro measures that turn. The previous window's mean specific force is rotated
  into this window's frame with the measured rotation before the two are compared (chi-square,
  3 dof), and the magnitude ``|f|`` (rotation invariant) is compared with its rest value
  (chi-square, 1 dof): both see translation, not rotation. Earth rate and the gyro bias, left
  in the rotation, are budgeted as variance (``g T |omega_ie|``, ``g T gyro_bias_sd``).
- **A rotation counts as motion above ``rest_max_rate_radps``** (sub-window mean rate, 0.1 s,
  so vibration still averages out). That floor is physical, not statistical: wave and wind
  sway of a parked vehicle turns slower; a knock, a turn or a drive turns faster and moves a
  lever arm. The rate noise is added to it at the same false-alarm rate.

A fourth test looks inside the window: the velocity, off its straight line from the window's
start to its end, must stay within the accelerometer noise and the ZUPT's own sigma (a knock
shorter than the window leaves no trace in the window means).

The false-alarm rate ``alpha`` is per window and per run, split equally (Bonferroni) between
the four tests. A constant velocity with no rotation is invisible to any IMU; the ZUPT
innovation gate is the second opinion for that (and for a constant acceleration too small for
the magnitude test).
"""

import dataclasses

import numpy as np

from insalign_ros.core.nav import dcm, earth, quantiles, strapdown

SUB_WINDOWS = 10
"""Sub-windows per window for the rotation test (0.1 s at a 1 s filter period)."""
_MEMORY_S = 100.0
"""Rest time after which the rest magnitude is a running average (follows slow bias drift)."""


@dataclasses.dataclass
class WindowDecision:
    """The detector's verdict on one window, arrays over runs."""

    at_rest: np.ndarray
    """True where all three tests pass, bool (runs,)."""
    change: np.ndarray
    """Chi-square (3 dof) of the mean specific force against the previous window's."""
    magnitude: np.ndarray
    """Chi-square (1 dof) of ``|f|`` against its rest value."""
    rate_radps: np.ndarray
    """Largest sub-window mean rate [rad/s]."""
    velocity: np.ndarray
    """Largest chi-square (3 dof) of the within-window velocity excursion."""


class StationarityDetector:
    """
    Window-by-window rest / moving decisions for ``runs`` IMUs.

    Parameters
    ----------
    accel_vrw, gyro_arw : float
        White-noise densities [m/s/sqrt(s)], [rad/sqrt(s)] (the aligner's configured ones).
    accel_bias_sd, gyro_bias_sd : float
        Prior bias sigmas [m/s^2], [rad/s]: the rest magnitude is uncertain by the first
        until rest windows have measured it; the second is budgeted in the rotation.
    latitude_rad, height_m : float
        Site, for normal gravity and Earth rate.
    false_alarm : float
        Probability that a window at rest is called moving, per run.
    rest_max_rate_radps : float
        Rotation rate below which the IMU counts as at rest [rad/s].
    runs : int
        Number of IMUs.

    """

    def __init__(self, accel_vrw, gyro_arw, accel_bias_sd, gyro_bias_sd, latitude_rad,
                 height_m=0.0, false_alarm=1e-4, rest_max_rate_radps=0.03,
                 zupt_sigma_mps=0.01, runs=1):
        if not 0.0 < false_alarm < 1.0:
            raise ValueError(f'`false_alarm` must be in (0, 1), got {false_alarm}')
        self.runs = int(runs)
        self.false_alarm = float(false_alarm)
        self._vrw2 = float(accel_vrw) ** 2
        self._arw2 = float(gyro_arw) ** 2
        self._g = earth.normal_gravity(latitude_rad, height_m)
        # Rotation left in the comparison: Earth rate and the gyro bias (per axis, conservative).
        self._rate_budget2 = earth.OMEGA_IE ** 2 + 3.0 * float(gyro_bias_sd) ** 2
        self._accel_bias2 = float(accel_bias_sd) ** 2
        alpha = self.false_alarm / 4.0
        self.change_threshold = float(quantiles.chi2_isf(alpha, 3))
        self.magnitude_threshold = float(quantiles.chi2_isf(alpha, 1))
        self.velocity_threshold = float(quantiles.chi2_isf(alpha / (SUB_WINDOWS - 1), 3))
        self._rate_z = float(np.sqrt(quantiles.chi2_isf(alpha / SUB_WINDOWS, 3)))
        self._zupt2 = float(zupt_sigma_mps) ** 2
        self.rest_max_rate_radps = float(rest_max_rate_radps)
        self._rate_floor = (self.rest_max_rate_radps + earth.OMEGA_IE
                            + 3.0 * np.sqrt(3.0) * float(gyro_bias_sd))
        self.reset()

    def reset(self):
        """Forget the previous window and the learnt rest magnitude."""
        self._prev = None  # (mean f in the frame at the previous window's end, T)
        self._g_ref = np.full(self.runs, self._g)
        self._g_ref_var = np.full(self.runs, self._accel_bias2)
        self._rest_time_s = np.zeros(self.runs)

    def expect_magnitude(self, norm, variance):
        """
        Start the rest magnitude |f| from a known value [m/s^2] (runs,) and its variance.

        A coarse window at rest has measured it: an uncalibrated accelerometer is off g by
        percents, and the first window must not be called moving for that.
        """
        self._g_ref = np.broadcast_to(np.asarray(norm, dtype=float), (self.runs,)).copy()
        self._g_ref_var = np.broadcast_to(np.asarray(variance, dtype=float),
                                          (self.runs,)).copy()

    def snapshot(self) -> dict:
        """
        Return the detector's state; :meth:`restore` goes back to it.

        Its arrays are never changed in place, so a shallow copy is the state.
        """
        return dict(self.__dict__)

    def restore(self, snapshot: dict) -> None:
        """Go back to a state taken by :meth:`snapshot`."""
        self.__dict__.update(snapshot)

    def window(self, f_b, omega_ib_b, dt_s, increments=None) -> WindowDecision:
        """
        Decide on one window of samples.

        Parameters
        ----------
        f_b, omega_ib_b : ndarray, shape (runs, n, 3)
            Specific force [m/s^2] and rate [rad/s], FRD.
        dt_s : ndarray, shape (n,)
            Time each sample covers [s].
        increments : tuple, optional
            ``(dv_b, C_bb)`` of the window, if the caller has them already: the coning/sculling
            velocity increment [m/s], (runs, 3), in the frame at the window start, and the
            DCM of the window's body rotation, (runs, 3, 3).

        """
        if increments is not None:
            increments = (increments[0][:, None], increments[1][:, None])
        decision = self.windows(f_b[:, None], omega_ib_b[:, None],
                                np.asarray(dt_s, dtype=float)[None], increments)
        return WindowDecision(*(getattr(decision, f.name)[:, 0]
                                for f in dataclasses.fields(WindowDecision)))

    def windows(self, f_b, omega_ib_b, dt_s, increments=None) -> WindowDecision:
        """
        Decide on ``k`` consecutive windows of ``n`` samples each, in order.

        The same decisions as :meth:`window` on each in turn; the sample-level work is done
        for all windows at once (a bag's worth of windows in one call).

        Parameters
        ----------
        f_b, omega_ib_b : ndarray, shape (runs, k, n, 3)
            Specific force [m/s^2] and rate [rad/s], FRD.
        dt_s : ndarray, shape (k, n)
            Time each sample covers [s].
        increments : tuple, optional
            ``(dv_b, C_bb)``, (runs, k, 3) and (runs, k, 3, 3), as for :meth:`window`.

        Returns
        -------
        WindowDecision
            Every field of shape (runs, k).

        """
        dt = np.asarray(dt_s, dtype=float)
        T = dt.sum(axis=-1)  # (k,)
        if increments is None:
            shape = f_b.shape
            starts = np.arange(0, shape[1] * shape[2], shape[2])
            rotvec, dv, _ = strapdown.segment_increments(
                omega_ib_b.reshape(shape[0], -1, 3), f_b.reshape(shape[0], -1, 3),
                dt.reshape(-1), starts)
            dv_b = dv
            C_bb = dcm.from_rotvec(rotvec.reshape(-1, 3)).reshape(
                rotvec.shape + (3,))
        else:
            dv_b, C_bb = increments
        f_mean = dv_b / T[:, None]  # in the frame at each window's start
        f_end = np.einsum('rkji,rkj->rki', C_bb, f_mean)  # C_bb^T f: at each window's end
        norm = np.linalg.norm(f_mean, axis=-1)
        rate = self._largest_sub_window_rate(omega_ib_b, dt)
        velocity = self._velocity_excursion(f_b, omega_ib_b, dt)
        quiet = (rate <= self._rate_limit(dt)) & (velocity <= self.velocity_threshold)

        runs, k = norm.shape
        rest_var = self._vrw2 / T + 2.0 * self._zupt2 / T ** 2
        if runs == 1:
            change, magnitude, at_rest = self._sequence_one(f_mean, f_end, norm, quiet, T,
                                                            rest_var)
            return WindowDecision(at_rest=at_rest, change=change, magnitude=magnitude,
                                  rate_radps=rate, velocity=velocity)
        change = np.zeros((runs, k))
        magnitude = np.zeros((runs, k))
        at_rest = np.zeros((runs, k), dtype=bool)
        for j in range(k):  # the window-to-window part: each window depends on the last
            if self._prev is not None:
                f_prev, T_prev = self._prev
                # f_prev is in the frame at the previous window's end = this window's start.
                # Noise of both means, the rotation left in the comparison, and the rest
                # motion the ZUPT allows: independent velocities of sigma_zupt at the window
                # ends give a second difference of variance
                # (1/T^2 + (1/T + 1/T_prev)^2 + 1/T_prev^2) s^2.
                var = self._change_variance(T[j], T_prev)
                change[:, j] = np.sum((f_mean[:, j] - f_prev) ** 2, axis=-1) / var
            magnitude[:, j] = (norm[:, j] - self._g_ref) ** 2 / (rest_var[j] + self._g_ref_var)
            at_rest[:, j] = (quiet[:, j] & (change[:, j] <= self.change_threshold)
                             & (magnitude[:, j] <= self.magnitude_threshold))
            self._prev = (f_end[:, j], float(T[j]))
            self._learn(norm[:, j], float(T[j]), at_rest[:, j])
        return WindowDecision(at_rest=at_rest, change=change, magnitude=magnitude,
                              rate_radps=rate, velocity=velocity)

    def _change_variance(self, Tj, T_prev):
        """Variance [m^2/s^4] of a window's mean force change against the previous window."""
        zupt = self._zupt2 * (1.0 / Tj ** 2 + (1.0 / Tj + 1.0 / T_prev) ** 2
                              + 1.0 / T_prev ** 2)
        return (self._vrw2 * (1.0 / Tj + 1.0 / T_prev) + zupt
                + self._g ** 2 * (self._rate_budget2 * T_prev ** 2 + self._arw2 * T_prev))

    def _sequence_one(self, f_mean, f_end, norm, quiet, T, rest_var):
        """
        Run the window-to-window loop of :meth:`windows` for one run, on floats.

        The same operations in the same order as the batched loop and :meth:`_learn`; the state
        arrays are replaced at the end, never changed in place (see :meth:`snapshot`).
        """
        k = T.shape[0]
        f_means, norms, quiets = f_mean[0].tolist(), norm[0].tolist(), quiet[0].tolist()
        f_ends = f_end[0].tolist()
        # Iterating gives the same np.float64 scalars as T[j], rest_var[j] (their arithmetic
        # below stays numpy's), without an index call per window.
        Ts, rest_vars = list(T), list(rest_var)
        change, magnitude, at_rest = [0.0] * k, [0.0] * k, [False] * k
        g_ref, g_ref_var = float(self._g_ref[0]), float(self._g_ref_var[0])
        rest_time = float(self._rest_time_s[0])
        f_prev = None if self._prev is None else self._prev[0][0].tolist()
        T_prev = None if self._prev is None else self._prev[1]
        for j in range(k):
            if f_prev is not None:
                var = self._change_variance(Ts[j], T_prev)
                d = [a - b for a, b in zip(f_means[j], f_prev)]
                change[j] = float((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / var)
            e = norms[j] - g_ref
            magnitude[j] = float(e * e / (rest_vars[j] + g_ref_var))
            at_rest[j] = bool(quiets[j] and change[j] <= self.change_threshold
                              and magnitude[j] <= self.magnitude_threshold)
            f_prev, T_prev = f_ends[j], float(Ts[j])
            if at_rest[j]:  # _learn
                total = min(rest_time + T_prev, _MEMORY_S)
                g_ref = norms[j] if rest_time == 0.0 else (
                    g_ref + T_prev / total * (norms[j] - g_ref))
                g_ref_var = self._vrw2 / total
                rest_time = rest_time + T_prev
        if k:
            self._prev = (f_end[:, k - 1], float(T[k - 1]))
            self._g_ref, self._g_ref_var = np.array([g_ref]), np.array([g_ref_var])
            self._rest_time_s = np.array([rest_time])
        return np.array([change]), np.array([magnitude]), np.array([at_rest])

    def _velocity_excursion(self, f_b, omega_ib_b, dt):
        """
        Chi-square of the velocity within each window, off its straight line.

        The specific force is turned into the window-start frame with the gyro, integrated,
        and the line from the start to the end velocity removed (a constant acceleration is
        the other tests' job); at rest what remains is a Brownian bridge of the accelerometer
        noise (variance ``vrw^2 t (T - t) / T``) plus the velocity jitter the ZUPT itself
        allows (its sigma): the test asks whether the ZUPT's assumption held inside the
        window, not only at its end, which catches a knock shorter than the window.
        Shapes: samples (runs, k, n, 3), ``dt`` (k, n); returns (runs, k).
        """
        n = dt.shape[-1]
        if n < 2:
            return np.zeros(f_b.shape[:-2])
        # Component by component on contiguous (runs, k, n) arrays, as strapdown's sums: the
        # same operations as on (runs, k, n, 3), without its stride-3 access.
        step = [np.ascontiguousarray(omega_ib_b[..., i]) * dt for i in range(3)]
        theta = [np.cumsum(c, axis=-1) - c for c in step]
        v = [np.cumsum(c * dt, axis=-1) for c in _rotate(theta, f_b)]
        t = np.cumsum(dt, axis=-1)
        T = t[..., -1:]
        edges = np.linspace(0, n, min(SUB_WINDOWS, n) + 1).astype(int)[1:-1] - 1
        # Sorted already: drop repeats without np.unique (it imports numpy.ma, 11 ms).
        edges = edges[np.concatenate([[True], np.diff(edges) > 0])] if edges.size else edges
        t_e = t[..., edges]  # (k, E)
        ratio = t_e / T
        excursion = np.stack([c[..., edges] - ratio * c[..., -1:] for c in v], axis=-1)
        var = self._vrw2 * t_e * (T - t_e) / T + self._zupt2
        return np.max(np.sum(excursion ** 2, axis=-1) / var, axis=-1)

    def _largest_sub_window_rate(self, omega_ib_b, dt):
        """Return the largest sub-window mean rate [rad/s], (runs, k); notes the shortest."""
        n = dt.shape[-1]
        weighted_samples = omega_ib_b * dt[..., None]
        if n % SUB_WINDOWS == 0:  # the usual case: equal sub-windows, one reshape
            shape = omega_ib_b.shape[:-2] + (SUB_WINDOWS, n // SUB_WINDOWS, 3)
            weighted = weighted_samples.reshape(shape).sum(axis=-2)
            durations = dt.reshape(dt.shape[:-1] + (SUB_WINDOWS, -1)).sum(axis=-1)
        else:
            edges = np.linspace(0, n, min(SUB_WINDOWS, n) + 1).astype(int)
            starts = edges[:-1][np.diff(edges) > 0]
            weighted = np.add.reduceat(weighted_samples, starts, axis=-2)
            durations = np.add.reduceat(dt, starts, axis=-1)
        self._sub_min_s = durations.min(axis=-1)  # (k,)
        return np.max(np.linalg.norm(weighted / durations[..., None], axis=-1), axis=-1)

    def _rate_limit(self, dt):
        return self._rate_floor + self._rate_z * np.sqrt(self._arw2 / self._sub_min_s)

    def _learn(self, norm, T, at_rest):
        """Rest windows refine the rest magnitude |f| (gravity plus the bias along it)."""
        if not np.any(at_rest):
            return
        total = np.minimum(self._rest_time_s + T, _MEMORY_S)
        weight = np.where(at_rest, T / total, 0.0)
        first = at_rest & (self._rest_time_s == 0.0)
        self._g_ref = np.where(first, norm, self._g_ref + weight * (norm - self._g_ref))
        self._g_ref_var = np.where(at_rest, self._vrw2 / total, self._g_ref_var)
        self._rest_time_s = np.where(at_rest, self._rest_time_s + T, self._rest_time_s)


def _rotate(rotvec, v):
    """
    Rotate ``v`` by the rotation vectors ``rotvec`` (Rodrigues), sample by sample.

    ``rotvec``: three component arrays of one shape S; ``v``: shape S + (3,). Returns the
    three components of the result. The same as ``Rotation.from_rotvec(rotvec).apply(v)``
    without building a Rotation per window (it cost more than the rest of the detector).
    """
    # |rotvec|^2 by einsum on the stacked vectors: the bits of the (..., 3) layout's.
    stacked = np.stack(rotvec, axis=-1)
    angle2 = np.einsum('...i,...i->...', stacked, stacked)
    small = angle2 < 1e-12
    angle = np.sqrt(angle2)
    # sin(a)/a and (1 - cos(a))/a^2, with their series where a -> 0.
    a = np.where(small, 1.0 - angle2 / 6.0, np.sin(angle) / np.where(small, 1.0, angle))
    b = np.where(small, 0.5 - angle2 / 24.0,
                 (1.0 - np.cos(angle)) / np.where(small, 1.0, angle2))
    v = [np.ascontiguousarray(v[..., i]) for i in range(3)]
    k_v = strapdown._cross3(rotvec, v)
    k_k_v = strapdown._cross3(rotvec, k_v)
    return [x + a * k + b * kk for x, k, kk in zip(v, k_v, k_k_v)]
