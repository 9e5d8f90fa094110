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
Issue 15: the self-checks never fire on good data.

Every check reports through ``NoiseSupervisor.add_check``; these tests record what reaches it
over the mismatch study's presets, the Monte Carlo presets and the motion scenarios (small run
counts, short records), and assert that none of it is a warning and nothing was refused or
overridden.
"""

import motion_study
import pytest

from insalign_ros.core.alignment import earth_monitor
from insalign_ros.core.noise import supervisor
from insalign_ros.core.studies import mismatch_study, montecarlo


@pytest.fixture
def fired(monkeypatch):
    """Collect every check warning and every record-check override."""
    texts = []
    add_check = supervisor.NoiseSupervisor.add_check

    def recording(self, warnings, fields=None):
        texts.extend(warnings)
        return add_check(self, warnings, fields)

    interval = earth_monitor.EarthMonitor.interval

    def watched(self, *args, **kwargs):
        reason, warnings = interval(self, *args, **kwargs)
        if reason:
            texts.append(reason)
        return reason, warnings

    monkeypatch.setattr(supervisor.NoiseSupervisor, 'add_check', recording)
    monkeypatch.setattr(earth_monitor.EarthMonitor, 'interval', watched)
    return texts


@pytest.mark.parametrize('case', sorted(mismatch_study.CASES))
def test_mismatch_presets(fired, case):
    result = mismatch_study.run_case(case, runs=3, duration_s=120.0, seed=2)
    assert fired == []
    assert result.resets == 0


@pytest.mark.parametrize('disturbances', [None, *montecarlo.DISTURBANCE_PRESETS])
@pytest.mark.parametrize('case', [1, 2])
def test_monte_carlo_presets(fired, case, disturbances):
    montecarlo.run_study(case, runs=4, duration_s=90.0, seed=montecarlo.DEFAULT_SEED,
                         disturbances=disturbances)
    assert fired == []


@pytest.mark.parametrize('name', ['rest', 'knock', 'turn', 'drive', 'startup'])
def test_motion_scenarios(fired, name):
    study = motion_study.run(name, runs=3, duration_s=160.0, at_s=60.0)
    assert fired == []
    assert study.aligner.earth.overrides == {}


@pytest.mark.slow
@pytest.mark.parametrize('case', sorted(mismatch_study.CASES))
def test_mismatch_presets_full_length(fired, case):
    mismatch_study.run_case(case, runs=20, duration_s=600.0, seed=1)
    assert fired == []
