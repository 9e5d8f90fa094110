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
What noise identification and the NIS monitor cost ``insalign align``: prints figures only.

Three configurations over the same 600 s, 100 Hz bag (read once): ``noise: auto`` (the
default: identification, refinement, monitor), ``grade: paper`` (figures given, monitor on) and
``grade: paper`` with the monitor off (``adapt_noise`` False: neither). Best of 9 in CPU time
(process_time), interleaved, because this shared machine's load moves single figures by
+-30 %. Also the live node's path
(one sample per call) for auto and given.

Run: ``.venv/bin/python bench/bench_noise_auto.py``.
"""

import dataclasses
import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from insalign_ros.bag import read_imu  # noqa: E402
from insalign_ros.cli import align  # noqa: E402
from insalign_ros.cli.main import main  # noqa: E402
from insalign_ros.core.alignment.aligner import StaticAligner  # noqa: E402
from insalign_ros.core.nav import frames  # noqa: E402
from insalign_ros.options import align as align_config  # noqa: E402


def _live(data, config, n):
    aligner = StaticAligner(config)
    t = data['stamp_ns'][:n]
    f_b = frames.frd_from_flu(data['linear_acceleration'][:n])
    w_b = frames.frd_from_flu(data['angular_velocity'][:n])
    start = time.process_time()
    for k in range(n):
        aligner.add_samples(t[k:k + 1], f_b[k], w_b[k])
    return (time.process_time() - start) / n


def run():
    tmp = tempfile.TemporaryDirectory()
    bag = os.path.join(tmp.name, 'bench.mcap')
    main(['sim', '--output', bag, '--duration', '600', '--latitude-deg', '35.7',
          '--heading-deg', '137', '--seed', '1'])
    data, _ = read_imu(bag)
    n = data['stamp_ns'].size
    auto = align_config.alignment_config({'latitude_deg': 35.7})
    given = align_config.alignment_config({'latitude_deg': 35.7, 'grade': 'paper'})
    bare = dataclasses.replace(given, adapt_noise=False)
    configs = {'noise auto (default)': auto, 'grade paper, monitor on': given,
               'grade paper, monitor off': bare}
    assert auto.noise_auto and not given.noise_auto
    times = {name: [] for name in configs}
    for _ in range(9):
        for name, config in configs.items():
            start = time.process_time()
            align.align_arrays(data, config)
            times[name].append(time.process_time() - start)
    base = min(times['grade paper, monitor off'])
    print(f'insalign align core path, {n} samples (best of 9, CPU time)')
    for name, values in times.items():
        t = min(values)
        print(f'  {name:28s} {t * 1e3:8.1f} ms  {n / t:12,.0f} samples/s  '
              f'{(t / base - 1.0) * 100.0:+6.1f} %')
    full = {'noise auto (default)': [], 'grade paper, monitor off': []}
    for _ in range(9):  # what the issue measures: insalign align = read + decode + align
        for name, config in (('noise auto (default)', auto), ('grade paper, monitor off', bare)):
            start = time.process_time()
            align.align_arrays(read_imu(bag)[0], config)
            full[name].append(time.process_time() - start)
    t_auto, t_bare = min(full['noise auto (default)']), min(full['grade paper, monitor off'])
    print('insalign align, read + decode + align (best of 9, CPU time)')
    print(f'  noise auto (default)         {t_auto * 1e3:8.1f} ms  {n / t_auto:12,.0f} samples/s'
          f'  {(t_auto / t_bare - 1.0) * 100.0:+6.1f} %')
    print(f'  grade paper, monitor off     {t_bare * 1e3:8.1f} ms  {n / t_bare:12,.0f} samples/s')
    tmp.cleanup()
    m = 12000
    live = {'noise auto (default)': [], 'grade paper, monitor off': []}
    for _ in range(3):  # interleaved, like the bulk figures
        live['noise auto (default)'].append(_live(data, auto, m))
        live['grade paper, monitor off'].append(_live(data, bare, m))
    live = {name: min(values) for name, values in live.items()}
    print(f'live path, one sample per call ({m} samples, best of 3)')
    for name, t in live.items():
        print(f'  {name:28s} {t * 1e6:8.1f} us per sample')
    print('median of 9 instead of best:', ', '.join(
        f'{name} {np.median(v) * 1e3:.1f} ms' for name, v in times.items()))


if __name__ == '__main__':
    run()
