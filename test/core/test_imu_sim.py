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
"""The simulated IMU against closed forms and its configured statistics (ROS-free)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from insalign_ros.core.nav import earth, frames, imu_errors, units
from insalign_ros.core.sim.imu_sim import (Disturbances, simulate_static_imu, Site,
                                           StaticImuSimulator)
from insalign_ros.options import sim as sim_config

D = math.radians
LAT = D(45.0)
SITE = Site(LAT, D(7.0), 250.0)
PAPER = imu_errors.grade('paper')
NO_BIAS = dataclasses.replace(PAPER, accel_bias_sd=0.0, gyro_bias_sd=0.0)
PERFECT = imu_errors.ImuErrorSpec(0.0, 0.0, 0.0, 0.0)
G = earth.normal_gravity(LAT, 250.0)
W = earth.OMEGA_IE


def c_nb_hand(roll, pitch, heading):
    """C_nb = Rz(heading) Ry(pitch) Rx(roll), written out by hand [rad]."""
    cr, sr, cp, sp, ch, sh = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(heading), math.sin(heading))
    rz = np.array([[ch, -sh, 0], [sh, ch, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def closed_form_frd(roll, pitch, heading):
    """Specific force [m/s^2] and Earth rate [rad/s] in FRD: C_bn (0, 0, -g), C_bn w_ie_n."""
    C_bn = c_nb_hand(roll, pitch, heading).T
    omega_n = W * np.array([math.cos(LAT), 0.0, -math.sin(LAT)])
    return C_bn @ np.array([0.0, 0.0, -G]), C_bn @ omega_n


# Literal values for the level and upside-down cases (FRD).
ATTITUDES = [
    ('level north', (0, 0, 0), (0, 0, -G), (W * math.cos(LAT), 0, -W * math.sin(LAT))),
    ('level east', (0, 0, 90), (0, 0, -G), (0, -W * math.cos(LAT), -W * math.sin(LAT))),
    ('level 137', (0, 0, 137), (0, 0, -G),
     (W * math.cos(LAT) * math.cos(D(137)), -W * math.cos(LAT) * math.sin(D(137)),
      -W * math.sin(LAT))),
    ('tilted', (10, -5, 30), None, None),
    ('upside down', (180, 0, 0), (0, 0, G), (W * math.cos(LAT), 0, W * math.sin(LAT))),
]


@pytest.mark.parametrize('name,rph_deg,f_literal,w_literal', ATTITUDES,
                         ids=[a[0] for a in ATTITUDES])
@pytest.mark.parametrize('spec', [NO_BIAS, PAPER], ids=['no bias', 'paper'])
def test_mean_matches_closed_form(name, rph_deg, f_literal, w_literal, spec):
    rph = np.radians(rph_deg)
    data = simulate_static_imu(SITE, rph, 600.0, 100.0, spec, 11)
    f_expected, w_expected = closed_form_frd(*rph)
    if f_literal is not None:
        np.testing.assert_allclose(f_expected, f_literal, atol=1e-12)
        np.testing.assert_allclose(w_expected, w_literal, atol=1e-18)
    n = len(data.t_s)
    k = 5.0
    f_bound = k * math.sqrt(spec.accel_bias_sd ** 2 + data.accel_noise_sd ** 2 / n)
    w_bound = k * math.sqrt(spec.gyro_bias_sd ** 2 + data.gyro_noise_sd ** 2 / n)
    np.testing.assert_array_less(np.abs(data.f_b.mean(axis=0) - f_expected), f_bound)
    np.testing.assert_array_less(np.abs(data.omega_ib_b.mean(axis=0) - w_expected), w_bound)
    # Remove the drawn bias: what is left is white noise only.
    f_res = (data.f_b - data.accel_bias_b).mean(axis=0) - f_expected
    np.testing.assert_array_less(np.abs(f_res), k * data.accel_noise_sd / math.sqrt(n))
    w_res = (data.omega_ib_b - data.gyro_bias_b).mean(axis=0) - w_expected
    np.testing.assert_array_less(np.abs(w_res), k * data.gyro_noise_sd / math.sqrt(n))


def test_level_reads_plus_g_on_flu_z():
    data = simulate_static_imu(SITE, [0.0, 0.0, D(137)], 10.0, 100.0, PERFECT, 0)
    f_flu = frames.flu_from_frd(data.f_b)
    np.testing.assert_allclose(f_flu, np.tile([0.0, 0.0, G], (1000, 1)), atol=1e-12)
    # In the REP-145 frames, the reading is the ENU gravity reaction (0, 0, +g) in FLU.
    rot_enu_flu = frames.rot_enu_flu_from_rot_nb(data.rot_nb_true[0])
    np.testing.assert_allclose(rot_enu_flu.apply(f_flu[0]), [0.0, 0.0, G], atol=1e-12)


def overlapping_adev(x, m):
    """Overlapping Allan deviation of rate samples x (n,) at cluster size m samples."""
    c = np.concatenate([[0.0], np.cumsum(x)])
    avg = (c[m:] - c[:-m]) / m
    d = avg[m:] - avg[:-m]
    return math.sqrt(0.5 * np.mean(d ** 2))


def test_allan_deviation_at_one_second_matches_vrw_arw():
    rate = 100.0
    data = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 3000.0, rate, PAPER, 5)
    for axis in range(3):
        a = overlapping_adev(data.f_b[:, axis], int(rate))
        g = overlapping_adev(data.omega_ib_b[:, axis], int(rate))
        # White noise: sigma_A(tau) = N / sqrt(tau); tau = 1 s gives N in SI units.
        assert a == pytest.approx(PAPER.accel_vrw, rel=0.10)
        assert g == pytest.approx(PAPER.gyro_arw, rel=0.10)
    # Per-sample sigma is N sqrt(rate).
    assert data.f_b[:, 0].std() == pytest.approx(PAPER.accel_vrw * math.sqrt(rate), rel=0.02)
    assert data.accel_noise_sd == pytest.approx(0.06 / 60.0 * 10.0)


def test_bias_draws_have_the_configured_spread():
    spec = dataclasses.replace(PAPER, accel_vrw=0.0, gyro_arw=0.0)
    runs = 400
    data = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 0.01, 100.0, spec, 2024, runs=runs)
    f_true, w_true = closed_form_frd(0.0, 0.0, 0.0)
    accel_bias = data.f_b[:, 0, :] - f_true
    gyro_bias = data.omega_ib_b[:, 0, :] - w_true
    np.testing.assert_allclose(accel_bias, data.accel_bias_b[:, 0, :], atol=1e-12)
    np.testing.assert_allclose(gyro_bias, data.gyro_bias_b[:, 0, :], atol=1e-17)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], runs - 1) / (runs - 1)
    for draws, sd in ((accel_bias, spec.accel_bias_sd), (gyro_bias, spec.gyro_bias_sd)):
        ratio = draws.var(axis=0, ddof=1) / sd ** 2
        assert np.all((lo < ratio) & (ratio < hi)), ratio
        np.testing.assert_array_less(np.abs(draws.mean(axis=0)), 4.0 * sd / math.sqrt(runs))
    assert spec.accel_bias_sd == pytest.approx(100e-6 * 9.80665)
    assert spec.gyro_bias_sd == pytest.approx(0.01 * math.pi / 180 / 3600)


def test_seeds():
    a = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 5.0, 100.0, PAPER, 3)
    b = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 5.0, 100.0, PAPER, 3)
    c = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 5.0, 100.0, PAPER, 4)
    np.testing.assert_array_equal(a.f_b, b.f_b)
    np.testing.assert_array_equal(a.omega_ib_b, b.omega_ib_b)
    assert not np.array_equal(a.f_b, c.f_b)


def test_gauss_markov_is_stationary():
    sd = 50.0 * units.MICRO_G
    tau = 5.0
    spec = imu_errors.ImuErrorSpec(0.0, 0.0, 0.0, 0.0, accel_bias_instability=sd,
                                   gyro_bias_instability=0.1 * units.DEG_PER_HOUR,
                                   bias_correlation_time_s=tau)
    runs, rate = 400, 10.0
    data = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 60.0, rate, spec, 9, runs=runs)
    bias = data.accel_bias_b[..., 0]  # (runs, n)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], runs - 1) / (runs - 1)
    for k in (0, 300, 599):
        assert lo < bias[:, k].var(ddof=1) / sd ** 2 < hi
    lag = int(tau * rate)
    rho = np.mean([np.corrcoef(bias[:, k], bias[:, k + lag])[0, 1] for k in (0, 200, 500)])
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)
    gyro = data.gyro_bias_b[..., 2]
    assert lo < gyro[:, 100].var(ddof=1) / (0.1 * units.DEG_PER_HOUR) ** 2 < hi


def test_streaming_equals_offline_for_any_blocks():
    spec = imu_errors.grade('tactical')
    dist = Disturbances(sway_amplitude_rad=(D(1.0), D(0.5), D(2.0)), sway_frequency_hz=0.2,
                        vibration_accel_random_sd_mps2=0.01)
    offline = simulate_static_imu(SITE, [0.1, -0.05, 2.0], 10.0, 100.0, spec, 77, dist)
    sim = StaticImuSimulator(SITE, [0.1, -0.05, 2.0], 100.0, spec, 77, dist)
    blocks = [sim.next_block(n) for n in (1, 0, 13, 486, 500)]
    for name in ('t_s', 'f_b', 'omega_ib_b', 'rph_true', 'accel_bias_b', 'gyro_bias_b'):
        streamed = np.concatenate([getattr(b, name) for b in blocks])
        np.testing.assert_allclose(streamed, getattr(offline, name), rtol=0, atol=1e-15,
                                   err_msg=name)
    assert [b.first_index for b in blocks] == [0, 1, 1, 14, 500]
    assert sim.samples_done == 1000 and sim.t_next_s == pytest.approx(10.0)


def test_disturbance_does_not_change_noise_realization():
    quiet = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 2.0, 100.0, PAPER, 5)
    shaken = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 2.0, 100.0, PAPER, 5,
                                 Disturbances(vibration_gyro_random_sd_radps=0.01))
    np.testing.assert_array_equal(quiet.f_b, shaken.f_b)
    assert not np.array_equal(quiet.omega_ib_b, shaken.omega_ib_b)


def test_reconfigure_continues_time_and_errors():
    sim = StaticImuSimulator(SITE, [0.0, 0.0, 0.0], 100.0, PAPER, 1)
    a = sim.next_block(100)
    sim.reconfigure(rph_rad=[0.0, 0.0, D(90.0)], rate_hz=50.0)
    b = sim.next_block(50)
    assert b.t_s[0] == pytest.approx(1.0) and b.t_s[-1] == pytest.approx(1.98)
    np.testing.assert_array_equal(a.accel_bias_b[-1], b.accel_bias_b[0])
    _, w_east = closed_form_frd(0.0, 0.0, D(90.0))
    assert (b.omega_ib_b - b.gyro_bias_b).mean(axis=0)[1] == pytest.approx(
        w_east[1], abs=5 * b.gyro_noise_sd / math.sqrt(50))
    with pytest.raises(ValueError, match='latitude'):
        sim.reconfigure(site=Site(D(95.0)), rate_hz=10.0)
    assert sim.rate_hz == 50.0  # nothing changed


def test_sway_amplitude_and_rates_consistent_with_attitude():
    amp = np.radians([2.0, 1.0, 3.0])
    freq, rate = 0.1, 200.0
    data = simulate_static_imu(SITE, [0.0, 0.0, D(40.0)], 10.0, rate, PERFECT, 0,
                               Disturbances(sway_amplitude_rad=tuple(amp),
                                            sway_frequency_hz=freq))
    excursion = data.rph_true - np.array([0.0, 0.0, D(40.0)])
    np.testing.assert_allclose(np.abs(excursion).max(axis=0), amp, rtol=1e-3)
    rot_nb = data.rot_nb_true
    omega_ie_b = rot_nb.inv().apply(earth.omega_ie_n(LAT))
    omega_nb_b = data.omega_ib_b - omega_ie_b
    # Attitude increments over one sample: C_nb[k+1] = C_nb[k] exp([theta x]), theta ~
    # midpoint rate * dt.
    theta = (rot_nb[:-1].inv() * rot_nb[1:]).as_rotvec() * rate
    mid = 0.5 * (omega_nb_b[:-1] + omega_nb_b[1:])
    peak = np.abs(mid).max()
    assert peak > 2 * math.pi * freq * amp.min() * 0.5
    np.testing.assert_allclose(theta, mid, atol=1e-4 * peak)
    # Specific force follows the moving attitude: its magnitude stays g.
    np.testing.assert_allclose(np.linalg.norm(data.f_b, axis=1), G, rtol=1e-12)


def test_random_rocking_rms_band_and_streaming():
    """A parked vehicle's rocking: the RMS asked for, in its band, the same in any blocks."""
    from scipy import signal
    sd = np.radians([0.01, 0.02, 0.003])
    dist = Disturbances(rocking_sd_rad=tuple(sd), rocking_band_hz=(0.8, 3.0), rocking_seed=4)
    assert dist.moves_attitude
    rate = 100.0
    data = simulate_static_imu(SITE, [0.0, 0.0, D(40.0)], 600.0, rate, PERFECT, 0, dist)
    excursion = data.rph_true - np.array([0.0, 0.0, D(40.0)])
    # 16 components of random frequency: the RMS over 600 s within 15 % of the figure.
    np.testing.assert_allclose(excursion.std(axis=0), sd, rtol=0.15)
    freq, psd = signal.welch(excursion[:, 1], fs=rate, nperseg=4096)
    in_band = (freq >= 0.75) & (freq <= 3.05)
    assert psd[in_band].sum() > 0.99 * psd.sum()
    sim = StaticImuSimulator(SITE, [0.0, 0.0, D(40.0)], rate, PERFECT, 0, dist)
    blocks = [sim.next_block(n) for n in (333, 1, 666)]
    whole = StaticImuSimulator(SITE, [0.0, 0.0, D(40.0)], rate, PERFECT, 0, dist).next_block(1000)
    np.testing.assert_allclose(np.concatenate([b.rph_true for b in blocks]), whole.rph_true,
                               rtol=0, atol=1e-15)
    other = Disturbances(rocking_sd_rad=tuple(sd), rocking_seed=5)
    assert not np.allclose(
        simulate_static_imu(SITE, [0.0, 0.0, D(40.0)], 5.0, rate, PERFECT, 0, other).rph_true,
        data.rph_true[:500])
    with pytest.raises(ValueError, match='rocking_band_hz'):
        Disturbances(rocking_sd_rad=tuple(sd), rocking_band_hz=(3.0, 1.0)).validate()
    with pytest.raises(ValueError, match='rocking_sd_rad'):
        Disturbances(rocking_sd_rad=(-1e-3, 0.0, 0.0)).validate()


def test_vibration_amplitudes():
    rate = 200.0
    dist = Disturbances(vibration_frequency_hz=25.0, vibration_accel_amplitude_mps2=0.2,
                        vibration_accel_random_sd_mps2=0.05,
                        vibration_gyro_random_sd_radps=0.01)
    data = simulate_static_imu(SITE, [0.0, 0.0, 0.0], 20.0, rate, PERFECT, 3, dist)
    f_true, _ = closed_form_frd(0.0, 0.0, 0.0)
    var = (data.f_b - f_true).var(axis=0)
    np.testing.assert_allclose(var, 0.2 ** 2 / 2 + 0.05 ** 2, rtol=0.05)
    assert data.omega_ib_b.std(axis=0) == pytest.approx(np.full(3, 0.01), rel=0.05)


@pytest.mark.parametrize('kwargs,match', [
    ({'rate_hz': -100.0}, 'rate_hz'),
    ({'rate_hz': float('nan')}, 'rate_hz'),
    ({'duration_s': -1.0}, 'duration_s'),
    ({'site': Site(D(95.0))}, 'latitude'),
    ({'site': Site(float('nan'))}, 'latitude'),
    ({'rph_rad': [0.0, D(90.0), 0.0]}, 'pitch'),
    ({'rph_rad': [float('nan'), 0.0, 0.0]}, 'rph_rad'),
    ({'spec': dataclasses.replace(PAPER, gyro_arw=-1.0)}, 'gyro_arw'),
    ({'spec': dataclasses.replace(PAPER, accel_vrw=float('nan'))}, 'accel_vrw'),
    ({'disturbances': Disturbances(sway_frequency_hz=0.0)}, 'frequenc'),
    ({'disturbances': Disturbances(vibration_accel_amplitude_mps2=-1.0)}, 'vibration'),
    ({'runs': 0}, 'runs'),
])
def test_validation_errors(kwargs, match):
    args = {'site': SITE, 'rph_rad': [0.0, 0.0, 0.0], 'duration_s': 1.0, 'rate_hz': 100.0,
            'spec': PAPER, 'rng': 0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate_static_imu(**args)


def test_grades_are_honest_and_complete():
    assert {'paper', 'navigation', 'tactical', 'mems'} <= set(imu_errors.GRADES)
    for spec in imu_errors.GRADES.values():
        spec.validate()
    # Better grades have smaller errors, figure by figure.
    order = ['navigation', 'tactical', 'mems']
    for field in ('accel_bias_sd', 'gyro_bias_sd', 'gyro_arw'):
        values = [getattr(imu_errors.grade(name), field) for name in order]
        assert values == sorted(values), field
    with pytest.raises(ValueError, match='grade'):
        imu_errors.grade('consumer')


# ------------------------------------------------------------------ sim_config (ROS-free)
def test_config_maps_options_to_si():
    config = sim_config.SimConfig(
        'cli', latitude_deg=30.0, heading_deg=137.0, accel_bias_ug=50.0, gyro_arw_dpsh=0.02,
        sway_roll_deg=2.0, vibration_gyro_random_dps=0.5).validate()
    assert config.site().latitude_rad == pytest.approx(D(30.0))
    np.testing.assert_allclose(config.rph_rad(), [0.0, 0.0, D(137.0)])
    spec = config.spec()
    assert spec.accel_bias_sd == pytest.approx(50.0 * units.MICRO_G)
    assert spec.gyro_arw == pytest.approx(0.02 * units.DEG_PER_SQRT_HOUR)
    assert spec.gyro_bias_sd == PAPER.gyro_bias_sd  # not overridden: the grade's figure
    assert config.disturbances().sway_amplitude_rad[0] == pytest.approx(D(2.0))
    assert config.disturbances().vibration_gyro_random_sd_radps == pytest.approx(D(0.5))
    assert config.error_figures()['gyro_bias_dph'] == pytest.approx(0.01)
    truth = config.truth_config(config.simulator())
    assert truth['grade'] == 'paper' and truth['attitude']['heading_deg'] == 137.0
    assert len(truth['turn_on_bias_flu']['accel_mps2']) == 3


@pytest.mark.parametrize('values,message', [
    ({'rate_hz': -5.0}, '`rate_hz` must be within (0, 10000] Hz, got -5'),
    ({'rate_hz': 0.0}, '`rate_hz` must be within (0, 10000] Hz, got 0'),
    ({'latitude_deg': 95.0}, '`latitude_deg` must be within [-90, 90] deg, got 95'),
    ({'latitude_deg': float('nan')}, '`latitude_deg` must be a finite number'),
    ({'pitch_deg': 90.0}, '`pitch_deg` must be within (-90, 90) deg'),
    ({'grade': 'consumer'}, '`grade` must be one of'),
    ({'seed': 1.5}, '`seed` must be an integer'),
    ({'accel_bias_ug': -1.0}, '`accel_bias_ug` must be within'),
    ({'frame_id': ''}, '`frame_id` must be a non-empty name'),
])
def test_config_rejects_bad_values(values, message):
    with pytest.raises(sim_config.ConfigError) as info:
        sim_config.SimConfig('cli', **values)
    assert str(info.value).startswith(message)


def test_config_targets_and_stamps():
    node = sim_config.SimConfig('node')
    assert node.duration_s == 0.0 and node.time_scale == 1.0
    with pytest.raises(sim_config.ConfigError, match='unknown'):
        sim_config.SimConfig('cli', time_scale=2.0)
    config = sim_config.SimConfig('cli', rate_hz=300.0)
    stamps = config.stamps_ns(0, 4)
    np.testing.assert_array_equal(stamps - stamps[0], [0, 3333333, 6666667, 10000000])
    assert stamps[0] == 1_700_000_000 * 10 ** 9


def test_node_yaml_matches_options():
    yaml = pytest.importorskip('yaml')
    import pathlib
    path = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'imu_sim.yaml'
    params = yaml.safe_load(path.read_text())['imu_sim']['ros__parameters']
    node_options = {o.name: o for o in sim_config.OPTIONS if o.in_node}
    set_in_yaml = {name for name, o in node_options.items() if o.default is not None}
    assert set(params) == set_in_yaml
    for name, value in params.items():
        assert value == node_options[name].default_for('node'), name
        assert type(value) is node_options[name].kind, name


def test_rotation_helpers_agree():
    # StaticImuData.rot_nb_true is the attitude the frames module builds.
    data = simulate_static_imu(SITE, [D(10.0), D(-5.0), D(30.0)], 0.05, 100.0, PERFECT, 0)
    expected = Rotation.from_matrix(c_nb_hand(D(10.0), D(-5.0), D(30.0)))
    assert (data.rot_nb_true[0] * expected.inv()).magnitude() < 1e-12


def test_config_is_a_frozen_dataclass_with_one_field_per_option():
    import dataclasses
    names = [f.name for f in dataclasses.fields(sim_config.SimConfig)]
    assert names == ['target'] + [o.name for o in sim_config.OPTIONS]
    config = sim_config.SimConfig('cli', seed=7)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.seed = 8
    assert config.time_scale is None and sim_config.SimConfig('node').topic is None
    changed = config.replace(rate_hz=200.0)
    assert changed.rate_hz == 200.0 and changed.seed == 7 and config.rate_hz == 100.0
    assert changed.as_dict() == {**config.as_dict(), 'rate_hz': 200.0}
    with pytest.raises(sim_config.ConfigError, match='rate_hz'):
        config.replace(rate_hz=-1.0)
