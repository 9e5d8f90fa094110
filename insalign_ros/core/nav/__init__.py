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
Stateless navigation maths, used by every other part of the core.

The Earth, frames, units, strapdown, the error model, the Kalman update, observability and the
IMU error specification (grades).

Modules:

- ``earth``: WGS-84 Earth model: radii of curvature, normal gravity with height, Earth rate in NED.
- ``error_model``: The linear error model of the paper (eq. 19-26, 31-32), generalized to any
  attitude.
- ``frames``: The one place where NED/FRD (the core) meets ENU/FLU (REP-103), plus attitude angles.
- ``imu_errors``: IMU error specifications and the named sensor grades.
- ``kalman``: Kalman-filter building blocks, batched over any leading axes (filterpy vocabulary).
- ``multi_position``: Multi-position alignment: what turning about the vertical between rests
  buys.
- ``observability``: Observability of the alignment error model (the paper's section "Observability
  Analyses").
- ``strapdown``: Strapdown mechanization (the paper's eq. 1-5) in a two-speed form for numpy.
- ``units``: Unit constants: multiply a value in the named unit to get SI (radians, seconds,
  metres).
"""
