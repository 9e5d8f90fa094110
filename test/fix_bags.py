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
"""Test bags with GNSS: a sample bag's IMU plus a 1-Hz ``/fix`` (sensor_msgs/NavSatFix)."""

import pathlib

import numpy as np

from insalign_ros.bag import BagWriter, iter_bag
from insalign_ros.bag.navsat import encode_navsat_fix, NAVSAT_TYPE, STATUS_NO_FIX

BAGS = pathlib.Path(__file__).resolve().parents[1] / 'bags'
SITES = {'paper_level_north_lat45.mcap': (45.0, 7.0, 250.0),
         'paper_tilted_h137_lat30.mcap': (30.0, 31.0, 20.0),
         'paper_sway_h250_lat60.mcap': (60.0, 10.0, 5.0)}
"""Latitude, longitude [deg] and height [m] of the sample bags (bags/README.md)."""
NO_FIX_FIRST = 3
"""The first fixes have STATUS_NO_FIX (a receiver still searching)."""


def with_fix(name, dst, seed, rate_hz=1.0, sigma_deg=2e-6, sigma_m=0.5, valid=True,
             topics=('/fix',)):
    """Write ``dst``: the sample bag ``name``'s /imu/data_raw and noisy fixes of its site."""
    lat, lon, height = SITES[name]
    rows = list(iter_bag(BAGS / name, ['/imu/data_raw']))
    stamps = np.array([r[2] for r in rows], dtype=np.int64)
    rng = np.random.default_rng(seed)
    fix_t = np.arange(int(stamps[0]), int(stamps[-1]), int(1e9 / rate_hz), dtype=np.int64)
    with BagWriter(dst, overwrite=True) as writer:
        writer.add_topic('/imu/data_raw', 'sensor_msgs/msg/Imu', 'sensor_data')
        writer.write_many('/imu/data_raw', [r[3] for r in rows], stamps)
        for topic in topics:
            writer.add_topic(topic, NAVSAT_TYPE, 'sensor_data')
            for k, t in enumerate(fix_t.tolist()):
                status = 0 if valid and k >= NO_FIX_FIRST else STATUS_NO_FIX
                writer.write(topic, encode_navsat_fix(
                    t, 'gps', lat + rng.normal(0.0, sigma_deg), lon + rng.normal(0.0, sigma_deg),
                    height + rng.normal(0.0, sigma_m), status=status), t)
    return dst
