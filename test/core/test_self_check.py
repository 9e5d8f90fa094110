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
Issue 15: the IMU checked against the Earth; one test per row of the issue's table.

Each wrong input is made from the project's simulator (a paper-grade unit at rest, 60 s at
100 Hz, the defaults of ``insalign align``: noise auto) and must give either a refusal that names
the cause or an answer within 4 sigma (heading unknown counts) with a warning that names it.
"""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment import earth_check, resampling
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim
from insalign_ros.options import align as align_options

LAT_DEG = 35.7
RPH_DEG = (2.0, -1.5, 137.0)
"""The attitude of the sample bag paper_tilted_h137 (the issue's bag)."""
T0_NS = 1_700_000_000_000_000_000


def simulate(rph_deg=RPH_DEG, duration_s=60.0, rate_hz=100.0, seed=3, grade='paper',
             lat_deg=LAT_DEG):
    """Stamps (n,), f_b and omega_ib_b (n, 3) FRD, the true rph [rad] of a record at rest."""
    data = imu_sim.simulate_static_imu(imu_sim.Site(math.radians(lat_deg)),
                                       np.radians(rph_deg), duration_s, rate_hz,
                                       imu_errors.GRADES[grade], seed)
    t_ns = T0_NS + np.round(data.t_s * 1e9).astype(np.int64)
    return t_ns, data.f_b.copy(), data.omega_ib_b.copy(), data.rph_true[-1]


def align(t_ns, f_b, omega_ib_b, lat_deg=LAT_DEG, heading=None, **options):
    """Align as ``insalign align`` does (noise auto); returns (aligner, solutions)."""
    aligner = StaticAligner(align_options.alignment_config(dict(latitude_deg=lat_deg,
                                                                **options)))
    if heading is not None:
        aligner.set_heading(*heading)
    return aligner, aligner.add_samples(t_ns, f_b, omega_ib_b)


def warnings_of(solutions):
    return ' | '.join(solutions[-1].noise['noise_warnings'])


def assert_honest(solutions, rph_true, *causes):
    """Within 4 sigma (heading unknown allowed), and a warning naming each cause."""
    last = solutions[-1]
    error = np.abs(frames.wrap_to_pi(last.rph[0] - rph_true)) / last.rph_sd[0]
    tested = 3 if last.heading_known else 2
    assert np.all(error[:tested] < 4.0), (error, warnings_of(solutions))
    for cause in causes:
        assert cause in warnings_of(solutions), warnings_of(solutions)
    return last


@pytest.fixture(scope='module')
def record():
    return simulate()


def test_latitude_sign(record):
    t, f, w, rph = record
    _, solutions = align(t, f, w, lat_deg=-LAT_DEG)
    last = assert_honest(solutions, rph, 'the latitude sign', 'Earth-rate check')
    assert not last.heading_known  # a gyro z flip fits too: the heading is not confidently wrong


def test_latitude_in_radians(record):
    t, f, w, rph = record
    _, solutions = align(t, f, w, lat_deg=math.radians(LAT_DEG))
    assert_honest(solutions, rph, 'a latitude in radians')


def test_gyro_x_and_y_swapped_on_a_tilted_unit():
    # At level a swap of x and y is invisible to any rest check (it mirrors the horizontal
    # Earth rate, which stays a possible Earth rate); tilted, it breaks omega . up.
    t, f, w, rph = simulate(rph_deg=(20.0, -10.0, 30.0))
    _, solutions = align(t, f, w[:, [1, 0, 2]])
    last = assert_honest(solutions, rph, 'swapped / signs flipped')
    assert not last.heading_known


def test_gyro_scaled_by_eight_is_refused(record):
    t, f, w, _ = record
    aligner, solutions = align(t, f, 8.0 * w)
    assert solutions == []
    assert 'a gyro scale factor of 8' in aligner.last_error
    assert 'full-scale' in aligner.last_error


def test_gyro_z_only(record):
    t, f, w, rph = record
    w = w.copy()
    w[:, :2] = 0.0
    _, solutions = align(t, f, w)
    last = assert_honest(solutions, rph, 'gyro x, y are constant')
    assert not last.heading_known


def test_gyro_exactly_zero_is_refused_without_a_crash(record):
    t, f, w, _ = record
    aligner, solutions = align(t, f, np.zeros_like(w))
    assert solutions == []
    assert 'gyro x, y, z are constant (0, 0, 0)' in aligner.last_error


def test_gyro_exactly_zero_with_given_noise_is_heading_unknown(record):
    # noise given: constant data are legal (noise-free tests), but no crash and no heading.
    t, f, w, rph = record
    _, solutions = align(t, f, np.zeros_like(w), grade='paper')
    last = assert_honest(solutions, rph, 'gyro x, y, z are constant', 'Earth-rate check')
    assert not last.heading_known


def test_gyro_in_degrees_per_second_is_refused(record):
    t, f, w, _ = record
    aligner, solutions = align(t, f, np.degrees(w))
    assert solutions == []
    assert 'deg/s instead of rad/s' in aligner.last_error


def test_accelerometer_sign_flipped_is_refused(record):
    t, f, w, _ = record
    aligner, solutions = align(t, -f, w)
    assert solutions == []
    assert 'not specific force' in aligner.last_error


@pytest.mark.parametrize('offset_dph', [0.5 * 3600.0, 20.0])
def test_gyro_offset_beyond_the_prior(record, offset_dph):
    t, f, w, rph = record
    _, solutions = align(t, f, w + math.radians(offset_dph / 3600.0))
    last = assert_honest(solutions, rph, 'beyond the prior of the paper class')
    assert not last.heading_known


@pytest.mark.parametrize('kind', ['hold', 'linear'])
def test_resampled_to_one_kilohertz(kind):
    t, f, w, rph = simulate(duration_s=40.0)
    m = 10
    if kind == 'hold':
        f, w = np.repeat(f, m, axis=0), np.repeat(w, m, axis=0)
    else:
        x = np.arange((t.size - 1) * m + 1) / m
        f = np.stack([np.interp(x, np.arange(t.size), f[:, i]) for i in range(3)], -1)
        w = np.stack([np.interp(x, np.arange(t.size), w[:, i]) for i in range(3)], -1)
    t = T0_NS + np.arange(f.shape[0], dtype=np.int64) * 1_000_000
    aligner, solutions = align(t, f, w)
    assert aligner.true_rate.mode == kind and aligner.true_rate.factor == m
    assert_honest(solutions, rph, 'the noise is identified at the true rate')
    # The identified ARW is the sensor's (paper: 0.01 deg/sqrt(h)), not 1/sqrt(10) of it.
    arw = solutions[-1].noise['noise_identified']['gyro_arw_dpsh']
    assert 0.007 < arw < 0.014, arw


def test_heading_reference_as_enu_yaw_is_not_applied(record):
    t, f, w, rph = record
    _, solutions = align(t, f, w, heading=(math.radians(90.0 - 137.0), math.radians(0.1)))
    last = assert_honest(solutions, rph, 'an ENU yaw given as a heading', 'NOT applied')
    assert not last.heading_aided


def test_heading_reference_forced_is_applied(record):
    t, f, w, _ = record
    aligner, solutions = align(t, f, w, heading=(math.radians(-47.0), math.radians(0.1), None,
                                                 True))
    assert solutions[-1].heading_aided
    assert 'NOT applied' not in warnings_of(solutions)


def test_heading_reference_set_later_says_why_it_is_not_applied(record):
    t, f, w, _ = record
    aligner, _ = align(t[:3000], f[:3000], w[:3000])
    text = aligner.set_heading(math.radians(137.0 * 180.0 / math.pi) * math.pi / 180.0 / 57.3,
                               math.radians(0.1))
    assert 'NOT applied' in text and 'radians given as degrees' in text
    assert not aligner.heading_aided
    assert 'heading aiding started' in aligner.set_heading(math.radians(137.2),
                                                           math.radians(0.5))


def test_every_message_frozen_is_refused(record):
    t, f, w, _ = record
    aligner, solutions = align(t, np.broadcast_to(f[0], f.shape), np.broadcast_to(w[0], w.shape))
    assert solutions == []
    assert 'stale data' in aligner.last_error


def test_latitude_from_the_gyros_is_reported_and_honest(record):
    t, f, w, _ = record
    _, solutions = align(t, f, w)
    fields = solutions[-1].noise['earth_check']
    assert fields['earth_rate_resolved']
    error = fields['latitude_gyro_deg'] - LAT_DEG
    assert 0.0 < fields['latitude_gyro_sigma_deg'] < 0.5
    assert abs(error) < 4.0 * fields['latitude_gyro_sigma_deg']
    assert 'Earth-rate check' not in warnings_of(solutions)


def test_uncalibrated_mems_offset_is_not_blamed_on_the_latitude():
    # A consumer offset far above Earth rate: the gyros cannot resolve it; no Earth-rate claim.
    t, f, w, rph = simulate(grade='mems', seed=5)
    _, solutions = align(t, f, w + np.radians([0.05, -0.04, 0.03]))
    fields = solutions[-1].noise['earth_check']
    assert not fields['earth_rate_resolved']
    assert 'Earth-rate check' not in warnings_of(solutions)
    assert not solutions[-1].heading_known


def test_permutation_names():
    fits = earth_check._fitting_permutations(np.array([1.0, 2.0, 3.0]), np.array([0., 0, 1]),
                                             -3.0, 0.1)
    assert 'all signs flipped' in fits and '(+x, +y, -z)' in fits


def test_true_rate_is_chunk_invariant():
    rng = np.random.default_rng(11)
    x = np.repeat(rng.standard_normal((1, 300, 3)), 4, axis=1)
    t = np.arange(1200, dtype=np.int64) + 1
    bulk = resampling.TrueRate().filter(t, x, x)[0]
    single = resampling.TrueRate()
    pieces = [single.filter(t[k:k + 7], x[:, k:k + 7], x[:, k:k + 7])[0]
              for k in range(0, 1200, 7)]
    np.testing.assert_array_equal(bulk, np.concatenate(pieces))
    assert bulk.size == 300 + 150  # the first 200 pass as they are, then one in four


@pytest.mark.slow
def test_latitude_from_the_gyros_over_50_runs_of_600_s():
    """Paper grade at rest 600 s, no latitude given: latitude and heading honest over 50 runs."""
    from insalign_ros.core.studies.montecarlo import ratio_band
    lat_z, heading_z, sigma_ratio = [], [], []
    for seed in range(50):
        t, f, w, rph = simulate(duration_s=600.0, rate_hz=50.0, seed=100 + seed,
                                rph_deg=(1.0, -2.0, 7.2 * seed))
        aligner = StaticAligner(align_options.alignment_config({}, latitude_optional=True))
        last = aligner.add_samples(t, f, w)[-1]
        fields = last.noise['earth_check']
        lat_z.append((fields['latitude_gyro_deg'] - LAT_DEG) / fields['latitude_gyro_sigma_deg'])
        heading_z.append(frames.wrap_to_pi(last.rph[0, 2] - rph[2]) / last.rph_sd[0, 2])
        _, given = align(t, f, w)
        sigma_ratio.append(last.rph_sd[0, 2] / given[-1].rph_sd[0, 2])
    low, high = ratio_band(50)
    assert low < math.sqrt(np.mean(np.square(lat_z))) < high, lat_z
    assert math.sqrt(np.mean(np.square(heading_z))) < high, heading_z
    assert max(sigma_ratio) < 1.05, sigma_ratio
