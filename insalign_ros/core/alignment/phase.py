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
"""The phases of the streaming aligner (no numpy: the service CLI names them too)."""

import enum


class Phase(enum.IntEnum):
    """Phase of the streaming aligner; the values are AlignmentStatus.PHASE_*."""

    WAITING_FOR_DATA = 0
    COARSE = 1
    FINE = 2
    ALIGNED = 3

    @property
    def word(self) -> str:
        """Return the phase as reported: 'waiting_for_data', 'coarse', 'fine', 'aligned'."""
        return self.name.lower()
