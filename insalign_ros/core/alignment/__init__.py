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
The streaming aligner: coarse alignment, input gate, rest decisions, the solution.

Modules:

- ``aligner``: The static aligner: input gate, coarse alignment, then fine alignment.
- ``coarse``: Analytic coarse alignment at rest, and the physical accuracy floors of static
  alignment.
- ``coarse_window``: The coarse-window buffer: the samples collected for coarse alignment and
  their cursors.
- ``fine_intervals``: The fine filter's interval clock: samples buffered until their filter
  interval is complete.
- ``fine_solution``: The fine phase's solutions: one Solution per filter step, and whether it is
  aligned.
- ``fine_start``: The hand-over from coarse to fine alignment: the filter's initial attitude and
  priors.
- ``heading_requests``: The aligner's heading requests: a known or measured heading, checked
  before it is applied.
- ``input_gate``: Defined reactions to bad IMU input, shared by the live node and offline
  alignment.
- ``phase``: The phases of the streaming aligner (no numpy: the service CLI names them too).
- ``rate_checks``: The aligner's gyro-rate glue: a removed rate offset tracked, the Earth-rate
  check fed.
- ``rest_decisions``: The aligner's rest decisions: the stationarity detector, and the rest
  checks of the means.
- ``solution``: A snapshot of the alignment after one filter step, with derived angles and sigmas.
"""
