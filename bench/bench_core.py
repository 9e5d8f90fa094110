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
Core throughput: IMU samples/s of one StaticAligner on a 600 s, 100 Hz record.

Fed in one ``add_samples`` call (offline alignment of a bag) and one sample per call (the live
node's path), for ZUPT only and ZUPT + heading. Prints figures only; the goal is at least
1,000,000 samples/s in bulk. Run::

    .venv/bin/python bench/bench_core.py [--repeat 3] [--single-s 60]
"""

import os

# OpenBLAS worker threads spin on the filter's small matrices and double the CPU time.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import argparse  # noqa: E402, I100
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from insalign_ros.core.alignment.aligner import StaticAligner  # noqa: E402
from insalign_ros.core.config import AlignmentConfig  # noqa: E402
from insalign_ros.core.nav import imu_errors  # noqa: E402
from insalign_ros.core.sim.imu_sim import simulate_static_imu, Site  # noqa: E402

LATITUDE_RAD = math.radians(35.7)
RATE_HZ = 100.0


def record(duration_s):
    """Return a static paper-grade record: stamps [ns], f_b, omega_ib_b (FRD, SI)."""
    data = simulate_static_imu(Site(LATITUDE_RAD), [0.0, 0.0, 0.3], duration_s, RATE_HZ,
                               imu_errors.GRADES['paper'], 0)
    t_ns = 1_000_000_000 + np.round(np.arange(1, data.t_s.size + 1) * 1e9 / RATE_HZ)
    return t_ns.astype(np.int64), data.f_b, data.omega_ib_b


def aligner(heading, zero_rate='auto'):
    """Return a single-run aligner with the paper's configuration (10 s coarse, then fine)."""
    result = StaticAligner(AlignmentConfig(latitude_rad=LATITUDE_RAD, zero_rate=zero_rate))
    if heading:
        result.set_heading(0.3, math.radians(0.1), 'constant')
    return result


def bulk(t_ns, f_b, omega_ib_b, heading, zero_rate='auto'):
    """Everything in one call; returns the number of filter steps."""
    return len(aligner(heading, zero_rate).add_samples(t_ns, f_b, omega_ib_b))


def single(t_ns, f_b, omega_ib_b, heading):
    """One sample per call (the node's path); returns the number of filter steps."""
    a, steps = aligner(heading), 0
    for i in range(t_ns.size):
        steps += len(a.add_samples(t_ns[i:i + 1], f_b[i:i + 1], omega_ib_b[i:i + 1]))
    return steps


def best(repeat, func, *args):
    """Best wall time [s] of ``repeat`` calls, the CPU time of that call [s], the result."""
    seconds, cpu, result = float('inf'), float('inf'), None
    for _ in range(repeat):
        started, cpu_started = time.perf_counter(), time.process_time()
        result = func(*args)
        elapsed = time.perf_counter() - started
        if elapsed < seconds:
            seconds, cpu = elapsed, time.process_time() - cpu_started
    return seconds, cpu, result


def main():
    """Print samples/s of the bulk and the 1-sample paths."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=3, help='best of N (default 3)')
    parser.add_argument('--single-s', type=float, default=60.0,
                        help='record length of the 1-sample-per-call runs [s] (default 60)')
    args = parser.parse_args()
    full = record(600.0)
    n = full[0].size
    print(f'StaticAligner, one run, {n} samples (600 s at {RATE_HZ:g} Hz), best of '
          f'{args.repeat}; OPENBLAS_NUM_THREADS={os.environ["OPENBLAS_NUM_THREADS"]}')
    for heading, zero_rate in ((False, 'auto'), (True, 'auto'), (False, 'off')):
        label = ('ZUPT + heading' if heading else 'ZUPT') + (
            ', zero_rate off' if zero_rate == 'off' else '')
        seconds, cpu, steps = best(args.repeat, bulk, *full, heading, zero_rate)
        print(f'  bulk, one call,    {label:<21} {seconds:7.3f} s ({cpu:.3f} s CPU) '
              f'{n / seconds:10,.0f} samples/s  ({steps} filter steps, '
              f'{seconds / steps * 1e6:6.1f} us/step)')
    m = int(round(args.single_s * RATE_HZ))
    short = tuple(a[:m] for a in full)
    for heading in (False, True):
        label = 'ZUPT + heading' if heading else 'ZUPT'
        seconds, cpu, steps = best(1, single, *short, heading)
        print(f'  1 sample per call, {label:<15} {seconds:7.3f} s ({cpu:.3f} s CPU) '
              f'{m / seconds:10,.0f} samples/s  ({m} calls, {seconds / m * 1e6:6.1f} us/call)')


if __name__ == '__main__':
    main()
