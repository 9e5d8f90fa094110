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
Monte Carlo consistency of the zero-angular-rate aid (``zero_rate: auto``).

Still and disturbed bodies (issue 9); the paper's set-up otherwise (core/studies/montecarlo.py).
"""

import math

import numpy as np
import pytest

from insalign_ros.core.nav.imu_errors import GRADES
from insalign_ros.core.studies import montecarlo as mc


def _all_consistent(res, times=mc.TABLE_TIMES_S):
    bad = [(r.quantity, r.t_s, round(r.ratio, 3)) for r in res.statistics(times)
           if not r.consistent]
    bad += [('NEES', s.t_s, round(s.mean, 3)) for s in res.nees_statistics(times)
            if not s.consistent]
    return bad


@pytest.mark.parametrize('case', [1, 2])
def test_25_runs_with_the_aid_are_consistent(case):
    # 300 s, the table's times up to 300 s (issue 16: 600 s before); 600 s is in the slow
    # suite's 400 pooled runs.
    res = mc.run_study(case, runs=25, duration_s=300.0, seed=mc.DEFAULT_SEED, zero_rate='auto')
    assert _all_consistent(res, [t for t in mc.TABLE_TIMES_S if t <= 300.0]) == []
    if case == 1:  # the aid at work: heading RMS 0.41 deg at 30 s (ZUPT only: 1.18)
        heading = {r.t_s: r for r in res.statistics(quantities=('heading',))}
        assert math.degrees(heading[30.0].sigma) < 0.55
        assert math.degrees(heading[30.0].rms) < 0.55


def test_default_study_is_still_the_papers_filter():
    # docs/montecarlo stays reproducible: run_study's default is the paper's ZUPT-only filter.
    res = mc.run_study(1, runs=3, duration_s=5.0, seed=1)
    assert res.nis_dof == 3


def test_unknown_disturbance_preset():
    with pytest.raises(ValueError, match='disturbances'):
        mc.run_study(1, runs=2, duration_s=2.0, disturbances='earthquake')


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize('case', [1, 2])
def test_pooled_400_runs_with_the_aid(case):
    """4 x 100 runs: every ratio within 0.9-1.1 (measured 0.92-1.05), NEES about 3."""
    studies = [mc.run_study(case, runs=100, duration_s=600.0, seed=seed, zero_rate='auto')
               for seed in (11, 12, 13, 14)]
    for quantity in mc.QUANTITIES:
        for t in mc.TABLE_TIMES_S:
            rows = [s.statistics(times=(t,), quantities=(quantity,))[0] for s in studies]
            ratio = (math.sqrt(np.mean([r.rms ** 2 for r in rows]))
                     / np.mean([r.sigma for r in rows]))
            assert 0.9 <= ratio <= 1.1, (quantity, t, ratio)
    for t in mc.TABLE_TIMES_S:
        nees = np.mean([s.attitude_nees[:, s.index_at(t)].mean() for s in studies])
        assert 3.0 * 0.85 < nees < 3.0 * 1.15, (t, nees)


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize('preset', sorted(mc.DISTURBANCE_PRESETS))
def test_disturbed_body_the_aid_backs_off(preset):
    """
    50 runs under sway / sinusoidal / random vibration, aid against ZUPT only (same seed).

    The attitude is consistent (NEES and ratios inside the 50-run band), no ratio with the aid
    is above the band, and the heading RMS is never more than 5 % worse than ZUPT only.
    (Under random vibration the filter, told nothing of it, is pessimistic on B_D with or
    without the aid: ratio 0.78 at 60-120 s.)
    """
    off = mc.run_study(1, runs=50, duration_s=600.0, seed=21, disturbances=preset,
                       zero_rate='off')
    aid = mc.run_study(1, runs=50, duration_s=600.0, seed=21, disturbances=preset,
                       zero_rate='auto')
    low, high = mc.ratio_band(50)
    for row in aid.statistics():
        assert row.ratio <= high, (row.quantity, row.t_s, row.ratio)
        if row.quantity != 'B_D':
            assert row.ratio >= low, (row.quantity, row.t_s, row.ratio)
    for stat in aid.nees_statistics():
        assert stat.consistent, (stat.t_s, stat.mean)
    heading_off = off.statistics(quantities=('heading',))
    heading_aid = aid.statistics(quantities=('heading',))
    for a, o in zip(heading_aid, heading_off):
        assert a.rms <= 1.05 * o.rms, (a.t_s, a.rms, o.rms)


def test_a_better_gyro_is_not_overconfident_while_the_heading_converges():
    """
    Identify the noise only from innovations that are mostly gyro noise.

    Navigation grade (ARW 0.002 deg/sqrt(h)): the 1 deg heading prior dominates the east
    innovations at first. Identified from them, R followed each run's own heading error and the
    heading was 1.36x overconfident at 10 s (100 runs); now 0.92 at 10 s and 0.91 at 30 s.
    """
    res = mc.run_study(1, runs=50, duration_s=30.0, seed=7, zero_rate='auto',
                       spec=GRADES['navigation'], rph_true_deg=(2.0, 3.0, 75.0))
    low, high = mc.ratio_band(50)
    for row in res.statistics(times=(10.0, 30.0), quantities=('heading',)):
        assert low <= row.ratio <= high, (row.t_s, row.ratio)
