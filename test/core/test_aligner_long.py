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
Long records: restarts iterate (no recursion), and memory does not grow with the length.

Cheap static records: constant specific force and Earth rate with seeded white noise (the
full simulator would dominate the run time), fed in chunks as a bag reader feeds them.
"""

import math
import sys

import numpy as np

from insalign_ros.core.alignment import solution
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import earth

L = math.radians(45.0)
G = earth.normal_gravity(L, 0.0)
T0_NS = 10 ** 9


def static_record(n, rate_hz, seed, t0_ns=T0_NS, f_sd=2e-3, w_sd=1e-5):
    """``n`` samples of a level IMU at rest: stamps [ns], f_b [m/s^2], omega_ib_b [rad/s]."""
    rng = np.random.default_rng(seed)
    t_ns = t0_ns + np.arange(n, dtype=np.int64) * int(round(1e9 / rate_hz))
    f_b = np.array([0.0, 0.0, -G]) + rng.normal(0.0, f_sd, (n, 3))
    omega_ib_b = earth.omega_ie_n(L) + rng.normal(0.0, w_sd, (n, 3))
    return t_ns, f_b, omega_ib_b


def test_thousands_of_refused_coarse_windows_in_one_call():
    # Accelerations in g, not m/s^2: every 0.05-s coarse window (6 samples) is refused and
    # the next one starts; 20 000 samples are 3333 windows in one call (the recursion of
    # before stopped at ~1000).
    t_ns, f_b, omega_ib_b = static_record(20000, 100.0, 1)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, coarse_duration_s=0.05))
    assert aligner.add_samples(t_ns, f_b / G, omega_ib_b) == []
    assert aligner.samples_processed == 20000
    assert aligner.phase == solution.PHASE_COARSE
    assert aligner.last_error.startswith('mean specific force is 1.000 m/s^2, not gravity')
    # The same aligner then aligns when the units are right.
    t_ns, f_b, omega_ib_b = static_record(3000, 100.0, 2, t0_ns=int(t_ns[-1]) + 10 ** 7)
    solutions = aligner.add_samples(t_ns, f_b, omega_ib_b)
    assert len(solutions) == 29 and solutions[-1].phase >= solution.PHASE_FINE


def test_restarts_inside_one_call_do_not_use_the_stack():
    # Pushed back and forth (1 m/s^2, sign flipping every 0.2 s) with the ZUPT gate alone
    # and one rejection allowed: the filter restarts after nearly every interval. Under a
    # stack limit ~60 frames above what one pass needs, the recursion of before (three
    # frames per restart) fails within the first 30 restarts.
    n = 1500
    t_ns, f_b, omega_ib_b = static_record(n, 100.0, 3, f_sd=1e-3)
    f_b[:, 0] += np.where((np.arange(n) // 20) % 2, 1.0, -1.0)
    config = AlignmentConfig(latitude_rad=L, coarse_duration_s=0.1, filter_period_s=0.1,
                             motion_reset_count=1, stationarity_detector=False)
    StaticAligner(config).add_samples(t_ns[:300], f_b[:300], omega_ib_b[:300])  # warm-up
    aligner = StaticAligner(config)
    limit = sys.getrecursionlimit()
    frame, depth = sys._getframe(), 0
    while frame is not None:
        frame, depth = frame.f_back, depth + 1
    sys.setrecursionlimit(depth + 100)
    try:
        solutions = aligner.add_samples(t_ns, f_b, omega_ib_b)
    finally:
        sys.setrecursionlimit(limit)
    assert aligner.resets >= 30
    assert 'ZUPTs rejected repeatedly' in aligner.last_reset_reason
    assert aligner.samples_processed == n and len(solutions) > aligner.resets
