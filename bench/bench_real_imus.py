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
The real recordings of ``../shared/real/`` aligned as a user would (issue 14): one table.

Each bag is aligned by ``insalign align BAG --latitude-deg L --json`` as a whole process (the
median of ``--repeat`` runs: CPU time and peak RSS). Truth is unknown; each line compares roll
and pitch with the tilt of the record's own mean specific force (``z`` = difference / sigma)
and says which of the issue's goals it meets: exit 0, no restart, heading unknown, ``|z| <= 3``,
and for the ADIS16405 record <= 10 s and <= 500 MB. Skips when the folder is absent
(``INSALIGN_REAL_IMUS`` names another).

Run: ``.venv/bin/python bench/bench_real_imus.py [--repeat N] [--only xsens|adis]``.
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
REAL = pathlib.Path(os.environ.get('INSALIGN_REAL_IMUS', REPO.parent / 'shared' / 'real'))
INSALIGN = [sys.executable, '-m', 'insalign_ros.cli.main']
BAGS = [(f'xsens_dot_static120s_s0{i}.mcap', 32.8) for i in range(1, 6)] + [
    ('adis16405_static_run1.mcap', 51.08)]
"""Bag name and latitude [deg]: Haifa and Calgary (../shared/real/README.md)."""
MB = 1024 * 1024


def run(argv):
    """Run ``argv`` once: (stdout, wall [s], CPU [s], peak RSS [bytes], exit code)."""
    started = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=REPO)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    return (out, time.perf_counter() - started, usage.ru_utime + usage.ru_stime,
            usage.ru_maxrss * 1024, os.waitstatus_to_exitcode(status))


def mean_force_tilt_deg(path):
    """Roll, pitch [deg] (FRD in NED) of the record's mean specific force."""
    from insalign_ros.bag import read_imu
    data, _ = read_imu(str(path))
    # FLU in the bag (REP-103) -> FRD [m/s^2].
    fx, fy, fz = np.mean(data['linear_acceleration'], axis=0) * (1.0, -1.0, -1.0)
    return math.degrees(math.atan2(-fy, -fz)), math.degrees(math.atan2(fx, math.hypot(fy, fz)))


def line(name, latitude_deg, repeat):
    """Align one bag ``repeat`` times; return its table line."""
    path = REAL / name
    results = [run(INSALIGN + ['align', str(path), '--latitude-deg', str(latitude_deg),
                               '--json']) for _ in range(repeat)]
    out, _, _, _, code = results[0]
    cpu = statistics.median(r[2] for r in results)
    rss = statistics.median(r[3] for r in results) / MB
    if code != 0:
        return f'{name:34s} exit {code}: not met'
    s = json.loads(out)
    roll0, pitch0 = mean_force_tilt_deg(path)
    z = ((s['roll_deg'] - roll0) / s['roll_sigma_deg'],
         (s['pitch_deg'] - pitch0) / s['pitch_sigma_deg'])
    goals = [s['resets'] == 0, not s['heading_observable'], max(map(abs, z)) <= 3.0]
    if name.startswith('adis'):
        goals += [cpu <= 10.0, rss <= 500.0]
    return (f'{name:34s} {s["resets"]:3d} {s["roll_deg"]:+7.2f}±{s["roll_sigma_deg"]:.2f} '
            f'({roll0:+6.2f}) {s["pitch_deg"]:+7.2f}±{s["pitch_sigma_deg"]:.2f} ({pitch0:+6.2f}) '
            f'{z[0]:+5.1f} {z[1]:+5.1f} {cpu:6.1f} {rss:5.0f}  '
            f'{"met" if all(goals) else "not met"}')


def main(argv=None):
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=1)
    parser.add_argument('--only', choices=('xsens', 'adis'))
    args = parser.parse_args(argv)
    if not (REAL / 'README.md').is_file():
        print(f'skipped: {REAL} is absent (set INSALIGN_REAL_IMUS)')
        return 0
    print(f'load average {os.getloadavg()[0]:.2f}; roll/pitch deg ± sigma (tilt of the mean '
          'specific force), z = difference / sigma, CPU s, peak RSS MB')
    print(f'{"bag":34s} rst {"roll":>19s} {"pitch":>19s} {"z_r":>5s} {"z_p":>5s} '
          f'{"CPU":>6s} {"RSS":>5s}  goals', flush=True)
    for name, latitude_deg in BAGS:
        if args.only is None or name.startswith(args.only):
            print(line(name, latitude_deg, args.repeat), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
