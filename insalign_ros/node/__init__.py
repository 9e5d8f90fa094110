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
The live ``fine_alignment`` node and everything only it uses.

The node itself (``fine_alignment``), the streaming aligner wrapper (``live_alignment``), its
parameters (``params``), TF/executor helpers (``support``) and the crash-safe MCAP recorder
(``recorder``).
"""

import insalign_ros

insalign_ros.limit_blas_threads()  # before fine_alignment imports rclpy (and with it numpy)
