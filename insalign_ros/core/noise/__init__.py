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
Which IMU is this? Noise identification, offline and online.

Allan deviation (offline, ``insalign characterize``), noise classes, plausibility, bias
instability, online identification, the NIS monitor and the supervisor that applies them to a
running filter.

Modules:

- ``allan``: Noise identification of an IMU at rest: Allan deviation and the IEEE-952-style fit.
- ``allan_fit``: The IEEE-952-style reading of one axis's Allan deviation (see
  :mod:`insalign_ros.core.noise.allan`).
- ``allan_theory``: Closed-form Allan variances of the simulator's error processes (IEEE Std 952,
  Annex C).
- ``bias_instability``: Bias instability seen in the rest data, as the bias random walk the
  filter's Q needs.
- ``classes``: Noise classes of IMUs: what identified white noise says about the turn-on biases.
- ``nis_monitor``: Consistency monitor on the innovations: does the noise model match this IMU.
- ``online``: ``noise: auto``: the white noise of the IMU identified from the data while it aligns.
- ``plausibility``: Warnings on rest data that look like a unit or frame mistake.
- ``supervisor``: The aligner's noise model over time: identified (``noise: auto``), monitored,
  adapted.
"""
