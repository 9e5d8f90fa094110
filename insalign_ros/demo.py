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
"""``make demo``: simulate a 600 s paper-grade static IMU bag and print what it holds.

This is the first stage of the demo: the offline simulator and the bag module. A later issue
turns it into the live two-node demo (imu_sim -> fine alignment).

Usage: ``python -m insalign_ros.demo [--output BAG.mcap] [--duration-s S]``. Without
``--output`` the bag goes to ``<tmp>/insalign_demo/demo_sim.mcap`` (kept, so it can be opened
with ``insalign info``, Foxglove or ``ros2 bag info``).
"""

import argparse
import os
import sys
import tempfile
import time

from insalign_ros import sim_config

DEMO_OPTIONS = dict(duration_s=600.0, rate_hz=100.0, grade='paper', seed=1, roll_deg=1.0,
                    pitch_deg=-0.5, heading_deg=30.0, latitude_deg=45.0, longitude_deg=7.0,
                    height_m=250.0)
"""The demo's simulator options (``insalign sim`` names)."""


def default_output() -> str:
    """``<tmp>/insalign_demo/demo_sim.mcap``."""
    return os.path.join(tempfile.gettempdir(), 'insalign_demo', 'demo_sim.mcap')


def main(argv=None) -> int:
    """Write the demo bag, print its summary (as ``insalign info``); exit code."""
    parser = argparse.ArgumentParser(prog='python -m insalign_ros.demo',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--output', default=None, metavar='BAG.mcap',
                        help=f'output bag (default: {default_output()})')
    parser.add_argument('--duration-s', type=float, default=DEMO_OPTIONS['duration_s'],
                        help='simulated duration [s] (default: %(default)g)')
    args = parser.parse_args(argv)
    from insalign_ros.bag.reader import bag_summary
    from insalign_ros.cli.info import format_info
    from insalign_ros.cli.sim import write_sim_bag

    try:
        config = sim_config.SimConfig(
            'cli', **{**DEMO_OPTIONS, 'duration_s': args.duration_s}).validate()
        if config.duration_s <= 0.0:
            raise sim_config.ConfigError(None, '`--duration-s` must be positive seconds')
    except sim_config.ConfigError as err:
        print(f'demo: error: {err}', file=sys.stderr)
        return 2
    path = args.output or default_output()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    print(f'Simulating {config.duration_s:g} s of a static {config.grade}-grade IMU at '
          f'{config.rate_hz:g} Hz: roll {config.roll_deg:g}, pitch {config.pitch_deg:g}, '
          f'heading {config.heading_deg:g} deg at latitude {config.latitude_deg:g} deg '
          f'(seed {config.seed}) ...')
    started = time.perf_counter()
    write_sim_bag(config, path, overwrite=True)
    print(f'Wrote {path} in {time.perf_counter() - started:.2f} s.')
    print(format_info(bag_summary(path)))
    print('\nIMU on /imu/data_raw (REP-145, FLU, specific force and inertial rate); ground '
          'truth on /imu/truth/* (see /imu/truth/config for every figure).')
    return 0


if __name__ == '__main__':
    sys.exit(main())
