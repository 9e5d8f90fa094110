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
"""Allan deviation and the IEEE-952 reading against closed forms and the simulator."""

import math

import numpy as np
import pytest

from insalign_ros.core.nav import imu_errors
from insalign_ros.core.noise import allan, allan_fit, allan_theory
from insalign_ros.core.sim.imu_sim import Disturbances, simulate_static_imu, Site

RATE_HZ = 100.0
DT = 1.0 / RATE_HZ
SITE = Site(math.radians(45.0))
RPH = [0.01, -0.02, 1.0]


def _axis(y, rate_hz=RATE_HZ):
    m = allan.cluster_sizes(y.size, rate_hz)
    tau_s, adev = allan.allan_deviation(y, rate_hz, m)
    return allan.fit_axis(tau_s, adev, y.size, rate_hz)


def _flicker(n, h_minus1, rate_hz, rng):
    """Flicker rate noise of one-sided PSD h_minus1 / f (FFT-shaped white noise)."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f_hz = np.fft.rfftfreq(n, 1.0 / rate_hz)
    spectrum[0] = 0.0
    spectrum[1:] *= np.sqrt(1.0 / f_hz[1:])
    # Unit white noise has one-sided PSD 2 / rate; the shaping makes it (2 / rate) / f.
    return np.fft.irfft(spectrum, n) * math.sqrt(h_minus1 * rate_hz / 2.0)


def _within_sigma(axis, theory_adev, k=3.0):
    """Every point of the curve within k of its 1-sigma of the closed form (log scale)."""
    rel = axis.adev_sigma / axis.adev
    return np.abs(np.log(axis.adev / theory_adev)) <= k * rel


# --- slopes where theory puts them ------------------------------------------------------

def test_white_noise_has_slope_minus_half():
    n_density = 1e-3
    y = n_density * math.sqrt(RATE_HZ) * np.random.default_rng(11).standard_normal(200_000)
    axis = _axis(y)
    well_determined = axis.tau_s * RATE_HZ <= y.size / 100  # >= 100 clusters
    assert np.all(np.abs(axis.slope[well_determined] + 0.5) < 0.1)
    assert np.mean(axis.slope[well_determined]) == pytest.approx(-0.5, abs=0.02)
    assert np.all(_within_sigma(axis, np.sqrt(allan_theory.white_avar(n_density, axis.tau_s))))
    assert axis.white_noise_resolved
    assert axis.white_noise == pytest.approx(n_density, rel=0.01)
    assert abs(axis.white_noise - n_density) < 3 * axis.white_noise_sigma
    assert axis.density_at_sample == pytest.approx(n_density, rel=0.01)
    assert axis.density_at_filter_period == pytest.approx(n_density, rel=0.05)
    # No floor and no random walk in white noise: the fit gives bounds, not figures.
    assert not axis.bias_instability_resolved
    assert not axis.rate_random_walk_resolved


def test_random_walk_has_slope_plus_half():
    k = 1e-5
    y = np.cumsum(k * math.sqrt(DT) * np.random.default_rng(12).standard_normal(200_000))
    axis = _axis(y)
    middle = (axis.tau_s >= 0.1) & (axis.tau_s * RATE_HZ <= y.size / 50)
    assert np.all(np.abs(axis.slope[middle] - 0.5) < 0.1)
    assert np.mean(axis.slope[middle]) == pytest.approx(0.5, abs=0.05)
    # The sampled walk's AVAR is q (2 m^2 + 1) / 6m: K^2 tau / 3 within 2 % from m = 5 on.
    continuous = axis.tau_s * RATE_HZ >= 5
    theory = np.sqrt(allan_theory.random_walk_avar(k, axis.tau_s))
    assert np.all(_within_sigma(axis, theory)[continuous])
    assert axis.rate_random_walk_resolved
    assert axis.rate_random_walk == pytest.approx(k, rel=0.1)
    assert not axis.white_noise_resolved


def test_flicker_noise_is_flat_at_0664_b():
    b = 2e-4
    h_minus1 = (b * allan.FLICKER_FLOOR) ** 2 / (2.0 * math.log(2.0))  # AVAR = 2 ln2 h
    axis = _axis(_flicker(200_000, h_minus1, 10.0, np.random.default_rng(13)), 10.0)
    middle = (axis.tau_s >= 1.0) & (axis.tau_s * 10.0 <= 200_000 / 50)  # >= 50 clusters
    assert np.all(np.abs(axis.slope[middle]) < allan_fit.FLAT_TOLERANCE)
    assert np.mean(axis.slope[middle]) == pytest.approx(0.0, abs=0.05)
    assert axis.bias_instability_resolved
    assert axis.bias_instability == pytest.approx(b, rel=0.1)


def test_white_flicker_and_random_walk_are_read_in_their_regions():
    rng = np.random.default_rng(14)
    rate, n = 10.0, 200_000
    n_density, b, k = 1e-3, 1.5e-4, 3.2e-6
    h_minus1 = (b * allan.FLICKER_FLOOR) ** 2 / (2.0 * math.log(2.0))
    y = (n_density * math.sqrt(rate) * rng.standard_normal(n) + _flicker(n, h_minus1, rate, rng)
         + np.cumsum(k * math.sqrt(1.0 / rate) * rng.standard_normal(n)))
    axis = _axis(y, rate)
    assert axis.white_noise_resolved and axis.bias_instability_resolved
    assert axis.white_noise == pytest.approx(n_density, rel=0.02)
    # The floor of the sum sits above 0.664 B where white noise and random walk still add.
    floor = math.sqrt((allan.FLICKER_FLOOR * b) ** 2 + 2.0 * n_density * k / math.sqrt(3.0))
    assert axis.bias_instability * allan.FLICKER_FLOOR == pytest.approx(floor, rel=0.15)
    # The +1/2 region starts near the end of the record: K is a bound there, and an honest one.
    assert axis.rate_random_walk >= k


# --- the closed forms of the simulator's processes ----------------------------------------

def test_gauss_markov_allan_variance_limits():
    sigma, big_t = 1e-5, 300.0
    k = sigma * math.sqrt(2.0 / big_t)
    assert allan_theory.gauss_markov_avar(sigma, big_t, 1e-3) == pytest.approx(
        k ** 2 * 1e-3 / 3.0, rel=1e-3)
    assert allan_theory.gauss_markov_avar(sigma, big_t, 3.0) == pytest.approx(
        k ** 2 * 3.0 / 3.0, rel=0.01)
    assert allan_theory.gauss_markov_avar(sigma, big_t, 1e3 * big_t) == pytest.approx(
        2.0 * sigma ** 2 * big_t / (1e3 * big_t), rel=1e-3)
    tau = np.logspace(-1, 4, 5001) * big_t
    adev = np.sqrt(allan_theory.gauss_markov_avar(sigma, big_t, tau))
    assert tau[np.argmax(adev)] / big_t == pytest.approx(1.89, abs=0.02)
    assert adev.max() / sigma == pytest.approx(0.62, abs=0.01)


def test_sampled_sinusoid_allan_variance():
    rng = np.random.default_rng(15)
    amplitude, f_hz = 0.5, 13.3
    t = np.arange(60_000) * DT
    y = amplitude * np.sin(2 * math.pi * f_hz * t + rng.uniform(0, 2 * math.pi))
    m = allan.cluster_sizes(y.size, RATE_HZ)
    tau_s, adev = allan.allan_deviation(y, RATE_HZ, m)
    theory = np.sqrt(allan_theory.sinusoid_avar(amplitude, f_hz, RATE_HZ, tau_s * RATE_HZ))
    short = tau_s <= 1.0
    assert adev[short] == pytest.approx(theory[short], rel=0.02, abs=1e-4)


def test_simulated_gauss_markov_bias_matches_theory():
    spec = imu_errors.GRADES['mems']
    data = simulate_static_imu(SITE, RPH, 3600.0, RATE_HZ, spec, 21)
    noise = allan.identify_noise(data.t_s, data.f_b, data.omega_ib_b)
    for axis in noise.gyro:
        theory = allan_theory.simulated_adev(spec.gyro_arw, spec.gyro_bias_instability,
                                             spec.bias_correlation_time_s, axis.tau_s)
        # With few clusters the estimate's distribution is far from normal in log: compare
        # where there are at least 20 (the white region, the floor and the rise to the peak).
        twenty = axis.tau_s * RATE_HZ <= data.t_s.size / 20
        assert np.all(_within_sigma(axis, theory)[twenty])


# --- the simulator's grades -----------------------------------------------------------------

@pytest.mark.parametrize('grade', sorted(imu_errors.GRADES))
def test_white_noise_of_every_grade_within_5_percent(grade):
    spec = imu_errors.GRADES[grade]
    data = simulate_static_imu(SITE, RPH, 600.0, RATE_HZ, spec, 22)
    noise = allan.identify_noise(data.t_s, data.f_b, data.omega_ib_b)
    for axes, density in ((noise.accel, spec.accel_vrw), (noise.gyro, spec.gyro_arw)):
        for axis in axes:
            assert axis.white_noise_resolved
            assert axis.white_noise == pytest.approx(density, rel=0.05)
            assert axis.density_at_sample == pytest.approx(density, rel=0.05)
            # 600 clusters at 1 s (2.9 % 1-sigma): the reported sigma must cover it.
            assert abs(axis.density_at_filter_period - density) \
                < 3.0 * axis.density_at_filter_period_sigma
    assert noise.rate_hz == pytest.approx(RATE_HZ)
    assert noise.duration_s == pytest.approx(600.0)
    assert noise.noise_class().name == grade


def _bias_instability_errors(grade, duration_s, seed):
    """(sensor, relative error or None if a bound, bound / reference) per axis."""
    spec = imu_errors.GRADES[grade]
    data = simulate_static_imu(SITE, RPH, duration_s, RATE_HZ, spec, seed)
    noise = allan.identify_noise(data.t_s, data.f_b, data.omega_ib_b)
    rows = []
    for sensor, axes, white, gm in (
            ('accel', noise.accel, spec.accel_vrw, spec.accel_bias_instability),
            ('gyro', noise.gyro, spec.gyro_arw, spec.gyro_bias_instability)):
        for axis in axes:
            reference = allan_theory.bias_instability_reference(
                white, gm, spec.bias_correlation_time_s, axis.tau_s)
            ratio = axis.bias_instability / reference
            rows.append((sensor, axis.bias_instability_resolved, ratio))
    return rows


def test_bias_instability_of_mems_within_30_percent_in_an_hour():
    # The MEMS floor (correlation time 300 s) sits near 100 s: an hour resolves it.
    for sensor, resolved, ratio in _bias_instability_errors('mems', 3600.0, 23):
        assert resolved, sensor
        assert ratio == pytest.approx(1.0, abs=0.3), sensor


@pytest.mark.slow
@pytest.mark.parametrize('grade', sorted(imu_errors.GRADES))
def test_bias_instability_on_a_three_hour_bag(grade):
    rows = _bias_instability_errors(grade, 10800.0, 24)
    for sensor, resolved, ratio in rows:
        has_floor = {'paper': False, 'navigation': sensor == 'accel',
                     'tactical': sensor == 'accel', 'mems': True}[grade]
        if has_floor:  # a floor inside the record: read within 30 %
            assert resolved, sensor
            assert ratio == pytest.approx(1.0, abs=0.3), sensor
        else:  # paper: no floor at all; navigation/tactical gyro: floor beyond ~1800 s
            assert not resolved, sensor
            assert ratio >= 0.7, sensor  # the bound does not claim less than is there


# --- data the identification was not designed for: vibration ------------------------------

def test_random_vibration_is_counted_at_the_filter_time_scales():
    spec = imu_errors.GRADES['paper']
    vib_a, vib_g = 0.2, math.radians(0.005)  # per-sample 1-sigma [m/s^2], [rad/s]
    data = simulate_static_imu(SITE, RPH, 600.0, RATE_HZ, spec, 25, Disturbances(
        vibration_accel_random_sd_mps2=vib_a, vibration_gyro_random_sd_radps=vib_g))
    noise = allan.identify_noise(data.t_s, data.f_b, data.omega_ib_b)
    for axes, density, vib in ((noise.accel, spec.accel_vrw, vib_a),
                               (noise.gyro, spec.gyro_arw, vib_g)):
        seen = math.hypot(density, vib * math.sqrt(DT))  # white per sample: adds to N
        assert seen > 3.0 * density
        for axis in axes:
            assert axis.density_at_sample == pytest.approx(seen, rel=0.05)
            assert abs(axis.density_at_filter_period - seen) \
                < 3.0 * axis.density_at_filter_period_sigma
            assert axis.white_noise == pytest.approx(seen, rel=0.05)


@pytest.mark.parametrize('f_hz', [25.0, 13.3])
def test_sinusoidal_vibration_is_counted_where_the_filter_sees_it(f_hz):
    spec = imu_errors.GRADES['paper']
    amplitude = 0.5  # [m/s^2]
    data = simulate_static_imu(SITE, RPH, 600.0, RATE_HZ, spec, 26, Disturbances(
        vibration_accel_amplitude_mps2=amplitude, vibration_frequency_hz=f_hz))
    noise = allan.identify_noise(data.t_s, data.f_b, data.omega_ib_b)
    n = spec.accel_vrw
    at_sample = math.sqrt(n ** 2 + allan_theory.sinusoid_avar(amplitude, f_hz, RATE_HZ, 1) * DT)
    at_filter = math.sqrt(n ** 2 + allan_theory.sinusoid_avar(amplitude, f_hz, RATE_HZ, 100))
    assert at_sample > 10 * n
    for axis in noise.accel:
        assert axis.density_at_sample == pytest.approx(at_sample, rel=0.05)
        assert abs(axis.density_at_filter_period - at_filter) \
            < 3.0 * axis.density_at_filter_period_sigma
    for axis in noise.gyro:  # linear vibration leaves the gyros alone
        assert axis.density_at_sample == pytest.approx(spec.gyro_arw, rel=0.05)


# --- bad input ----------------------------------------------------------------------------

def _record(n=6000, rate_hz=RATE_HZ, seed=27):
    rng = np.random.default_rng(seed)
    return np.arange(n) / rate_hz, rng.standard_normal((n, 3)), 1e-3 * rng.standard_normal((n, 3))


def test_too_short_says_how_long_is_needed():
    t, f, w = _record(3000)
    with pytest.raises(ValueError, match='lasts 30.0 s; .* at least 60 s'):
        allan.identify_noise(t, f, w)
    with pytest.raises(ValueError, match='at least 100 samples'):
        allan.identify_noise(t[:50], f[:50], w[:50])


def test_gaps_and_disorder_are_refused():
    t, f, w = _record()
    gapped = t.copy()
    gapped[3000:] += 5.0
    with pytest.raises(ValueError, match='gaps .* uniform sampling'):
        allan.identify_noise(gapped, f, w)
    shuffled = t.copy()
    shuffled[[10, 11]] = shuffled[[11, 10]]
    with pytest.raises(ValueError, match='strictly increasing'):
        allan.identify_noise(shuffled, f, w)


def test_shapes_values_and_constant_channels_are_refused():
    t, f, w = _record()
    with pytest.raises(ValueError, match=r'`f_b` must have shape \(6000, 3\)'):
        allan.identify_noise(t, f[:, :2], w)
    w_nan = w.copy()
    w_nan[5, 1] = math.nan
    with pytest.raises(ValueError, match='`omega_b` holds non-finite'):
        allan.identify_noise(t, f, w_nan)
    w_const = w.copy()
    w_const[:, 2] = 7.3e-5
    with pytest.raises(ValueError, match='`omega_b` axis 2: the signal is constant'):
        allan.identify_noise(t, f, w_const)
    with pytest.raises(ValueError, match='filter_period_s'):
        allan.identify_noise(t, f, w, filter_period_s=20.0)


def test_small_gaps_are_tolerated():
    t, f, w = _record()
    dropped = np.delete(np.arange(t.size), [100, 2000, 4000])
    noise = allan.identify_noise(t[dropped], f[dropped], w[dropped])
    assert noise.rate_hz == pytest.approx(RATE_HZ)
    assert noise.samples == t.size - 3
