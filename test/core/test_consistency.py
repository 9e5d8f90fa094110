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
Small seeded Monte Carlo: is the filter's sigma the size of its error (NEES).

The paper's set-up (section "Simulation Results"): Table 1 sensor with per-run turn-on
biases, initial attitude errors drawn from P0 (1 deg per axis, eq. 35), 1 s filter period,
case 1 ZUPT and case 2 ZUPT + heading (white, a fresh reading N(true, 0.1 deg) at every
update, eq. 36). The rest is violated as the measurement model says (eq. 28, 34): the body's
true velocity at each update is white, N(0, (0.01 m/s)^2), and the IMU senses that motion.

For R consistent runs, sum (e/sigma)^2 is chi-square(R): RMS(e/sigma) lies in
sqrt(chi2.ppf([0.025, 0.975], R) / R) (0.72 to 1.28 for 25 runs), the mean attitude NEES
in chi2.ppf([0.025, 0.975], 3 R) / R (2.12 to 4.03), each 95 % of the time (see
assert_consistent for many figures at once).
"""

import math

import numpy as np
import pytest

from helpers import (initial_rot_with_errors, mean_nees_band, nees, paper_config,
                     PAPER_LATITUDE_RAD, phi_errors, rest_motion_specific_force, rms_ratio_band,
                     rph_errors, solutions_at, stamps_ns)
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.nav import error_model, frames, imu_errors
from insalign_ros.core.sim import imu_sim

RUNS = 25
RATE_HZ = 20.0  # the filter sees 1 s increments; 20 Hz keeps the simulation small
DURATION_S = 300
TIMES_S = (10, 60, 300)
HEADING_SIGMA = math.radians(0.1)
QUANTITIES = ('roll', 'pitch', 'heading', 'B_D')


def monte_carlo(case, rph_rad, latitude_rad, seed, runs=RUNS, duration_s=DURATION_S):
    """
    Run one seeded scenario: RMS(error / sigma) and mean attitude NEES over time.

    Returns {t_s: (ratios in QUANTITIES order, mean NEES)} at TIMES_S and at the end.
    """
    rng = np.random.default_rng(seed)
    rot_true = frames.rot_nb_from_rph(*rph_rad)
    per = int(RATE_HZ)
    data = imu_sim.simulate_static_imu(imu_sim.Site(latitude_rad), rph_rad,
                                       duration_s + 1.0 / RATE_HZ, RATE_HZ,
                                       imu_errors.GRADES['paper'], int(rng.integers(2 ** 31)),
                                       runs=runs)
    config = paper_config(latitude_rad)
    f_b = data.f_b + rest_motion_specific_force(rng, runs, duration_s, per, 1.0,
                                                config.zupt_sigma_mps, rot_true.inv())
    w_b = data.omega_ib_b
    t_ns = stamps_ns(data.t_s.size, RATE_HZ)
    rot0, _ = initial_rot_with_errors(rot_true, config.initial_attitude_sd_rad, rng, runs)
    aligner = StaticAligner(config, runs=runs, initial_rot_nb=rot0)
    if case == 1:
        solutions = aligner.add_samples(t_ns, f_b, w_b)
    else:
        heading_true = frames.heading_from_rot_nb(rot_true)
        solutions = aligner.add_samples(t_ns[:1], f_b[:, :1], w_b[:, :1])
        for k in range(duration_s):
            reading = heading_true + rng.standard_normal(runs) * HEADING_SIGMA
            aligner.heading_measurement(reading, HEADING_SIGMA, 'white')
            part = slice(1 + k * per, 1 + (k + 1) * per)
            solutions += aligner.add_samples(t_ns[part], f_b[:, part], w_b[:, part])
    assert len(solutions) == duration_s
    down_true = rot_true.as_matrix()[2] @ data.accel_bias_b[:, -1].T  # B_D, NED [m/s^2]
    out = {}
    times = TIMES_S + (() if duration_s in TIMES_S else (duration_s,))
    for s in solutions_at(solutions, times):
        z = rph_errors(s, rot_true) / s.rph_sd
        down = s.C_nb[:, 2, :]
        b_d = np.einsum('rj,rj->r', down, s.accel_bias_b)
        b_d_sd = np.sqrt(np.einsum('rj,rjk,rk->r', down,
                                   s.P[:, error_model.BA, error_model.BA], down))
        z = np.column_stack([z, (b_d - down_true) / b_d_sd])
        phi = phi_errors(s, rot_true)
        out[round(s.elapsed_s)] = (np.sqrt(np.mean(z ** 2, axis=0)),
                                   float(np.mean(nees(phi, s.phi_cov_n))))
    return out


def assert_consistent(result, runs=RUNS):
    """
    Check every figure is in the family-wise band, at most two RMS ones outside 95 %.

    One scenario has 12 RMS figures and 3 NEES figures. If each were required inside its own
    95 % band, a perfectly consistent filter would fail somewhere for about half the seeds
    (measured over 10 seeds of case 1: 4 with one figure outside, ratios 0.67 to 1.29), so
    the hard limit is the Bonferroni band (confidence 1 - 0.05/15: 0.61 to 1.43 for 25 runs),
    and the brief's 0.72 to 1.28 may be missed by at most 2 of the 12 RMS figures (3.6 %
    for a consistent filter, if they were independent).
    """
    n_figures = len(result) * (len(QUANTITIES) + 1)
    family = 1.0 - 0.05 / n_figures
    lo, hi = rms_ratio_band(runs)
    f_lo, f_hi = rms_ratio_band(runs, family)
    nees_lo, nees_hi = mean_nees_band(runs, 3, family)
    failures, outside = [], []
    for t_s, (ratios, mean_nees) in result.items():
        for name, ratio in zip(QUANTITIES, ratios):
            figure = f'{name} at {t_s} s: RMS(e/sigma) {ratio:.2f}'
            if not f_lo < ratio < f_hi:
                failures.append(f'{figure} not in ({f_lo:.2f}, {f_hi:.2f})')
            elif not lo < ratio < hi:
                outside.append(f'{figure} not in ({lo:.2f}, {hi:.2f})')
        if not nees_lo < mean_nees < nees_hi:
            failures.append(f'attitude NEES at {t_s} s: {mean_nees:.2f} not in '
                            f'({nees_lo:.2f}, {nees_hi:.2f})')
    if len(outside) > 2:
        failures += outside
    assert not failures, '; '.join(failures)


def test_bands():
    lo, hi = rms_ratio_band(25)
    assert (lo, hi) == (pytest.approx(0.7244, abs=1e-4), pytest.approx(1.2751, abs=1e-4))
    lo, hi = mean_nees_band(25, 3)
    assert (lo, hi) == (pytest.approx(2.1177, abs=1e-4), pytest.approx(4.0336, abs=1e-4))


def test_case1_level_paper():
    assert_consistent(monte_carlo(1, np.zeros(3), PAPER_LATITUDE_RAD, seed=101))


def test_case2_white_heading_level_paper():
    assert_consistent(monte_carlo(2, np.zeros(3), PAPER_LATITUDE_RAD, seed=102))


# Slow (issue 16: 77 s of the default suite's load): the default suite keeps case 1 level
# (test_case1_level_paper) and tilts to 10 deg at latitudes to +-80 deg through insalign align
# (test_cli_align.py::test_attitudes_and_latitudes_are_consistent).
@pytest.mark.slow
def test_case1_tilted_southern_high_latitude():
    rph = np.radians([8.0, -6.0, 250.0])
    assert_consistent(monte_carlo(1, rph, math.radians(-70.0), seed=103))


@pytest.mark.slow
@pytest.mark.parametrize('case', [1, 2])
def test_many_runs_level_paper(case):
    # 200 runs x 600 s: bands 0.90 to 1.10 per figure.
    assert_consistent(monte_carlo(case, np.zeros(3), PAPER_LATITUDE_RAD, seed=200 + case,
                                  runs=200, duration_s=600), runs=200)


@pytest.mark.slow
def test_many_runs_tilted():
    rph = np.radians([-10.0, 10.0, 45.0])
    assert_consistent(monte_carlo(1, rph, math.radians(80.0), seed=203, runs=200,
                                  duration_s=600), runs=200)
