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

import gc
import math
import sys
import tracemalloc
import types

import numpy as np
import pytest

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


def chunked_static_record(hours, seed, rate_hz=100.0, chunk_s=60.0):
    """Yield a static record of ``hours`` in chunks of ``chunk_s``, as a bag reader does."""
    n = int(round(chunk_s * rate_hz))
    for k in range(int(round(hours * 3600.0 / chunk_s))):
        yield static_record(n, rate_hz, (seed, k), t0_ns=T0_NS + k * n * int(1e9 / rate_hz))


def held_bytes(root) -> int:
    """Return the bytes of every object reachable from ``root`` (modules, types, code aside)."""
    seen, todo, total = set(), [root], 0
    while todo:
        obj = todo.pop()
        if id(obj) in seen or isinstance(obj, (type, types.ModuleType, types.FunctionType,
                                               types.BuiltinFunctionType, types.CodeType)):
            continue
        seen.add(id(obj))
        total += sys.getsizeof(obj)
        todo.extend(gc.get_referents(obj))
    return total


def traced_run(hours, **overrides):
    """
    Align a chunked static record; return the peak traced memory and the aligner's bytes.

    Traced from the aligner's creation; the caller keeps no solutions (a bag aligned for its
    last solution). Filter period 10 s: ten times fewer steps, the same buffers per sample.
    """
    config = AlignmentConfig(latitude_rad=L, filter_period_s=10.0, **overrides)
    StaticAligner(config).add_samples(*static_record(3000, 100.0, 0))  # lazy imports, caches
    tracemalloc.start()
    try:
        aligner = StaticAligner(config)
        for chunk in chunked_static_record(hours, 7):
            aligner.add_samples(*chunk)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak, held_bytes(aligner), aligner


def check_memory_independent_of_length(short_h, long_h, noise_auto, peak_slack=64_000):
    """
    Return the long record's peak and held bytes after checking them against the short one's.

    ``long_h`` is ``4 short_h``: the kept cluster sums of the bias-instability check then have
    the same pattern, so what the aligner holds is the same to a few bytes; anything kept
    per sample or per 10-s interval would add >= 8 B each (>= 4 kB at 0.5 h vs 2 h).
    """
    short_peak, short_held, _ = traced_run(short_h, noise_auto=noise_auto)
    long_peak, long_held, aligner = traced_run(long_h, noise_auto=noise_auto)
    assert aligner.resets == 0 and aligner.phase == solution.PHASE_ALIGNED
    assert aligner.samples_processed == int(round(long_h * 360000))
    assert abs(long_held - short_held) < 4_000, (short_held, long_held)
    # The peak is a refinement of the noise identification over 60 intervals (~17 MB with
    # noise auto); a sample kept per sample would add 2.9 MB per hour.
    assert long_peak < short_peak + peak_slack, (short_peak, long_peak)
    assert long_peak < 40e6
    return long_peak, long_held


def test_two_hours_in_chunks_hold_what_half_an_hour_holds():
    check_memory_independent_of_length(0.5, 2.0, noise_auto=True)


@pytest.mark.slow
@pytest.mark.parametrize('noise_auto', [False, True])
def test_four_hours_in_chunks_hold_what_an_hour_holds(noise_auto):
    check_memory_independent_of_length(1.0, 4.0, noise_auto)


@pytest.mark.slow
@pytest.mark.timeout(1800)  # ~5 min traced on a busy 2-core machine
def test_a_day_in_chunks_holds_what_an_hour_holds():
    peak_1h, held_1h, _ = traced_run(1.0, noise_auto=True)
    peak_24h, held_24h, aligner = traced_run(24.0, noise_auto=True)
    assert aligner.samples_processed == 24 * 360000 and aligner.resets == 0
    assert held_24h - held_1h < 4_000, (held_1h, held_24h)
    # A day adds ~400 entries to the (1024-entry) cache of chi-square ratios: ~60 kB.
    assert peak_24h < peak_1h + 256_000, (peak_1h, peak_24h)
