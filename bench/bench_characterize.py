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
Speed of ``insalign characterize`` on a 3 h, 100 Hz bag (1.08 M samples): prints figures only.

Run: ``.venv/bin/python bench/bench_characterize.py [DURATION_S]``. The stages: reading and
decoding the bag, the Allan deviation of the six channels (allantools), the IEEE-952 reading,
and the whole command (figure and files included) in a new process.
"""

import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from insalign_ros.bag import read_imu
from insalign_ros.cli.main import main
from insalign_ros.core.noise import allan


def _timed(fn):
    start = time.perf_counter()
    result = fn()
    return result, time.perf_counter() - start


def run(duration_s=10800.0):
    with tempfile.TemporaryDirectory() as tmp:
        bag = os.path.join(tmp, 'bench.mcap')
        main(['sim', '--output', bag, '--duration-s', str(duration_s), '--grade', 'tactical',
              '--seed', '1'])
        (data, _), t_read = _timed(lambda: read_imu(bag))
        n = data['stamp_ns'].size
        t_s = (data['stamp_ns'] - data['stamp_ns'][0]) * 1e-9
        f_b, omega_b = data['linear_acceleration'], data['angular_velocity']
        m = allan.cluster_sizes(n, 100.0)
        _, t_adev = _timed(lambda: [allan.allan_deviation(y[:, k], 100.0, m)
                                    for y in (f_b, omega_b) for k in range(3)])
        _, t_identify = _timed(lambda: allan.identify_noise(t_s, f_b, omega_b))
        _, t_process = _timed(lambda: subprocess.run(
            [sys.executable, '-m', 'insalign_ros.cli.main', 'characterize', bag,
             '--output-dir', tmp, '--json'], check=True, stdout=subprocess.DEVNULL))
    print(f'samples                                    {n} ({duration_s:g} s at 100 Hz)')
    print(f'read + decode (read_imu)                   {t_read:7.2f} s')
    print(f'Allan deviation, 6 channels x {m.size} taus      {t_adev:7.2f} s')
    print(f'identify_noise (Allan + IEEE-952 reading)  {t_identify:7.2f} s')
    print(f'insalign characterize --json (new process) {t_process:7.2f} s '
          f'(start-up, reading, figure and files included)')
    print(f'per hour of data                           {t_process / (duration_s / 3600):7.2f} s')
    assert np.isfinite(t_process)


if __name__ == '__main__':
    run(float(sys.argv[1]) if len(sys.argv) > 1 else 10800.0)
