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
Wall time of the paper's Monte Carlo study: 25 runs x 600 s x 2 cases (goal <= 15 s).

Prints figures only (wall and CPU seconds, per case, and simulated samples/s over all runs);
``--profile`` adds where the time goes inside ``insalign_ros`` (cProfile, by function).
Plots are not included (``insalign montecarlo --plots`` adds about 5 s for the 8 PNGs). Run::

    .venv/bin/python bench/bench_montecarlo.py [--repeat 1] [--profile]
"""

import os

# OpenBLAS worker threads spin on the filter's small matrices and double the CPU time.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import argparse  # noqa: E402, I100
import cProfile  # noqa: E402
import io  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402

from insalign_ros.core.studies import montecarlo  # noqa: E402

RUNS, DURATION_S, RATE_HZ = 25, 600.0, 100.0


def study():
    """Both cases of the committed study; returns the per-case (wall, CPU) seconds."""
    times = {}
    for case in (1, 2):
        wall, cpu = time.perf_counter(), time.process_time()
        montecarlo.run_study(case, runs=RUNS, duration_s=DURATION_S, seed=2, rate_hz=RATE_HZ)
        times[case] = (time.perf_counter() - wall, time.process_time() - cpu)
    return times


def profile():
    """Print the top functions of one study by internal and by cumulative time."""
    profiler = cProfile.Profile()
    profiler.runcall(study)
    for key, count in (('tottime', 25), ('cumulative', 30)):
        out = io.StringIO()
        stats = pstats.Stats(profiler, stream=out).strip_dirs().sort_stats(key)
        stats.print_stats(count)
        print(f'--- cProfile, sorted by {key} ---')
        print('\n'.join(line for line in out.getvalue().splitlines() if line.strip())[:20000])


def main():
    """Print the wall time of the study (best of ``--repeat``)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=1, help='best of N (default 1)')
    parser.add_argument('--profile', action='store_true', help='also run it under cProfile')
    args = parser.parse_args()
    best = None
    for _ in range(args.repeat):
        times = study()
        if best is None or sum(w for w, _ in times.values()) < sum(w for w, _ in best.values()):
            best = times
    samples = RUNS * DURATION_S * RATE_HZ
    wall = sum(w for w, _ in best.values())
    cpu = sum(c for _, c in best.values())
    print(f'Monte Carlo, {RUNS} runs x {DURATION_S:g} s x 2 cases at {RATE_HZ:g} Hz '
          f'(OPENBLAS_NUM_THREADS={os.environ["OPENBLAS_NUM_THREADS"]}, best of {args.repeat})')
    for case, (w, c) in best.items():
        print(f'  case {case} ({montecarlo.CASES[case]:<12}) {w:6.2f} s wall  {c:6.2f} s CPU  '
              f'{samples / w:12,.0f} samples/s over all runs')
    print(f'  total                      {wall:6.2f} s wall  {cpu:6.2f} s CPU  (goal <= 15 s '
          'wall)')
    if args.profile:
        profile()


if __name__ == '__main__':
    main()
