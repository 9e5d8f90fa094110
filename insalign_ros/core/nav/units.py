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
"""Unit constants: multiply a value in the named unit to get SI (radians, seconds, metres)."""

import math

DEG = math.pi / 180.0
"""One degree in radians."""

HOUR = 3600.0
"""One hour in seconds."""

DEG_PER_HOUR = DEG / HOUR
"""One degree per hour in rad/s (gyro bias)."""

DEG_PER_SQRT_HOUR = DEG / math.sqrt(HOUR)
"""One degree per root hour in rad/sqrt(s) (angle random walk)."""

MPS_PER_SQRT_HOUR = 1.0 / math.sqrt(HOUR)
"""One m/s per root hour in m/s/sqrt(s) (velocity random walk)."""

G0 = 9.80665
"""Standard gravity in m/s^2, the unit of accelerometer bias figures (mg, ug)."""

MILLI_G = 1e-3 * G0
"""One milli-g in m/s^2."""

MICRO_G = 1e-6 * G0
"""One micro-g in m/s^2."""
