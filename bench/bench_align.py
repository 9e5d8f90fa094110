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
End-to-end speed of ``insalign align`` on a 600 s, 100 Hz bag: prints figures only.

Run: ``.venv/bin/python bench/bench_align.py`` (OPENBLAS_NUM_THREADS=1 is set here: OpenBLAS
worker threads spin on the filter's small matrices and waste a core).
"""

import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from insalign_ros.bag import read_imu  # noqa: E402
from insalign_ros.cli import align  # noqa: E402
from insalign_ros.cli.main import main  # noqa: E402
from insalign_ros.options import align as align_config  # noqa: E402


def best_of(n, fn):
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def run():
    with tempfile.TemporaryDirectory() as tmp:
        bag = os.path.join(tmp, 'bench.mcap')
        main(['sim', '--output', bag, '--duration', '600', '--latitude-deg', '35.7',
              '--heading-deg', '137', '--seed', '1'])
        config = align_config.alignment_config({'latitude_deg': 35.7})
        data, _ = read_imu(bag)
        n = data['stamp_ns'].size
        t_read = best_of(5, lambda: read_imu(bag))
        t_core = best_of(5, lambda: align.align_arrays(data, config))
        t_both = best_of(5, lambda: align.align_arrays(read_imu(bag)[0], config))
        config_off = align_config.alignment_config({'latitude_deg': 35.7, 'zero_rate': 'off'})
        t_both_off = best_of(5, lambda: align.align_arrays(read_imu(bag)[0], config_off))
        out = os.path.join(tmp, 'out.mcap')
        t_out = best_of(3, lambda: main(['align', bag, '--latitude-deg', '35.7', '--output',
                                         out, '--overwrite']) or None)
        start = time.perf_counter()
        subprocess.run([sys.executable, '-m', 'insalign_ros.cli.main', 'align', bag,
                        '--latitude-deg', '35.7', '--json'], check=True,
                       stdout=subprocess.DEVNULL)
        t_process = time.perf_counter() - start
    print(f'samples                               {n}')
    print(f'read + decode (read_imu)              {t_read * 1e3:8.1f} ms  {n / t_read:12,.0f} /s')
    print(f'core (StaticAligner over the arrays)  {t_core * 1e3:8.1f} ms  {n / t_core:12,.0f} /s')
    print(f'read + core                           {t_both * 1e3:8.1f} ms  {n / t_both:12,.0f} /s')
    print(f'read + core, zero_rate off            {t_both_off * 1e3:8.1f} ms  '
          f'{n / t_both_off:12,.0f} /s')
    print(f'insalign align --output (in process)  {t_out * 1e3:8.1f} ms  {n / t_out:12,.0f} /s')
    print(f'insalign align --json (new process)   {t_process * 1e3:8.1f} ms  '
          f'{n / t_process:12,.0f} /s (Python start-up and imports included)')


if __name__ == '__main__':
    run()
