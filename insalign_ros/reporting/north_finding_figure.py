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
The figure of north finding: a tactical IMU's heading sigma against time, one to four positions.

Curves per scenario (one position 600 s; 0/180 deg, 300 s each with a 10 s turn; 0/90/180/270
deg, 150 s each with 10 s turns; 35.7 deg N, the ``tactical`` grade, 100 Hz, ``noise: auto``):
the aligner's mean heading sigma and RMS heading error over seeded Monte Carlo runs (random
attitude), and the covariance bound of the sequence
(:func:`~insalign_ros.core.nav.multi_position.sequence_bound`, uninformative heading prior,
the filter's identified figures). The single-position floor ``D_E / (Omega cos L)`` is drawn.

Regenerate: ``python -m insalign_ros.reporting.north_finding_figure docs/north_finding.png``.
"""

import argparse
import math
import os

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from insalign_ros.core.alignment import coarse
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors, multi_position, units
from insalign_ros.core.sim import imu_sim, motion_profile

LATITUDE_DEG = 35.7
DEFAULT_OUTPUT = os.path.join('docs', 'north_finding.png')
SCENARIOS = (
    # name, motion, duration [s], headings [deg], rest per position [s]
    ('one position', '', 600.0, (0.0,), 600.0),
    ('0/180', 'index,at=300,angle_deg=180,turn_s=10', 610.0, (0.0, 180.0), 300.0),
    ('0/90/180/270', 'index,at=150,angle_deg=90,count=3,turn_s=10,rest_s=150', 630.0,
     (0.0, 90.0, 180.0, 270.0), 150.0),
)
COLORS = ('tab:blue', 'tab:orange', 'tab:green')


def monte_carlo(motion, duration_s, runs, seed, rate_hz=100.0):
    """Return times [s], mean heading sigma and RMS heading error [deg] (NaN while unknown)."""
    lat = math.radians(LATITUDE_DEG)
    spec = imu_errors.grade('tactical')
    rng = np.random.default_rng(seed)
    rph = np.radians(np.column_stack([rng.uniform(-20, 20, runs), rng.uniform(-20, 20, runs),
                                      rng.uniform(0, 360, runs)]))
    profile = (motion_profile.MotionProfile([motion_profile.parse_segment(motion)])
               if motion else None)
    data = [imu_sim.simulate_static_imu(imu_sim.Site(lat), rph[r], duration_s, rate_hz, spec,
                                        seed * 1000 + r, motion=profile) for r in range(runs)]
    f_b = np.array([d.f_b for d in data])
    w_b = np.array([d.omega_ib_b for d in data])
    heading_true = np.array([d.rph_true[:, 2] for d in data])  # (runs, n)
    period_ns = int(round(1e9 / rate_hz))
    t_ns = period_ns * np.arange(1, f_b.shape[1] + 1, dtype=np.int64)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=lat, noise_auto=True), runs=runs)
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    t = np.array([s.t_ns * 1e-9 for s in solutions])
    sd = np.full(t.size, np.nan)
    rms = np.full(t.size, np.nan)
    for i, s in enumerate(solutions):
        if not s.heading_known:
            continue
        k = min(s.t_ns // period_ns - 1, heading_true.shape[1] - 1)
        err = frames.wrap_to_pi(s.rph[:, 2] - heading_true[:, k])
        sd[i] = math.degrees(s.rph_sd[:, 2].mean())
        rms[i] = math.degrees(math.sqrt(np.mean(err ** 2)))
    return t, sd, rms, aligner.filter.config


def bound(config, headings_deg, rest_s):
    """Return times [s] and the heading sigma bound [deg] of a sequence of rests."""
    result = multi_position.sequence_bound(
        multi_position.sequence(headings_deg, rest_s, turn_s=10.0),
        multi_position.SensorFigures.of(config), config.latitude_rad,
        initial_attitude_sd_rad=(units.DEG, units.DEG, math.radians(60.0)))
    return result.t_s, np.degrees(result.heading_sd_rad)


def make_figure(path, runs=50, seed=17):
    """Compute every curve and write the PNG; return the end figures quoted in the docs."""
    fig = Figure(figsize=(8.0, 5.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    quoted = {}
    config = None
    for (name, motion, duration, headings, rest), color in zip(SCENARIOS, COLORS):
        t, sd, rms, config = monte_carlo(motion, duration, runs, seed)
        bt, bsd = bound(config, headings, rest)
        ax.semilogy(t, sd, color=color, lw=2, label=f'{name}: filter sigma (mean)')
        ax.semilogy(t, rms, color=color, lw=0.8, alpha=0.8,
                    label=f'{name}: RMS error ({runs} runs)')
        ax.semilogy(bt, bsd, color=color, lw=1.2, ls='--', label=f'{name}: bound')
        quoted[name] = {'sigma_deg': float(sd[-1]), 'rms_deg': float(rms[-1]),
                        'bound_deg': float(bsd[-1])}
    floor = math.degrees(coarse.heading_floor(config.gyro_bias_sd, config.latitude_rad))
    ax.axhline(floor, color='k', ls=':', lw=1.2,
               label=f'one-position floor D_E / (Omega cos L) = {floor:.1f} deg')
    ax.set_xlim(0.0, 640.0)
    ax.set_ylim(0.5, 30.0)
    ax.set_xlabel('time [s]')
    ax.set_ylabel('heading 1-sigma / RMS error [deg]')
    ax.set_title(f'Tactical IMU (1 deg/h, 0.125 deg/sqrt(h)) at {LATITUDE_DEG} deg N, '
                 'noise auto')
    ax.grid(True, which='both', lw=0.3)
    ax.legend(fontsize=7, loc='upper right', ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return quoted


def main(argv=None) -> int:
    """Write the figure (``--runs`` Monte Carlo runs per scenario); print the end figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('output', nargs='?', default=DEFAULT_OUTPUT)
    parser.add_argument('--runs', type=int, default=50)
    parser.add_argument('--seed', type=int, default=17)
    args = parser.parse_args(argv)
    for name, values in make_figure(args.output, args.runs, args.seed).items():
        print(f'{name}: sigma {values["sigma_deg"]:.3f} deg, RMS error '
              f'{values["rms_deg"]:.3f} deg, bound {values["bound_deg"]:.3f} deg')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
