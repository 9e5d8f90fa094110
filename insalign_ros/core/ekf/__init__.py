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
The fine-alignment error-state EKF, its heading reference, process noise and zero-rate aid.

The state layout (``N_STATES``, ``HEADING_REF``) is defined here, once.

Modules:

- ``fine_filter``: The closed-loop error-state EKF of the paper (eq. 19-36), batched over runs;
  composed of the parts below.
- ``discretization``: Phi and Qd of an interval (Van Loan), reused while F barely moves.
- ``feedback``: The closed loop's attitude feedback (whole and tilt part) and re-orthonormalizing.
- ``heading_reference``: The heading reference (case 2) and its measurement row; the heading
  reset and the heading-state functions on the filter's explicit state.
- ``interval_motion``: The runs that moved over an interval and the specific force of their F.
- ``measurements``: The ZUPT rows, their stacking with the heading row and the gate's ZUPT NIS.
- ``process_noise``: Qc, its inflation and version; inflation and wider bias priors of P.
- ``single_run``: The filter step's single-run fast paths (3-D maths on floats).
- ``single_run_step``: One run's predict and update on 2-D arrays (the batched bits).
- ``zero_rate``: The zero-angular-rate aid: at rest the true attitude is constant.
- ``zero_rate_noise``: Its measurement noise, identified from its innovations.
"""

from insalign_ros.core.nav import error_model

N_STATES = error_model.N_STATES + 1
"""State size of the fine filter: the paper's 12 states plus the heading-reference error."""
HEADING_REF = error_model.N_STATES
"""Index of the heading-reference error state (after ``error_model``'s DV, PHI, BA, BG)."""
