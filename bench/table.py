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
One table of what a user waits for, each line against its goal (issue 16): ``make bench``.

Whole processes (a new interpreter each, as a user or a script starts them), median of
``--repeat`` (5) runs, wall time and CPU time (user + sys, from ``wait4``) and peak RSS. The
verdict is taken on the CPU time: on this shared 2-core machine the wall time of a
single-threaded process is its CPU time plus the time others held the cores (the load is
printed); on an idle machine the two agree. The bags are simulated once into
``build/bench/`` (paper grade, static, 100 Hz). The node lines come from one run of
``bench_node.py``'s measurement (default executor).

Run: ``make bench`` or ``.venv/bin/python bench/table.py [--repeat 5] [--no-node] [--long]``
(``--long`` adds the 24 h bag: 8.64 M samples, about 700 MB on disk).
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
sys.path.insert(0, os.path.join(REPO, 'bench'))
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
BAGS = os.path.join(REPO, 'build', 'bench')
INSALIGN = [sys.executable, '-m', 'insalign_ros.cli.main']
LATITUDE_DEG = '45'
MB = 1024 * 1024


def bag(name, duration_s):
    """Simulate a static bag into build/bench/ once; return its path."""
    path = os.path.join(BAGS, name)
    if not os.path.exists(path):
        os.makedirs(BAGS, exist_ok=True)
        subprocess.run(INSALIGN + ['sim', '-o', path + '.tmp', '--overwrite', '--duration',
                                   str(duration_s), '--latitude-deg', LATITUDE_DEG,
                                   '--seed', '16'], check=True, stdout=subprocess.DEVNULL)
        os.replace(path + '.tmp', path)
    return path


def process(argv, repeat):
    """Run ``argv`` `repeat` times: medians of wall [s], CPU [s], peak RSS [bytes]."""
    walls, cpus, rss = [], [], []
    for _ in range(repeat):
        started = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, cwd=REPO)
        _, status, usage = os.wait4(proc.pid, 0)
        walls.append(time.perf_counter() - started)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise RuntimeError(f'{argv} exited {proc.returncode}')
        cpus.append(usage.ru_utime + usage.ru_stime)
        rss.append(usage.ru_maxrss * 1024)
    return statistics.median(walls), statistics.median(cpus), statistics.median(rss)


def core_samples_per_s(repeat):
    """Samples/s of one StaticAligner, all defaults, 600 s at 100 Hz in one call (CPU)."""
    import bench_core
    full = bench_core.record(600.0)
    cpus = [bench_core.best(1, bench_core.bulk, *full, False)[1] for _ in range(repeat)]
    return full[0].size / statistics.median(cpus)


def node_figures():
    """CPU share at 100 Hz and 1 kHz, p99 latency at 1 kHz, highest lossless rate."""
    import bench_node
    receiver = bench_node.Receiver()
    try:
        rows, best = bench_node.bench_executor(receiver, 'events', quick=False)
    finally:
        receiver.close()
    by_rate = {row['rate_hz']: row for row in rows}
    return by_rate[100]['cpu_share'], by_rate[1000]['cpu_share'], \
        by_rate[1000]['latency_ms_p99'], best


class Table:
    """Collects the lines and prints them as they come."""

    def __init__(self):
        self.lines = []
        print(f'{"what":62s} {"measured":>30s}  {"goal":>14s}  verdict')

    def add(self, what, measured, goal, met):
        verdict = 'met' if met else 'not met'
        self.lines.append((what, measured, goal, verdict))
        print(f'{what:62s} {measured:>30s}  {goal:>14s}  {verdict}', flush=True)


def timed_line(table, what, argv, repeat, goal_s, goal_mb=None):
    wall, cpu, rss = process(argv, repeat)
    table.add(what, f'{cpu:.2f} s CPU ({wall:.2f} s wall)', f'<= {goal_s:g} s', cpu <= goal_s)
    if goal_mb is not None:
        table.add(what + ', peak RSS', f'{rss / MB:.0f} MB', f'<= {goal_mb:g} MB',
                  rss <= goal_mb * MB)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=5, help='median of N runs (default 5)')
    parser.add_argument('--no-node', action='store_true', help='skip the node lines')
    parser.add_argument('--long', action='store_true', help='add the 24 h bag')
    args = parser.parse_args(argv)
    s600, s1m = bag('static_600s.mcap', 600), bag('static_1M.mcap', 10000)
    long_bag = bag('static_24h.mcap', 86400) if args.long else None
    load = ', '.join(f'{v:.1f}' for v in os.getloadavg())
    print(f'insalign_ros speed, {os.cpu_count()} cores, load average {load} (1/5/15 min); '
          f'median of {args.repeat}; verdicts on CPU time\n')
    table = Table()
    align = INSALIGN + ['align', '--latitude-deg', LATITUDE_DEG, '--json']
    timed_line(table, 'start-up: insalign --help', INSALIGN + ['--help'], args.repeat, 0.25)
    timed_line(table, 'insalign align, 600 s at 100 Hz (60 000 samples)', align + [s600],
               args.repeat, 0.5)
    timed_line(table, 'insalign align, 10 000 s at 100 Hz (1 M samples)', align + [s1m],
               args.repeat, 5.0, 300)
    if long_bag is not None:
        timed_line(table, 'insalign align, 24 h at 100 Hz (8.64 M samples)',
                   align + [long_bag], 1, 43.2, 300)
    rate = core_samples_per_s(args.repeat)
    table.add('core: one StaticAligner, all defaults, 100 Hz', f'{rate / 1e3:,.0f} k samples/s',
              '>= 1,000 k/s', rate >= 1e6)
    if not args.no_node:
        cpu_100, cpu_1k, p99_ms, best = node_figures()
        table.add('node CPU at 100 Hz (EventsExecutor)', f'{100 * cpu_100:.1f} % of a core',
                  '< 10 %', cpu_100 < 0.10)
        table.add('node CPU at 1 kHz', f'{100 * cpu_1k:.1f} % of a core', '< 50 %',
                  cpu_1k < 0.50)
        table.add('node latency IMU stamp -> imu/data, 1 kHz, p99', f'{p99_ms:.2f} ms',
                  '< 2 ms', p99_ms < 2.0)
        table.add('highest IMU rate with no loss', f'{best or 0} Hz', '>= 2000 Hz',
                  (best or 0) >= 2000)
    missed = [line for line in table.lines if line[3] != 'met']
    print(f'\n{len(table.lines) - len(missed)} of {len(table.lines)} goals met')
    return 0


if __name__ == '__main__':
    sys.exit(main())
