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
Throughput of the IMU simulator: core samples/s, and seconds to write a 600 s 100 Hz bag.

Also the per-message cost of the live node's path (core block -> sensor_msgs/Imu objects).
Run::

    AMENT_PREFIX_PATH=.venv .venv/bin/python bench/bench_sim.py [--repeat 3]
"""

import argparse
import os
import sys
import tempfile
import time

import numpy as np

from insalign_ros.core.nav import imu_errors
from insalign_ros.core.sim.imu_sim import Disturbances, Site, StaticImuSimulator
from insalign_ros.options import sim as sim_config


def _best(func, repeat):
    """Run ``func`` `repeat` times; return (best wall time [s], last result)."""
    best, result = float('inf'), None
    for _ in range(repeat):
        started = time.perf_counter()
        result = func()
        best = min(best, time.perf_counter() - started)
    return best, result


def bench_core(repeat, n=1_000_000):
    """Print core samples/s for a few grades and disturbances, and the node's 1-sample blocks."""
    site = Site(np.radians(45.0))
    cases = [
        ('paper, static', imu_errors.grade('paper'), None),
        ('tactical (Gauss-Markov)', imu_errors.grade('tactical'), None),
        ('paper + sway + vibration', imu_errors.grade('paper'),
         Disturbances(sway_amplitude_rad=(0.01, 0.01, 0.002), vibration_accel_random_sd_mps2=0.01,
                      vibration_angular_amplitude_rad=1e-4)),
    ]
    for name, spec, dist in cases:
        seconds, _ = _best(lambda: StaticImuSimulator(
            site, [0.0, 0.0, 1.0], 100.0, spec, 0, dist).next_block(n), repeat)
        print(f'core sim, {name:<26} {n / seconds / 1e6:6.2f} M samples/s')
    sim = StaticImuSimulator(site, [0.0, 0.0, 1.0], 200.0, imu_errors.grade('paper'), 0)
    seconds, _ = _best(lambda: [sim.next_block(1) for _ in range(10_000)], repeat)
    print(f'core sim, blocks of 1 sample (node)  {10_000 / seconds / 1e3:6.1f} k blocks/s')


def bench_bag(repeat):
    """Print the seconds `insalign sim` takes for a 600 s, 100 Hz bag."""
    from insalign_ros.cli.sim import write_sim_bag
    config = sim_config.SimConfig('cli', duration_s=600.0, rate_hz=100.0).validate()
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, 'bench.mcap')
        seconds, stats = _best(lambda: write_sim_bag(config, path, overwrite=True), repeat)
        size = os.path.getsize(path)
    print(f'insalign sim, 600 s at 100 Hz        {seconds:6.2f} s to write '
          f'({stats["imu_messages"]} Imu + {stats["truth_messages"]} truth messages, '
          f'{size / 1e6:.2f} MB)')


def bench_node_messages(repeat, n=10_000):
    """Print how fast a simulated block becomes sensor_msgs/Imu objects (the node's path)."""
    from insalign_ros.messages import imu as messages
    block = StaticImuSimulator(Site(0.7), [0.0, 0.0, 0.0], 100.0, imu_errors.grade('paper'),
                               0).next_block(n)
    stamps = list(range(n))
    seconds, _ = _best(lambda: messages.imu_msgs(stamps, 'imu_link', block.f_b,
                                                 block.omega_ib_b, 0.01, 3e-5), repeat)
    print(f'node path, block -> Imu messages     {n / seconds / 1e3:6.1f} k msgs/s')


def main(argv=None) -> int:
    """Run every benchmark; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=3, help='runs per case (best is kept)')
    args = parser.parse_args(argv)
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    bench_core(args.repeat)
    bench_bag(args.repeat)
    bench_node_messages(args.repeat)
    return 0


if __name__ == '__main__':
    sys.exit(main())
