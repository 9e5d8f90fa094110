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
The mismatch Monte Carlo: honest alignment on an IMU it was not told about.

For each simulated IMU (:data:`CASES`: every grade, and the paper's IMU under random and
sinusoidal vibration and under sway), ``runs`` seeded runs with a random attitude (roll and
pitch uniform in +-5 deg, heading uniform in [0, 360)) are aligned by one batched
:class:`~insalign_ros.core.alignment.aligner.StaticAligner` with **no grade given**
(``noise_auto``) and
the defaults of ``insalign align`` (10 s coarse window, 1 s filter period). At the end, per
angle: RMS(error / sigma) over the runs against the chi-square 95 % band for that many runs
(:func:`~insalign_ros.core.studies.montecarlo.ratio_band`), the largest ``|error| / sigma``, and
the alignment restarts. A heading the class cannot resolve is reported unknown (sigma pi); it
counts as honest and only roll and pitch are tested.

``insalign mismatch [--runs 50]`` prints the table of docs/noise.md.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim, presets, sensor_errors
from insalign_ros.core.studies.montecarlo import ratio_band

LATITUDE_DEG = 35.7
"""Latitude of the study (the paper's) [deg]."""
T0_NS = 1_700_000_000_000_000_000
"""Stamp of the first sample [ns]."""

CASES = {
    'mems': ('mems', imu_sim.Disturbances()),
    'tactical': ('tactical', imu_sim.Disturbances()),
    'navigation': ('navigation', imu_sim.Disturbances()),
    'paper': ('paper', imu_sim.Disturbances()),
    'paper + random vibration': ('paper', imu_sim.Disturbances(
        vibration_accel_random_sd_mps2=0.2,
        vibration_gyro_random_sd_radps=math.radians(0.005))),
    'paper + sinusoidal vibration': ('paper', imu_sim.Disturbances(
        vibration_frequency_hz=25.0, vibration_accel_amplitude_mps2=0.5,
        vibration_angular_amplitude_rad=math.radians(0.002))),
    'paper + sway': ('paper', imu_sim.Disturbances(
        sway_amplitude_rad=tuple(math.radians(a) for a in (0.5, 0.5, 0.2)),
        sway_frequency_hz=0.1)),
}
"""Study name -> (simulator grade, disturbances). The random vibration is the issue's bag
(0.2 m/s^2 and 0.005 deg/s per sample at 100 Hz), the sinusoidal one an engine at 25 Hz, the
sway a wave motion of 0.5/0.5/0.2 deg at 0.1 Hz. In :data:`PRESET_CASES`, ``preset NAME``
(disturbances None) is a real part, its real errors drawn per run (the time-tag jitter of the
first run is the shared time base's)."""
PRESET_CASES = {f'preset {name}': (name, None) for name in presets.PRESETS}
"""The real parts of :mod:`insalign_ros.core.sim.presets` (issue 14, item 6)."""
ALL_CASES = {**CASES, **PRESET_CASES}
"""Every case ``insalign mismatch`` runs: the grades and disturbances, then the presets."""


@dataclasses.dataclass
class CaseResult:
    """The end of one case's runs."""

    name: str
    runs: int
    rms_ratio: np.ndarray
    """RMS over runs of error / sigma for roll, pitch, heading, shape (3,) (heading NaN when
    unknown)."""
    max_ratio: np.ndarray
    """Largest |error| / sigma over runs, shape (3,)."""
    band: tuple
    """Chi-square 95 % band of the RMS ratio for ``runs`` runs."""
    heading_known: bool
    resets: int
    noise_text: str
    rms_error_deg: np.ndarray
    """RMS error over runs [deg], shape (3,)."""
    mean_sigma_deg: np.ndarray
    """Mean reported sigma [deg], shape (3,)."""

    @property
    def consistent(self) -> bool:
        """Every tested RMS ratio inside the band and no error beyond 4 sigma."""
        tested = slice(0, 3 if self.heading_known else 2)
        low, high = self.band
        r = self.rms_ratio[tested]
        return bool(np.all((r >= low) & (r <= high)) and np.all(self.max_ratio[tested] <= 4.0))


def simulate_runs(name, runs, duration_s, rate_hz, seed):
    """
    Simulate per-run records with random attitudes.

    Per-run records with random attitudes: stamps (n,), f_b and omega_ib_b (runs, n, 3)
    FRD, and the true rph (runs, n, 3) [rad].
    """
    grade, disturbances = ALL_CASES[name]
    real = None
    if disturbances is None:
        spec, real = presets.preset(grade)
    else:
        spec = imu_errors.GRADES[grade]
    site = imu_sim.Site(math.radians(LATITUDE_DEG))
    seeds = np.random.SeedSequence(seed).spawn(runs + 1)
    rng = np.random.default_rng(seeds[0])
    rph = np.column_stack([rng.uniform(-5.0, 5.0, runs), rng.uniform(-5.0, 5.0, runs),
                           rng.uniform(0.0, 360.0, runs)])
    n = int(round(duration_s * rate_hz)) + 1
    f_b, omega, rph_true = [], [], []
    jitter = np.zeros(n)
    for k in range(runs):
        run_rng = np.random.default_rng(seeds[k + 1])
        environment = disturbances if real is None else presets.disturbances(grade, seed + k)
        data = imu_sim.simulate_static_imu(site, np.radians(rph[k]), n / rate_hz, rate_hz, spec,
                                           run_rng, environment)
        f_run, w_run = data.f_b, data.omega_ib_b
        if real is not None:
            jitter_s, f_run, w_run = sensor_errors.apply(real, data.t_s, f_run, w_run, run_rng)
            if k == 0:
                jitter = jitter_s
        f_b.append(f_run)
        omega.append(w_run)
        rph_true.append(data.rph_true)
    t_ns = T0_NS + np.round(np.arange(n) * (1e9 / rate_hz)).astype(np.int64)
    if real is not None and real.stamp_jitter_s:
        t_ns = t_ns + np.round(jitter * 1e9).astype(np.int64)
    return t_ns, np.stack(f_b), np.stack(omega), np.stack(rph_true)


def run_case(name, runs=50, duration_s=600.0, rate_hz=100.0, seed=1, config=None,
             zero_rate='off'):
    """
    Align ``runs`` runs of one case with ``config``, each run on its own aligner.

    The default is ``insalign align`` with no grade given (noise auto, stationarity detector
    on) with the zero-rate aid pinned (``zero_rate``, off: the study is about the noise model;
    ``auto`` is the aid's default). Each run is aligned alone, as a user's IMU is: a batch
    shares one configuration, and the priors the data widen (a norm error, an offset) would
    be the worst run's for all (preset xsens-dot: RMS error/sigma 0.4 in a batch where single
    runs were 1.95, overconfident).
    """
    t_ns, f_b, omega, rph_true = simulate_runs(name, runs, duration_s, rate_hz, seed)
    if config is None:
        config = AlignmentConfig(latitude_rad=math.radians(LATITUDE_DEG), noise_auto=True,
                                 stationarity_detector=True, zero_rate=zero_rate)
    error, sd, known, resets, noise = [], [], [], 0, {}
    for r in range(runs):
        aligner = StaticAligner(config, runs=1)
        last = aligner.add_samples(t_ns, f_b[r:r + 1], omega[r:r + 1])[-1]
        i = int(np.searchsorted(t_ns, last.t_ns))
        error.append(frames.wrap_to_pi(last.rph[0] - rph_true[r, i]))
        sd.append(last.rph_sd[0])
        known.append(bool(last.heading_known))
        resets += aligner.resets
        noise = noise or last.noise or {}
    error, sd = np.array(error), np.array(sd)
    ratio = np.abs(error) / sd
    known = all(known)
    if not known:
        ratio[:, 2] = np.nan
    rms = np.sqrt(np.mean(ratio ** 2, axis=0))
    return CaseResult(
        name=name, runs=runs, rms_ratio=rms, max_ratio=np.max(ratio, axis=0),
        band=ratio_band(runs), heading_known=known, resets=resets,
        noise_text=noise.get('noise_text', ''),
        rms_error_deg=np.degrees(np.sqrt(np.mean(error ** 2, axis=0))),
        mean_sigma_deg=np.degrees(np.mean(sd, axis=0)))


def given_paper_config() -> AlignmentConfig:
    """
    Return the old default of ``insalign align`` with no grade (Table 1 as given).

    The old default of ``insalign align`` with no grade: Table 1 as given, no adaptation
    (to reproduce the issue's table).
    """
    return AlignmentConfig(latitude_rad=math.radians(LATITUDE_DEG), adapt_noise=False,
                           noise_auto=False, stationarity_detector=True, zero_rate='off')


def table(results) -> str:
    """Format the results as the markdown table of docs/noise.md."""
    lines = ['| IMU (simulated) | runs | RMS err/sigma roll, pitch, heading | 95 % band '
             '| max abs err/sigma | heading sigma [deg] | restarts | noise auto identified |',
             '|---|---|---|---|---|---|---|---|']
    for r in results:
        heading = f'{r.rms_ratio[2]:.2f}' if r.heading_known else 'unknown'
        mx = '/'.join(f'{v:.1f}' for v in r.max_ratio[:3 if r.heading_known else 2])
        hsd = f'{r.mean_sigma_deg[2]:.3g}' if r.heading_known else 'unknown'
        cls = r.noise_text.split(' (')[0].replace('noise auto: ', '')
        lines.append(f'| {r.name} | {r.runs} | {r.rms_ratio[0]:.2f}, {r.rms_ratio[1]:.2f}, '
                     f'{heading} | {r.band[0]:.2f}-{r.band[1]:.2f} | {mx} | {hsd} | {r.resets} '
                     f'| {cls} |')
    return '\n'.join(lines)
