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
Monte Carlo and mismatch studies over the aligner.

Modules:

- ``mismatch_study``: The mismatch Monte Carlo: honest alignment on an IMU it was not told about.
- ``montecarlo``: The paper's Monte Carlo study (section "Simulation Results", Figs. 1-8),
  vectorized over runs.
- ``study_result``: What a Monte Carlo study returns (:class:`StudyResult`) and its chi-square
  consistency checks.
"""
