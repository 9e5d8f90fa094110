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
The figure of the zero-angular-rate aid: heading sigma against time, with Monte Carlo RMS.

Curves: the filter's own heading sigma on the paper's case (level, L = 35.7 deg, Table 1,
eq. 35's P0, from t = 0 at 1 Hz) with ZUPT only and with ZUPT + zero rate of a still body
(0.1 urad per interval), the ARW line ``ARW / (Omega cos L sqrt(t))``, and the RMS heading
error over Monte Carlo runs of the paper's study (:mod:`insalign_ros.core.studies.montecarlo`) with
``zero_rate`` off and auto. The default settings per second of data (10 s coarse window
included, ``zero_rate: auto``) are drawn too.

Regenerate: ``python -m insalign_ros.reporting.zero_rate_figure docs/zero_rate_heading.png``.
"""

import argparse
import math
import os

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import earth, frames, imu_errors
from insalign_ros.core.sim import imu_sim
from insalign_ros.core.studies import montecarlo

LATITUDE_DEG = 35.7
DURATION_S = 600.0
DEFAULT_OUTPUT = os.path.join('docs', 'zero_rate_heading.png')
STILL_SIGMA_RAD = 1e-7


def covariance_curve(zero_rate, sigma_rad=STILL_SIGMA_RAD, steps=int(DURATION_S)):
    """Return the filter's heading sigma [deg] after each 1 s step (noise-free, level)."""
    config = AlignmentConfig(latitude_rad=math.radians(LATITUDE_DEG), coarse_duration_s=0.0,
                             initial_rph_rad=(0.0, 0.0, 0.0), zupt_gate_nis=0.0,
                             zero_rate=zero_rate, zero_rate_sigma_rad=sigma_rad)
    rot = Rotation.identity(1)
    filt = FineAlignmentFilter(config, rot)
    rot_bn = rot.inv()
    f_b = rot_bn.apply(-earth.gravity_n(config.latitude_rad, 0.0))
    w_b = rot_bn.apply(earth.omega_ie_n(config.latitude_rad))
    out = np.empty(steps)
    for k in range(steps):
        filt.step(w_b, f_b, 1.0)
        out[k] = math.degrees(math.sqrt(filt.heading_variance()[0]))
    return out


def arw_line(t_s):
    """Return ``ARW / (Omega cos L sqrt(t))`` [deg] of Table 1's gyro."""
    arw = imu_errors.GRADES['paper'].gyro_arw
    return np.degrees(arw / (earth.OMEGA_IE * math.cos(math.radians(LATITUDE_DEG))
                             * np.sqrt(t_s)))


def monte_carlo_rms(zero_rate, runs, seed):
    """Return the study's times [s], heading RMS error and mean sigma [deg] (case 1)."""
    res = montecarlo.run_study(1, runs=runs, duration_s=DURATION_S, seed=seed,
                               zero_rate=zero_rate)
    error, sd = res.error_and_sd('heading')
    return res.t_s, np.degrees(np.sqrt(np.mean(error ** 2, axis=0))), np.degrees(sd.mean(0))


def per_second_of_data(runs, seed):
    """Return time of data [s], mean heading sigma and RMS error [deg]: default settings."""
    lat = math.radians(LATITUDE_DEG)
    rph = np.radians([1.0, -2.0, 137.0])
    data = imu_sim.simulate_static_imu(imu_sim.Site(lat), rph, 300.0, 100.0,
                                       imu_errors.GRADES['paper'], seed, runs=runs)
    t_ns = 1_000_000_000 + np.round(np.arange(1, data.t_s.size + 1) * 1e7).astype(np.int64)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=lat), runs=runs)
    solutions = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)
    t = np.array([(s.t_ns - t_ns[0]) * 1e-9 for s in solutions])
    sd = np.degrees(np.array([s.rph_sd[:, 2].mean() for s in solutions]))
    err = np.array([frames.wrap_to_pi(s.rph[:, 2] - rph[2]) for s in solutions])
    return t, sd, np.degrees(np.sqrt(np.mean(err ** 2, axis=1)))


def make_figure(path, runs=100, seed=montecarlo.DEFAULT_SEED):
    """Compute every curve and write the PNG; return the figures quoted in docs/method.md."""
    t = np.arange(1.0, DURATION_S + 1.0)
    zupt, aided = covariance_curve('off'), covariance_curve('on')
    mc_t, mc_off, _ = monte_carlo_rms('off', runs, seed)
    _, mc_auto, mc_auto_sd = monte_carlo_rms('auto', runs, seed)
    data_t, data_sd, data_rms = per_second_of_data(runs, seed)
    fig = Figure(figsize=(8.0, 5.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.loglog(t, zupt, color='tab:blue', lw=2, label='filter sigma, ZUPT only (paper)')
    ax.loglog(t, aided, color='tab:red', lw=2,
              label='filter sigma, ZUPT + zero rate (still body, 0.1 urad)')
    ax.loglog(t, arw_line(t), color='k', ls=':', lw=1.5, label='ARW / (Omega cos L sqrt(t))')
    keep = mc_t >= 1.0
    ax.loglog(mc_t[keep], mc_off[keep], color='tab:blue', lw=0.8, alpha=0.8,
              label=f'Monte Carlo RMS error, ZUPT only ({runs} runs)')
    ax.loglog(mc_t[keep], mc_auto[keep], color='tab:red', lw=0.8, alpha=0.8,
              label=f'Monte Carlo RMS error, ZUPT + zero rate auto ({runs} runs)')
    ax.loglog(data_t, data_sd, color='tab:green', lw=2, ls='--',
              label='default settings per second of data (coarse 10 s + auto): mean sigma')
    ax.loglog(data_t, data_rms, color='tab:green', lw=0.8, alpha=0.8,
              label='... and its RMS error')
    ax.axhline(0.5, color='gray', lw=0.6)
    ax.set_xlim(1.0, DURATION_S)
    ax.set_ylim(0.08, 2.0)
    ax.set_xlabel('time [s]')
    ax.set_ylabel('heading 1-sigma / RMS error [deg]')
    ax.set_title(f'Heading at rest, L = {LATITUDE_DEG:g} deg, Table 1 IMU')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=7.5, loc='lower left')
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)

    def at(times, values, when):
        return float(values[int(np.argmin(np.abs(np.asarray(times) - when)))])
    return {
        'zupt_only': [at(t, zupt, s) for s in montecarlo.TABLE_TIMES_S],
        'zero_rate': [at(t, aided, s) for s in montecarlo.TABLE_TIMES_S],
        'mc_rms_off': [at(mc_t, mc_off, s) for s in montecarlo.TABLE_TIMES_S],
        'mc_rms_auto': [at(mc_t, mc_auto, s) for s in montecarlo.TABLE_TIMES_S],
        'mc_sigma_auto': [at(mc_t, mc_auto_sd, s) for s in montecarlo.TABLE_TIMES_S],
        'per_second_of_data_sigma': {s: at(data_t, data_sd, s) for s in (35.0, 60.0, 120.0)},
        'time_to_half_degree_s': float(data_t[np.argmax(data_sd <= 0.5)]),
    }


def main(argv=None) -> int:
    """Write the figure and print the figures it shows."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('output', nargs='?', default=DEFAULT_OUTPUT, help='PNG path')
    parser.add_argument('--runs', type=int, default=100, help='Monte Carlo runs (100)')
    parser.add_argument('--seed', type=int, default=montecarlo.DEFAULT_SEED)
    args = parser.parse_args(argv)
    figures = make_figure(args.output, args.runs, args.seed)
    print(f'wrote {args.output}')
    for name, values in figures.items():
        if isinstance(values, list):
            print(f'{name:26s}', ' '.join(f'{v:.4f}' for v in values),
                  '(t = ' + ', '.join(f'{s:g}' for s in montecarlo.TABLE_TIMES_S) + ' s)')
        elif isinstance(values, dict):
            print(f'{name:26s}', ', '.join(f'{k:g} s: {v:.4f}' for k, v in values.items()))
        else:
            print(f'{name:26s} {values:g}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
