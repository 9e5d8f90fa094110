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
The Monte Carlo study: shapes, determinism, chi-square consistency, figures and the CLI.

A consistent filter puts RMS error / mean sigma over R runs inside the chi-square band
``sqrt(chi2.ppf([0.025, 0.975], R) / R)`` 95 % of the time. The studies here are seeded, so
each assertion is deterministic; the slow suite adds 400 pooled runs per case, whose band is
narrow enough (about 0.88-1.12 at a 95 % family-wise level) to catch a 15 % miscalibration
that a single 25-run batch cannot.
"""

import contextlib
import io
import math
import re

import numpy as np
import pytest

from insalign_ros.core.studies import montecarlo as mc

SMALL = {'runs': 10, 'duration_s': 150.0, 'seed': 4}


@pytest.fixture(scope='module')
def small():
    """Case 1 and case 2 of one small seeded study (about a second each)."""
    return {case: mc.run_study(case, **SMALL) for case in (1, 2)}


def test_bands():
    low, high = mc.ratio_band(25)
    assert low == pytest.approx(0.724, abs=1e-3)
    assert high == pytest.approx(1.275, abs=1e-3)
    low, high = mc.nees_band(25, 3)
    assert (low, high) == pytest.approx((2.118, 4.034), abs=1e-3)


def test_shapes_and_times(small):
    for case, res in small.items():
        steps = 151  # the initial state plus one step per filter period
        assert res.case == case and res.runs == 10
        np.testing.assert_allclose(res.t_s, np.arange(steps, dtype=float), atol=1e-9)
        for name in ('rph', 'rph_error', 'rph_sd', 'velocity_n', 'accel_bias_n',
                     'accel_bias_n_sd', 'gyro_drift_n', 'gyro_drift_n_sd'):
            assert getattr(res, name).shape == (10, steps, 3), name
            assert np.all(np.isfinite(getattr(res, name))), name
        assert res.attitude_nees.shape == res.nis.shape == (10, steps)
        assert res.accel_bias_n_true.shape == res.gyro_drift_n_true.shape == (10, 3)
        assert res.nis_dof == (3 if case == 1 else 4)
        assert res.rejected_steps == 0
        assert [row.t_s for row in res.statistics() if row.quantity == 'roll'] == [
            10.0, 30.0, 60.0, 120.0]


def test_initial_state_is_the_drawn_error(small):
    """At t = 0 the attitude error is the N(0, 1 deg) draw and its sigma is P0's."""
    res = small[1]
    # Euler-angle sigmas at the (1 deg off) estimated attitude: P0 to first order.
    np.testing.assert_allclose(res.rph_sd[:, 0], math.radians(1.0), rtol=2e-3)
    assert 0.2 < np.sqrt(np.mean(res.rph_error[:, 0] ** 2)) / math.radians(1.0) < 2.0
    np.testing.assert_allclose(res.accel_bias_n[:, 0], 0.0)


def test_cases_share_the_truth_and_seed_is_deterministic(small):
    np.testing.assert_array_equal(small[1].accel_bias_n_true, small[2].accel_bias_n_true)
    np.testing.assert_array_equal(small[1].rph_error[:, 0, :2], small[2].rph_error[:, 0, :2])
    again = mc.run_study(2, runs=10, duration_s=20.0, seed=4)
    np.testing.assert_array_equal(again.rph[:, :21], small[2].rph[:, :21])
    other = mc.run_study(2, runs=10, duration_s=20.0, seed=5)
    assert not np.array_equal(other.rph[:, 5], small[2].rph[:, 5])


def test_heading_aiding_and_the_down_bias(small):
    """Case 2 holds heading near the reference; B_D converges in both cases (Figs. 5-7)."""
    h1, h2 = small[1].rph_sd[:, -1, 2], small[2].rph_sd[:, -1, 2]
    assert np.all(h2 < 0.01 * math.pi / 180.0 * 2.0) and np.all(h1 > 10.0 * h2)
    for res in small.values():
        assert np.mean(res.accel_bias_n_sd[:, -1, 2]) < 0.15 * np.mean(
            res.accel_bias_n_sd[:, 0, 2])


@pytest.mark.parametrize('case', [1, 2])
def test_small_study_is_consistent(small, case):
    res = small[case]
    for row in res.statistics(times=(60.0, 150.0)):
        assert row.consistent, (row.quantity, row.t_s, row.ratio, row.low, row.high)
    for stat in res.nees_statistics(times=(60.0, 150.0)):
        assert stat.consistent, (stat.t_s, stat.mean, stat.low, stat.high)


def test_still_body_makes_the_filter_pessimistic():
    """
    Without the rest motion the filter is pessimistic.

    The ZUPT noise the filter assumes is absent: early tilt errors are well below the filter's
    sigma (the reason the study moves the body).
    """
    res = mc.run_study(1, runs=30, duration_s=10.0, seed=3, rest_motion=False)
    assert res.rest_motion_sd_mps == 0.0
    row = res.statistics(times=(10.0,), quantities=('roll',))[0]
    assert row.ratio < 0.8


def test_invalid_arguments():
    with pytest.raises(ValueError, match='`case`'):
        mc.run_study(3, runs=4, duration_s=5.0)
    with pytest.raises(ValueError, match='`runs`'):
        mc.run_study(1, runs=1, duration_s=5.0)
    with pytest.raises(ValueError, match='`rate_hz`'):
        mc.run_study(1, runs=4, duration_s=5.0, rate_hz=33.3)
    with pytest.raises(ValueError, match='`duration_s`'):
        mc.run_study(1, runs=4, duration_s=0.5)
    with pytest.raises(ValueError, match='`heading_model`'):
        mc.run_study(2, runs=4, duration_s=5.0, heading_model='pink')
    res = mc.run_study(1, runs=4, duration_s=5.0)
    with pytest.raises(ValueError, match='`t_s`'):
        res.index_at(2.5)


@pytest.fixture(scope='module')
def cli_run(tmp_path_factory):
    """
    Run ``insalign montecarlo --plots --table`` once (the figures cost ~2.5 s per set).

    Returns the exit code, stdout, stderr, the table path and the figures directory.
    """
    from insalign_ros.cli.main import main
    root = tmp_path_factory.mktemp('montecarlo_cli')
    table, figs = root / 'out' / 'table.md', root / 'figs'
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(['montecarlo', '--runs', '4', '--duration', '12', '--case', '2', '1',
                     '--plots', str(figs), '--table', str(table), '--seed', '7'])
    return code, out.getvalue(), err.getvalue(), table, figs


def test_figures_are_png(cli_run, small, tmp_path):
    from insalign_ros.reporting import plots
    _, out, _, _, figs = cli_run
    # every figure, in order (write_figures' paths, as the table links them)
    assert re.findall(r'\(\.\./figs/(fig\w+\.png)\)', out) == list(plots.FIGURES)
    for name in plots.FIGURES:
        with open(figs / name, 'rb') as stream:
            head = stream.read(24)
        assert head[:8] == b'\x89PNG\r\n\x1a\n', name
        width, height = int.from_bytes(head[16:20], 'big'), int.from_bytes(head[20:24], 'big')
        assert width >= 1000 and height >= 400, (name, width, height)
    (tmp_path / 'one').mkdir()
    one = plots.fig5_heading_error([small[2]], tmp_path / 'one')  # a single case works too
    assert one.endswith('fig5_heading_error.png')
    assert (tmp_path / 'one' / 'fig5_heading_error.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_cli(cli_run):
    code, out, err, table, figs = cli_run
    assert code == 0
    assert '| roll [deg] | 10 |' in out and 'case 1 RMS' in out and 'case 2 RMS' in out
    assert 'insalign montecarlo: case 1' in err
    assert table.read_text(encoding='utf-8') == out
    from insalign_ros.reporting.plots import FIGURES
    assert sorted(p.name for p in figs.iterdir()) == sorted(FIGURES)
    assert '(../figs/fig4_roll_pitch_error.png)' in out


@pytest.mark.parametrize('argv, message', [
    (['--runs', '1'], '--runs'), (['--duration', 'nan'], '--duration'),
    (['--latitude-deg', '95'], '--latitude-deg'), (['--heading-sigma-deg', '0'], '--heading')])
def test_cli_errors(capsys, argv, message):
    from insalign_ros.cli.main import main
    assert main(['montecarlo', '--quiet'] + argv) == 2
    out, err = capsys.readouterr()
    assert out == '' and len(err.strip().splitlines()) == 1 and message in err


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_paper_study_is_consistent():
    """The committed study: 25 runs x 600 s x both cases, every check inside its band."""
    for case in (1, 2):
        res = mc.run_study(case, runs=25, duration_s=600.0, seed=mc.DEFAULT_SEED)
        rows = res.statistics()
        assert len(rows) == 24
        for row in rows:
            assert row.consistent, (case, row.quantity, row.t_s, row.ratio)
        for stat in res.nees_statistics():
            assert stat.consistent, (case, stat.t_s, stat.mean)


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize('case', [1, 2])
def test_pooled_400_runs_are_consistent(case):
    """4 x 100 runs pooled: RMS / sigma within a 95 % family-wise band over all 24 checks."""
    studies = [mc.run_study(case, runs=100, duration_s=600.0, seed=seed)
               for seed in (11, 12, 13, 14)]
    low, high = mc.ratio_band(400, 1.0 - 0.05 / 24)
    for quantity in mc.QUANTITIES:
        for t in mc.TABLE_TIMES_S:
            rows = [s.statistics(times=(t,), quantities=(quantity,))[0] for s in studies]
            ratio = (math.sqrt(np.mean([r.rms ** 2 for r in rows]))
                     / np.mean([r.sigma for r in rows]))
            assert low <= ratio <= high, (quantity, t, ratio)
    nees = np.mean([s.attitude_nees[:, s.index_at(600.0)].mean() for s in studies])
    assert 3.0 * (1 - 0.15) < nees < 3.0 * (1 + 0.15)
