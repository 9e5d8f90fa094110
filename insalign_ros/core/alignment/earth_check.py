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
The IMU checked against the Earth at rest: Earth rate seen by the gyros, gravity's direction.

At rest the gyros measure Earth rate, ``|omega| = Omega`` and ``omega . up = Omega sin L``, with
``up`` the direction of the mean specific force (the accelerometers'). When the window's mean
rate resolves Earth rate (its per-axis sigma, from the identified noise and the class's bias
prior, below :data:`RESOLVE_FRACTION` of Omega) a mismatch beyond :data:`Z_LIMIT` sigma names
its likely cause, and the answer follows the data, not the contradicted assumption:

- ``|omega|`` equal to ``k Omega`` (deg/s read as rad/s, a full-scale setting 2-16x off):
  refused, the scale named (the data cannot be aligned as they are);
- ``|omega|`` not Omega otherwise (a bias beyond the prior, dead axes): the bias prior widens
  to what the data show, so the heading is unknown instead of confidently wrong;
- ``omega . up`` not ``Omega sin L``: the latitude (its sign, radians for degrees) or gyro axes
  swapped / signs flipped against the accelerometer's. If a signed permutation of the gyro axes
  fits the given latitude the two cannot be told apart. Either way the given latitude is kept
  and the heading is unknown (a latitude left out is measured by the gyros instead).

A gyro that cannot resolve Earth rate (an uncalibrated MEMS offset far above Omega) is not
checked against it: its heading is unknown anyway. A constant channel (frozen, all-zero) is
named; with ``noise: auto`` a constant sensor (all three axes) is refused, the noise cannot be
identified from it (unless the data are the Earth model's to rounding: noise-free simulation).
"""

import dataclasses
import itertools
import math

import numpy as np

from insalign_ros.core.nav import earth, units
from insalign_ros.core.noise import classes as noise_classes

Z_LIMIT = 4.5
"""A difference beyond this many sigma is a mismatch (two tests per run: a Monte Carlo study of
1000 consistent runs fires with about 1 % probability)."""
RESOLVE_FRACTION = 0.25
"""The mean rate resolves Earth rate when its per-axis sigma is below this fraction of Omega."""
SCALES = {180.0 / math.pi: 'angular_velocity in deg/s instead of rad/s (REP-103)'}
SCALES.update({k: f'a gyro scale factor of {k:g} (a wrong full-scale / sensitivity setting '
                  'of the driver?)' for k in (2.0, 4.0, 8.0, 16.0, 0.5, 0.25, 0.125, 0.0625)})
"""Scale factors a rest rate of ``k Omega`` is blamed on."""
SCALE_RESOLVE_FRACTION = 0.05
"""A scale is named only if the rescaled data resolve Earth rate to this fraction of Omega."""
SCALE_TOLERANCE = 0.01
"""Relative tolerance of a scale match (a nominal scale, not a calibration)."""
_AXES = 'xyz'
_PERMUTATIONS = [(p, s) for p in itertools.permutations(range(3))
                 for s in itertools.product((1.0, -1.0), repeat=3)
                 if p != (0, 1, 2) or s != (1.0, 1.0, 1.0)]


@dataclasses.dataclass(frozen=True)
class EarthCheck:
    """What a rest window says about the IMU against the Earth (run 0 and the worst run)."""

    resolves: bool
    """The window's mean rate resolves Earth rate (per-axis sigma below RESOLVE_FRACTION)."""
    rate_sd: float
    """Per-axis 1-sigma of the mean rate: bias prior and white noise [rad/s]."""
    rate_norm: float
    """``|mean omega_ib_b|`` of run 0 [rad/s]."""
    latitude_rad: float
    """Latitude the gyros imply, ``asin(omega . up / Omega)`` (run 0) [rad]; NaN if unresolved."""
    latitude_sd_rad: float
    """1-sigma of :attr:`latitude_rad` [rad]; NaN if unresolved."""
    warnings: tuple = ()
    refusal: str = ''
    """Non-empty: the window cannot be aligned; the text names the cause."""
    gyro_bias_sd: float | None = None
    """A widened gyro bias prior [rad/s] the data show (None: the class's stands)."""
    use_latitude_rad: float | None = None
    """The latitude to align with instead of the given one [rad] (None: the given)."""
    jitter_rad: float = 0.0
    """Attitude jitter about the mean rotation (vibration) [rad]: the mean rate is off by up to
    ``2 sqrt(2) jitter / T`` (the net attitude change), whatever the noise."""

    def apply(self, config):
        """Return ``config`` with the widened prior and the latitude the data call for."""
        changes = {}
        if self.gyro_bias_sd is not None and self.gyro_bias_sd > config.gyro_bias_sd:
            changes['gyro_bias_sd'] = self.gyro_bias_sd
        if self.use_latitude_rad is not None:
            changes['latitude_rad'] = self.use_latitude_rad
        return dataclasses.replace(config, **changes) if changes else config

    def fields(self) -> dict:
        """Return the fields of the JSON and the status, in degrees and deg/h."""
        resolved = self.resolves and math.isfinite(self.latitude_rad)
        return {
            'earth_rate_resolved': bool(self.resolves),
            'earth_rate_measured_dph': self.rate_norm / units.DEG_PER_HOUR,
            'earth_rate_sigma_dph': self.rate_sd / units.DEG_PER_HOUR,
            'latitude_gyro_deg': math.degrees(self.latitude_rad) if resolved else None,
            'latitude_gyro_sigma_deg': math.degrees(self.latitude_sd_rad) if resolved else None,
        }


def no_latitude_warning(latitude_rad, sd_rad) -> str:
    """Say that the alignment runs with the latitude the gyros measure."""
    return (f'no latitude given: aligning with the latitude the gyros measure over the coarse '
            f'window, {math.degrees(latitude_rad):.3f} +- {math.degrees(sd_rad):.3f} deg (the '
            "whole record's estimate is latitude_gyro_deg)")


def mean_rate_sd(gyro_bias_sd, gyro_arw, duration_s, jitter_rad=0.0) -> float:
    """
    Per-axis 1-sigma of a rest window's mean rate [rad/s]: bias prior and ARW over T.

    Vibration of the attitude (``jitter_rad``, :func:`attitude_jitter`) leaves a net rotation
    of up to ``2 sqrt(2) jitter`` over the window: the white term is at least that over T.
    """
    duration_s = max(duration_s, 1e-9)
    white = max(gyro_arw / math.sqrt(duration_s), 2.0 * math.sqrt(2.0) * jitter_rad / duration_s)
    return math.hypot(gyro_bias_sd, white)


def attitude_jitter(omega_ib_b, w_mean, duration_s) -> float:
    """
    Return the largest RMS attitude excursion about the mean rotation [rad].

    ``omega_ib_b`` (runs, n, 3) [rad/s], ``w_mean`` (runs, 3). The rates minus their mean,
    integrated, are a bridge pinned at both ends: a sinusoidal vibration of amplitude ``A`` gives
    ``A / sqrt(2)``, white noise ``ARW sqrt(T / 6)``.
    """
    n = omega_ib_b.shape[-2]
    if n < 3:
        return 0.0
    theta = np.cumsum(omega_ib_b - w_mean[:, None, :], axis=1) * (duration_s / (n - 1))
    return float(np.max(np.sqrt(np.mean(theta ** 2, axis=1))))


def constant_channels(f_b, omega_ib_b) -> dict:
    """
    Return the channels that never change, ``{'gyro': [(axis, value)], 'accelerometer': ...}``.

    ``f_b`` [m/s^2] and ``omega_ib_b`` [rad/s] FRD, shape (runs, n, 3); a channel counts as
    constant when it is constant in every run (the values are run 0's).
    """
    found = {}
    for name, data in (('gyro', omega_ib_b), ('accelerometer', f_b)):
        data = np.asarray(data, dtype=float)
        if data.shape[-2] < 2:
            continue
        flat = np.ptp(data, axis=-2).reshape(-1, 3)
        fixed = np.all(flat == 0.0, axis=0)
        found[name] = [(_AXES[i], float(data.reshape(-1, data.shape[-2], 3)[0, 0, i]) + 0.0)
                       for i in range(3) if fixed[i]]
    return found


def _model_exact(f_mean, w_mean, config) -> bool:
    """
    Return whether the means are the Earth model's to rounding (noise-free synthetic data).

    A frozen sample of a real sensor carries that sample's noise (Earth rate to several percent
    even for a navigation-grade gyro); noise-free simulated data are exact in rate (the gravity
    model may be another height's: 0.5 % allowed).
    """
    g = earth.normal_gravity(config.latitude_rad, config.height_m)
    return bool(np.all(np.abs(np.linalg.norm(f_mean, axis=-1) - g) < 5e-3 * g)
                and np.all(np.abs(np.linalg.norm(w_mean, axis=-1) - earth.OMEGA_IE)
                           < 1e-6 * earth.OMEGA_IE))


def _constant_text(name, axes) -> str:
    letters = ', '.join(a for a, _ in axes)
    values = ', '.join(f'{v:g}' for _, v in axes)
    verb = 'is' if len(axes) == 1 else 'are'
    return (f'{name} {letters} {verb} constant ({values}): a dead axis or a driver that '
            'publishes stale data')


def check_window(f_b, omega_ib_b, duration_s, config, angular_motion=False,
                 latitude_given=True, identified_arw=0.0) -> EarthCheck:
    """
    Check a rest window against the Earth.

    Parameters
    ----------
    f_b, omega_ib_b : array_like, shape (runs, n, 3)
        Specific force [m/s^2] and rate [rad/s], FRD.
    duration_s : float
        Window length [s].
    config : AlignmentConfig
        The window's configuration (identified noise, the class's priors, latitude).
    angular_motion : bool
        The window sways: its mean rate is not Earth rate (not checked).
    latitude_given : bool
        False: ``config.latitude_rad`` is a placeholder; the gyros' latitude is used if they
        resolve it, else the window is refused.
    identified_arw : float
        The ARW the data show [rad/sqrt(s)]: the sigma rests on the larger of it and the
        configured one (given figures may be optimistic).

    """
    f_b = np.asarray(f_b, dtype=float).reshape(-1, np.shape(f_b)[-2], 3)
    omega_ib_b = np.asarray(omega_ib_b, dtype=float).reshape(f_b.shape)
    warnings, refusal = [], ''
    constant = constant_channels(f_b, omega_ib_b)
    if _model_exact(f_b.mean(axis=1), omega_ib_b.mean(axis=1), config):
        constant = {}  # noise-free synthetic data (tests, a simulator without noise)
    for name, axes in constant.items():
        if len(axes) == 3 and config.noise_auto:
            refusal = refusal or f'cannot align: {_constant_text(name, axes)}'
        elif axes:
            warnings.append(_constant_text(name, axes))
    f_mean, w_mean = f_b.mean(axis=1), omega_ib_b.mean(axis=1)
    jitter = attitude_jitter(omega_ib_b, w_mean, duration_s)
    sd = mean_rate_sd(config.gyro_bias_sd, max(config.gyro_arw, identified_arw), duration_s,
                      jitter)
    norm = np.linalg.norm(w_mean, axis=-1)
    up_b = f_mean / np.maximum(np.linalg.norm(f_mean, axis=-1, keepdims=True), 1e-300)
    vertical = np.einsum('ri,ri->r', w_mean, up_b)
    omega = earth.OMEGA_IE
    resolves = sd < RESOLVE_FRACTION * omega and not angular_motion
    lat = float(np.arcsin(np.clip(vertical[0] / omega, -1.0, 1.0)))
    lat_sd = sd / (omega * max(abs(math.cos(lat)), 1e-3))
    base = {'rate_sd': sd, 'rate_norm': float(norm[0]),
            'latitude_rad': lat if resolves else math.nan,
            'latitude_sd_rad': lat_sd if resolves else math.nan, 'jitter_rad': jitter}
    if refusal:
        return EarthCheck(resolves, warnings=tuple(warnings), refusal=refusal, **base)
    if angular_motion:
        refusal = '' if latitude_given else (
            'cannot align: no latitude given, and the window sways (its mean rate is not Earth '
            'rate, the gyros cannot measure the latitude): give latitude_deg')
        return EarthCheck(False, warnings=tuple(warnings), refusal=refusal, **base)
    scale = _scale_match(norm, vertical if latitude_given else None, config, duration_s)
    if scale:
        return EarthCheck(resolves, warnings=tuple(warnings), refusal=scale, **base)
    if not resolves:
        if not latitude_given:
            refusal = (f'cannot align: no latitude given, and the gyros cannot resolve Earth '
                       f'rate to estimate it (mean-rate sigma {sd / units.DEG_PER_HOUR:.3g} '
                       f'deg/h against {omega / units.DEG_PER_HOUR:.2f}): give latitude_deg')
        return EarthCheck(False, warnings=tuple(warnings), refusal=refusal, **base)
    if not latitude_given:
        warnings.append(no_latitude_warning(lat, lat_sd))
        return EarthCheck(True, warnings=tuple(warnings), use_latitude_rad=lat, **base)
    return judge(w_mean, up_b, sd, config, constant.get('gyro', []), warnings, base,
                 upside_down=bool(f_mean[0, 2] > 0.5 * np.linalg.norm(f_mean[0])))


def judge(w_mean, up_b, sd, config, constant_gyro=(), warnings=(), base=None, limit=Z_LIMIT,
          upside_down=False) -> EarthCheck:
    """
    Compare mean rates (runs, 3) [rad/s] and up directions (runs, 3) with the Earth.

    ``sd`` is the per-axis sigma of the mean rate [rad/s]; ``base`` the EarthCheck fields of the
    estimate (see :func:`check_window`).
    """
    omega = earth.OMEGA_IE
    norm = np.linalg.norm(w_mean, axis=-1)
    vertical = np.einsum('ri,ri->r', w_mean, up_b)
    if base is None:
        lat = float(np.arcsin(np.clip(vertical[0] / omega, -1.0, 1.0)))
        base = {'rate_sd': sd, 'rate_norm': float(norm[0]), 'latitude_rad': lat,
                'latitude_sd_rad': sd / (omega * max(abs(math.cos(lat)), 1e-3))}
    warnings = list(warnings)
    z_norm = (norm - omega) / sd
    if np.any(np.abs(z_norm) > limit):
        return _norm_mismatch(norm, z_norm, list(constant_gyro), config, sd, warnings, base)
    z_up = (vertical - omega * math.sin(config.latitude_rad)) / sd
    if np.any(np.abs(z_up) > limit):
        return _latitude_mismatch(w_mean, up_b, z_up, config, sd, warnings, base, limit,
                                  upside_down)
    return EarthCheck(True, warnings=tuple(warnings), **base)


def _scale_match(norm, vertical, config, duration_s) -> str:
    """
    Return a refusal naming a nominal gyro scale the rest rate fits ('' if none).

    ``vertical`` None (no latitude given): the norm alone decides.
    """
    omega = earth.OMEGA_IE
    sin_lat = math.sin(config.latitude_rad)
    for k, cause in SCALES.items():
        # The noise is scaled too: the class of the rescaled noise sets the sigma.
        arw = config.gyro_arw / k
        cls = noise_classes.classify(arw)
        sd = mean_rate_sd(math.hypot(cls.gyro_bias_sd, cls.gyro_bias_instability), arw,
                          duration_s)
        if sd >= SCALE_RESOLVE_FRACTION * omega:
            continue  # only a sharp Earth rate makes k Omega evidence of a scale
        tol = Z_LIMIT * sd + SCALE_TOLERANCE * omega
        if (np.all(np.abs(norm / k - omega) < tol) and (
                vertical is None or np.all(np.abs(vertical / k - omega * sin_lat) < tol))):
            return (f'cannot align: the rest rate is {float(norm[0]) / omega:.3g} x Earth rate '
                    f'({float(norm[0]) / units.DEG_PER_HOUR:.4g} deg/h, and its vertical '
                    f'component fits the latitude after dividing by {k:.4g}): {cause}')
    return ''


def _norm_mismatch(norm, z_norm, constant_gyro, config, sd, warnings, base) -> EarthCheck:
    """``|omega|`` is not Omega: name the likely cause; widen the bias prior to the data's."""
    omega = earth.OMEGA_IE
    run = int(np.argmax(np.abs(z_norm)))
    n = float(norm[run])
    dph = units.DEG_PER_HOUR
    cls = noise_classes.classify(config.gyro_arw)
    if constant_gyro:
        cause = _constant_text('gyro', constant_gyro)
    elif n < Z_LIMIT * sd:
        cause = 'the gyros read no Earth rate at all (a dead or disconnected gyro?)'
    else:
        cause = (f'a gyro bias of at least {abs(n - omega) / dph:.3g} deg/h, beyond the prior '
                 f'of the {cls.name} class ({config.gyro_bias_sd / dph:.3g} deg/h; an '
                 'uncalibrated offset, or not this class)')
    widened = max(n + omega, omega)  # no bias can be larger than |omega| + Omega
    warnings.append(
        f'Earth-rate check: the gyros measure {n / dph:.4g} deg/h at rest, Earth rate is '
        f'{omega / dph:.2f} ({z_norm[run]:+.1f} sigma): {cause}. The gyro bias prior is '
        f'widened to {widened / dph:.3g} deg/h: heading unknown')
    return EarthCheck(True, warnings=tuple(warnings), gyro_bias_sd=widened, **base)


def _latitude_mismatch(w_mean, up_b, z_up, config, sd, warnings, base, limit,
                       upside_down) -> EarthCheck:
    """``omega . up`` is not ``Omega sin L``: the latitude, or the gyro axes against the accel."""
    omega = earth.OMEGA_IE
    run = int(np.argmax(np.abs(z_up)))
    given = math.degrees(config.latitude_rad)
    lat, lat_sd = math.degrees(base['latitude_rad']), math.degrees(base['latitude_sd_rad'])
    causes = []
    tol = limit * lat_sd
    if abs(lat + given) < tol and abs(given) > tol:
        causes.append(f'the latitude sign (given {given:.4g}, the gyros say {lat:.3f})')
    if abs(given) <= math.pi / 2.0 and abs(math.degrees(given) - lat) < tol + 0.01:
        causes.append(f'a latitude in radians (given {given:.4g}, i.e. '
                      f'{math.degrees(given):.3f} deg if radians)')
    if not causes:
        causes.append(f'a wrong latitude (given {given:.4g} deg)')
    fits = _fitting_permutations(w_mean[run], up_b[run], omega * math.sin(config.latitude_rad),
                                 limit * sd)
    text = (f'Earth-rate check: the vertical Earth rate is {z_up[run]:+.1f} sigma off the given '
            f'latitude; the gyros imply latitude {lat:.3f} +- {lat_sd:.3f} deg. Likely: '
            + ' or '.join(causes))
    flipped = abs(float(-w_mean[run] @ up_b[run]) - omega * math.sin(config.latitude_rad)) \
        < limit * sd
    if upside_down and flipped:
        return EarthCheck(True, warnings=tuple(warnings), refusal=(
            "cannot align: the accelerometers put gravity on -z (upside down) and the gyros' "
            'Earth rate fits the latitude only with all gyro signs flipped: '
            'linear_acceleration is gravity or acceleration, not specific force (REP-145)?'),
            **base)
    if fits:
        text += (", or the gyro axes swapped / signs flipped against the accelerometer's ("
                 + fits + '). Heading unknown until fixed')
        warnings.append(text)
        return EarthCheck(True, warnings=tuple(warnings), gyro_bias_sd=2.0 * omega, **base)
    # The given latitude wins (the user may know better than a biased gyro), but the heading
    # does not rest on a contradicted assumption.
    warnings.append(text + ". The given latitude is kept (leave it out to align with the gyros'"
                    '); heading unknown until fixed')
    return EarthCheck(True, warnings=tuple(warnings), gyro_bias_sd=2.0 * omega, **base)


def _fitting_permutations(w_b, up_b, expected_up, tol) -> str:
    """Name the signed gyro-axis permutations whose vertical rate fits ('' if none)."""
    names = []
    for perm, signs in sorted(_PERMUTATIONS, key=lambda p: p[1] != (-1.0, -1.0, -1.0)):
        w = np.array([signs[i] * w_b[perm[i]] for i in range(3)])
        if abs(float(w @ up_b) - expected_up) < tol:
            names.append(_permutation_name(perm, signs))
    if not names:
        return ''
    shown = ', '.join(names[:3]) + (f' and {len(names) - 3} more' if len(names) > 3 else '')
    return 'gyro read as ' + shown


def _permutation_name(perm, signs) -> str:
    if perm == (0, 1, 2) and signs == (-1.0, -1.0, -1.0):
        return ('all signs flipped: or linear_acceleration is gravity, not specific force')
    return '(' + ', '.join(('-' if s < 0 else '+') + _AXES[p] for p, s in zip(perm, signs)) + ')'
