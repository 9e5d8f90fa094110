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
Synthetic IMU data: the simulator and its motion profiles.

Modules:

- ``imu_sim``: Vectorized simulation of a static (or swaying) strapdown IMU on the rotating Earth.
- ``disturbances``: The disturbances of rest for the simulator: sway and vibration.
- ``motion_profile``: Motion scenarios for the simulator: a vehicle that rests, is knocked, turns
  and drives.
"""
