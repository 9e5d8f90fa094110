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
A constant rate is not motion: an uncalibrated gyro offset, told apart from a rotation.

At rest the gravity direction is fixed in the body and the gyro reads a constant rate: Earth
rate plus its turn-on offset. A real rotation at that rate would turn the gravity direction in
the body by ``|omega x f_hat| T``; the accelerometers see whether it turned. A window whose rate
is far above Earth rate plus any class's gyro bias, but whose gravity direction stayed put,
holds an offset: it is estimated (the mean rate less the vertical Earth rate, the one part of
Earth rate known without a heading), removed before the stationarity detector, mechanization
and rotation compensation, and reported. The horizontal Earth rate is removed with it: such a
gyro cannot resolve it, and it is then the offset's uncertainty (heading unknown).

A rate about the gravity direction itself turns nothing the accelerometers see: the constant
middle of a yaw turn looks like rest with an offset (a turntable is indistinguishable). The
context tells them apart: an offset is the gyro's, constant for the whole record, a turn ends.
Before any motion (a record that starts at rest) a constant rate is taken for an offset at
once. After motion it is *pending*: removed for the detector, but its periods undecided
until it has held for :data:`TURN_S`, longer than a vehicle's turn lasts (then an offset: a
consumer MEMS moved at start-up and set down); if motion or a step of the rate comes first, it
was a turn, its periods were motion and the offset goes back to what it was.
"""

import math

import numpy as np

from insalign_ros.core.nav import dcm, earth, units
from insalign_ros.core.nav.frames import flu_from_frd
from insalign_ros.core.nav.rotvec import rotvec_to_dcm

MAX_OFFSET_RADPS = 20.0 * units.DEG
"""Largest offset taken for one [rad/s]: consumer MEMS zero-rate offsets reach +-20 deg/s
(InvenSense MPU-6050 datasheet PS-MPU-6000A-00 rev 3.4, ZRO tolerance +-20 deg/s; Bosch
BMI160 +-10 deg/s); beyond it a constant rate is more likely a turn than a gyro."""
TRACK_S = 60.0
"""Memory of the offset's drift tracking at rest [s] (:meth:`RateOffset.track`)."""
_TURN_FRACTION = 0.5
"""Gravity turned by less than this fraction of what the rate predicts: not a rotation."""
_TURN_Z = 5.0
"""... and by no more than this many sigmas of the accelerometer noise of the half means."""
_STEADY_FRACTION = 0.05
"""The two halves' mean rates may differ by this fraction of the rate (warm-up drift)."""
TURN_S = 30.0
"""A constant rate found after motion is an offset once it has held this long at rest [s].
A vehicle's turn ends sooner: a 90 deg corner at 9 deg/s takes 10 s, a full roundabout circle
at 12 deg/s 30 s; a turn-on offset lasts the record."""


class RateOffset:
    """
    Estimate and remove a constant gyro offset of ``runs`` IMUs at rest (FRD body axes).

    Parameters
    ----------
    latitude_rad : float
        Site latitude (the vertical Earth rate kept in the corrected rates).
    rate_limit_radps : float
        Mean rates up to Earth rate plus this [rad/s] are left to the filter's bias states
        (a gyro bias some IMU class can have); above it, an offset is looked for.
    runs : int
        Number of IMUs.

    """

    def __init__(self, latitude_rad, rate_limit_radps, runs=1):
        self._omega_up = earth.OMEGA_IE * math.sin(latitude_rad)
        self._omega_horizontal = earth.OMEGA_IE * math.cos(latitude_rad)
        self.rate_limit_radps = float(rate_limit_radps)
        self.runs = int(runs)
        self.offset_b = np.zeros((self.runs, 3))
        """Offset removed from the rates, FRD [rad/s], (runs, 3); zeros when none."""
        self.active = False
        """Whether an offset is removed (in any run)."""
        self.active_runs = np.zeros(self.runs, dtype=bool)
        """Which runs have an offset removed, (runs,) bool: each IMU has its own (a run whose
        mean rate a class's bias explains keeps its rate, Earth rate included)."""
        self.window_s = 0.0
        """Length of the rest window the offset was last estimated from [s]."""
        self.drift_b = None
        """Drift of the offset since, tracked at rest (:meth:`track`), FRD [rad/s]."""
        self.established = False
        """Whether a coarse window has decided (offset or none). It is the sensor's: after a
        motion restart it is kept, not re-estimated from what may be a constant-rate turn."""
        self.motion_seen = False
        """Whether the detector has seen motion before the offset was established."""
        self.pending_s = None
        """How long a constant rate found after motion has held at rest [s] (None: none)."""
        self._before = None  # (offset_b, active, active_runs, window_s): restored after a turn
        self._hold_s = 0.0  # how long the pending rate must hold: TURN_S after motion
        self._stepped = False  # the pending rate changed by more than warm-up drift

    def excess_radps(self, f_mean_b, omega_mean_b) -> np.ndarray:
        """
        Return the mean rate beyond what Earth rate explains [rad/s], (runs,).

        ``f_mean_b``, ``omega_mean_b`` (runs, 3) FRD: the rate less the vertical Earth rate,
        less the horizontal Earth rate's magnitude (its direction needs the heading).
        """
        up_b = f_mean_b / np.linalg.norm(f_mean_b, axis=-1, keepdims=True)
        residual = np.linalg.norm(omega_mean_b - self._omega_up * up_b, axis=-1)
        return np.maximum(residual - self._omega_horizontal, 0.0)

    def remove(self, omega_ib_b):
        """Return the rates (runs, n, 3) FRD [rad/s] less the offset (the same array if none)."""
        if not self.active:
            return omega_ib_b
        return omega_ib_b - self.offset_b[:, None]

    def probe(self, f_b, omega_ib_b, dt_s):
        """
        Look at one detector period of raw samples; return its rates less the offset.

        ``f_b``, ``omega_ib_b`` (runs, n, 3) FRD, ``dt_s`` (n,). If the offset removed so far
        does not explain the period's mean rate and the gravity direction stayed fixed, the
        period's own offset replaces it (a turn-on offset, or a first estimate); after motion
        it is pending until :meth:`settle` decides.
        """
        w = self.remove(omega_ib_b)
        if self.established:
            return w
        offset = self._offset_if_still(f_b, w, dt_s)
        if offset is None:
            return w
        if self.pending:
            # Warm-up drift of the pending offset is followed; a larger step is not an offset.
            drift = np.linalg.norm(offset, axis=-1) <= _STEADY_FRACTION * np.linalg.norm(
                self.offset_b, axis=-1)
            if not np.all(drift):
                self._stepped = True
                return w
        else:
            self._before = (self.offset_b, self.active, self.active_runs, self.window_s)
            self.pending_s = 0.0
            self._hold_s = TURN_S if self.motion_seen else 0.0
        self.offset_b = self.offset_b + offset if self.active else offset
        self.active_runs = self.active_runs | np.any(offset != 0.0, axis=-1)
        self.active = True
        self.window_s = float(np.sum(dt_s))
        return omega_ib_b - self.offset_b[:, None]

    @property
    def pending(self) -> bool:
        """Whether a constant rate found after motion is still undecided (offset or turn)."""
        return self.pending_s is not None

    def settle(self, moving, duration_s) -> str:
        """
        Take the detector's decision on the period just probed; return what it settled.

        ``moving``: the detector's decision on the probed rates; ``duration_s`` [s]: the
        period's length. Returns 'turn' when a pending rate ended in motion or a step (the
        period and the pending ones were motion; the offset is restored), 'offset' when it
        held at rest (one period before any motion, :data:`TURN_S` after), '' otherwise
        (nothing pending, or still undecided).
        """
        if not self.pending:
            self.motion_seen = self.motion_seen or bool(moving)
            return ''
        if moving or self._stepped:
            self.offset_b, self.active, self.active_runs, self.window_s = self._before
            self.pending_s, self._stepped = None, False
            self.motion_seen = True
            return 'turn'
        self.pending_s += float(duration_s)
        if self.pending_s < self._hold_s - 1e-9:
            return ''
        self.pending_s = None
        return 'offset'

    def drop_pending(self):
        """Forget a pending rate (its data were dropped: time jumped back); restore before it."""
        if self.pending:
            self.offset_b, self.active, self.active_runs, self.window_s = self._before
            self.pending_s, self._stepped = None, False

    def finish(self, f_b, omega_ib_b, dt_s):
        """
        Decide on a whole coarse window of raw samples; return its rates less the offset.

        The first window decides: the offset is re-estimated from the whole window (its mean
        rate) if the window's raw rate needs one and its gravity direction stayed fixed;
        otherwise none is removed. Later windows (after a motion restart) keep that decision.
        """
        if self.established:
            return self.remove(omega_ib_b)
        self.established = True
        self.pending_s, self._stepped = None, False
        self.active = False
        self.active_runs = np.zeros(self.runs, dtype=bool)
        self.offset_b = np.zeros((self.runs, 3))
        self.drift_b = None
        offset = self._offset_if_still(f_b, omega_ib_b, dt_s)
        if offset is None:
            return omega_ib_b
        self.offset_b, self.active = offset, True
        self.active_runs = np.any(offset != 0.0, axis=-1)
        self.window_s = float(np.sum(dt_s))
        return omega_ib_b - offset[:, None]

    def track(self, rotvec_b, dv_b, duration_s, at_rest):
        """
        Remove the offset's slow drift from one filter interval; return (rotvec_b, C_bb).

        ``rotvec_b``, ``dv_b`` (runs, 3) FRD: the interval's rotation vector [rad] (of rates
        less the offset found at rest) and velocity increment [m/s]; ``at_rest`` (runs,) bool
        or None. A gyro that cannot resolve Earth rate drifts by more than Earth rate within
        the record (the ADIS16405's z gyro by 30 deg/h in an hour): the INS would turn with it,
        and a turning INS makes a body-fixed accelerometer bias look separable from tilt, which
        at rest it is not. Rest intervals refine the offset with a :data:`TRACK_S` memory;
        each interval uses the drift known before it (in any chunking, the same result).
        """
        if self.drift_b is None:
            self.drift_b = np.zeros((self.runs, 3))
        rotvec = rotvec_b - self.drift_b * duration_s
        if at_rest is None or np.any(at_rest):
            up_b = dv_b / np.linalg.norm(dv_b, axis=-1, keepdims=True)
            residual = rotvec / duration_s - self._omega_up * up_b
            gain = min(duration_s / TRACK_S, 1.0)
            rest = np.ones(self.runs, dtype=bool) if at_rest is None else np.asarray(at_rest)
            rest = rest & self.active_runs  # a run without an offset keeps its Earth rate
            self.drift_b = self.drift_b + np.where(rest[:, None], gain * residual, 0.0)
        if self.runs == 1:  # scipy's bits on floats, without its per-call cost
            return rotvec, np.array([rotvec_to_dcm(*rotvec[0].tolist())])
        return rotvec, dcm.from_rotvec(rotvec)

    @property
    def total_b(self) -> np.ndarray:
        """Return the offset removed now (turn-on plus tracked drift), FRD [rad/s], (runs, 3)."""
        return self.offset_b if self.drift_b is None else self.offset_b + self.drift_b

    def warning(self) -> str:
        """Return the warning naming the removed offset ('' when none)."""
        if not self.active:
            return ''
        frd = self.offset_b[int(np.argmax(self.active_runs))] / units.DEG
        flu = flu_from_frd(frd)
        return ('uncalibrated gyro offset ({:+.2f}, {:+.2f}, {:+.2f}) deg/s removed (FLU; '
                'FRD ({:+.2f}, {:+.2f}, {:+.2f})): a constant rate with the gravity direction '
                'fixed in the body over {:.0f} s, far above Earth rate; Earth rate goes with it '
                '(heading unknown, the offset known to Earth rate, {:.1f} deg/h)'.format(
                    *flu, *frd, self.window_s, earth.OMEGA_IE / units.DEG_PER_HOUR))

    def _offset_if_still(self, f_b, omega_ib_b, dt_s):
        """
        Return the offsets (runs, 3) of a still window with a constant rate, else None.

        Per run: a run whose excess rate a class's bias explains gets a zero offset; None when
        no run needs one, or when one that does is not still and steady (motion).
        """
        n = f_b.shape[1]
        if n < 4:
            return None
        weights = np.asarray(dt_s, dtype=float)
        T = float(weights.sum())
        f_mean = np.einsum('rni,n->ri', f_b, weights) / T
        w_mean = np.einsum('rni,n->ri', omega_ib_b, weights) / T
        # Beyond what a class's bias explains, and beyond the window mean's own noise.
        rate_noise = 3.0 * np.sqrt(np.sum(omega_ib_b.var(axis=1), axis=-1) / n)
        needs = self.excess_radps(f_mean, w_mean) > self.rate_limit_radps + rate_noise
        if not np.any(needs):
            return None
        half = n // 2
        f1, f2 = f_b[:, :half].mean(axis=1), f_b[:, half:].mean(axis=1)
        g = np.linalg.norm(f_mean, axis=-1)
        turned = np.linalg.norm(np.cross(f1, f2), axis=-1) / (
            np.linalg.norm(f1, axis=-1) * np.linalg.norm(f2, axis=-1))
        up_b = f_mean / g[:, None]
        predicted = np.linalg.norm(np.cross(w_mean, up_b), axis=-1) * 0.5 * T
        # Accelerometer noise of the two half means, from the window's own scatter
        # (vibration included: conservative), as an angle.
        scatter = np.sqrt(np.sum(f_b.var(axis=1), axis=-1))
        noise_rad = scatter * math.sqrt(2.0 / max(half, 1)) / g
        # A rotation the accelerometers can see must show; one they cannot (about the
        # gravity direction, or within their noise) is taken as rest.
        still = turned <= np.maximum(_TURN_FRACTION * predicted, _TURN_Z * noise_rad)
        # An offset is constant: both halves read the same rate (sway and turns do not).
        w1, w2 = omega_ib_b[:, :half].mean(axis=1), omega_ib_b[:, half:].mean(axis=1)
        steady = np.linalg.norm(w1 - w2, axis=-1) <= (
            2.0 * rate_noise + _STEADY_FRACTION * np.linalg.norm(w_mean, axis=-1))
        offset = w_mean - self._omega_up * up_b
        too_large = np.linalg.norm(offset, axis=-1) > MAX_OFFSET_RADPS
        if not np.all((still & steady & ~too_large) | ~needs):
            return None
        return np.where(needs[:, None], offset, 0.0)
