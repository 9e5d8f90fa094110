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
The aligner's heading requests: a known or measured heading, checked before it is applied.

A request made before fine alignment is stored and applied when the filter starts; one the
gyrocompass contradicts (:mod:`heading_check`) is dropped unless forced, and the reason is
reported to the noise supervisor's checks. A request outlives a restart and is re-applied.
"""

import numpy as np

from insalign_ros.core.alignment import heading_check
from insalign_ros.core.config import HEADING_MODELS


class HeadingRequests:
    """The heading reference asked for (case 2), applied to the fine filter when there is one."""

    def __init__(self, config, noise):
        """
        Create an empty request.

        ``config``: the aligner's configuration (its default heading model); ``noise``: the
        noise supervisor a contradiction is reported to.
        """
        self._config = config
        self._noise = noise
        self.request = None
        """The (heading, sigma, model) asked for, or None."""
        self.force = False
        """Whether the request is applied even if the gyrocompass contradicts it."""

    @property
    def active(self) -> bool:
        """Whether a heading reference is in use (or waiting for fine alignment)."""
        return self.request is not None

    def set_heading(self, fine_filter, heading_rad, sigma_rad, model=None, force=False) -> str:
        """Store a known heading, apply it to ``fine_filter`` if any; say what happened."""
        heading = np.asarray(heading_rad, dtype=float)
        if not np.all(np.isfinite(heading)):
            raise ValueError(f'`heading` must be finite, got {heading_rad}')
        sigma = float(sigma_rad)
        if not (np.isfinite(sigma) and sigma > 0.0):
            raise ValueError(f'`sigma` must be a positive finite angle, got {sigma_rad}')
        model = self._config.heading_model if model is None else model
        if model not in HEADING_MODELS:
            raise ValueError(f'`model` must be one of {HEADING_MODELS}, got {model!r}')
        self.request = (heading, sigma, model)
        self.force = bool(force)
        if fine_filter is None:
            return 'heading stored; it is applied when fine alignment starts'
        problem = self._contradiction(fine_filter)
        if problem:
            return problem
        reset = fine_filter.set_heading(heading, sigma, model)
        return ('heading aiding started; INS heading re-initialized to the reference'
                if np.any(reset) else 'heading aiding started')

    def measurement(self, fine_filter, heading_rad, sigma_rad, model=None) -> str:
        """Apply a reading of a continuous heading source; the first one starts aiding."""
        model = self._config.heading_model if model is None else model
        request = self.request
        if request is None or request[2] != model or fine_filter is None \
                or fine_filter.heading_ref_rad is None:
            return self.set_heading(fine_filter, heading_rad, sigma_rad, model)
        heading = np.asarray(heading_rad, dtype=float)
        sigma = float(sigma_rad)
        if not (np.all(np.isfinite(heading)) and np.isfinite(sigma) and sigma > 0.0):
            raise ValueError('`heading` must be finite and `sigma` positive')
        self.request = (heading, sigma, model)
        fine_filter.update_reference(heading, sigma)
        return 'heading reading applied'

    def clear(self, fine_filter) -> str:
        """Drop the request and stop the filter's heading aiding (None: no filter yet)."""
        self.request = None
        if fine_filter is not None:
            fine_filter.clear_heading()
        return 'heading aiding stopped'

    def apply(self, fine_filter):
        """Apply a stored request to a filter that just started, unless it is contradicted."""
        if self.request is not None and not self._contradiction(fine_filter):
            fine_filter.set_heading(*self.request)

    def _contradiction(self, fine_filter) -> str:
        """Drop a heading request the gyrocompass contradicts (unless forced); say why."""
        heading, sigma, _ = self.request
        problem = '' if self.force else heading_check.contradiction(
            fine_filter, heading, sigma)
        if problem:
            self.request = None
            self._noise.add_check([problem])
        return problem
