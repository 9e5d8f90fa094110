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
The node's site from ``sensor_msgs/NavSatFix`` on ``fix`` when ``latitude_deg`` is not set.

Without ``latitude_deg`` (and with ``wait_for_fix``) the node starts with a placeholder
site, uses no IMU sample and says "waiting for a position" until the first valid fix
(``status >= STATUS_FIX``, finite latitude and longitude); then it aligns at that fix's
latitude, longitude and height (a NaN altitude keeps ``height_m``). An explicit
``latitude_deg`` wins, also when set while waiting; a fix more than 1 deg from it is a warning,
given once. ROS-free: the node passes the message fields in.
"""

import dataclasses
import math

from insalign_ros.options import position

PLACEHOLDER_LATITUDE_DEG = 0.0
"""Latitude of the aligner built before the fix; it never sees a sample."""


class FixInput:
    """Whether the node waits for a fix, and what a fix message means for it."""

    def __init__(self, values: dict, topic: str = 'fix'):
        self.waiting = values.get('latitude_deg') is None and bool(values.get('wait_for_fix'))
        self.topic = topic
        self.received = self.invalid = 0
        self.position = None
        """The :class:`~insalign_ros.options.position.Position` taken from the fix."""
        self._far_warned = False

    def start_values(self, values: dict) -> dict:
        """Return the parameter values to build the node's settings from (placeholder site)."""
        if not self.waiting:
            return values  # without latitude_deg and wait_for_fix: today's clear error
        return dict(values, latitude_deg=PLACEHOLDER_LATITUDE_DEG)

    def site_text(self, latitude_deg: float) -> str:
        """Return where the node aligns, for its start-up log line."""
        if self.waiting:
            return (f'the site of the first valid NavSatFix on {self.topic} (no latitude_deg '
                    'parameter: waiting for a position)')
        return f'latitude {latitude_deg:g} deg'

    def parameters_set(self, names) -> None:
        """Stop waiting when latitude_deg is set: an explicit latitude wins over a fix."""
        if 'latitude_deg' in names:
            self.waiting = False

    def reading(self, status: int, latitude_deg: float, longitude_deg: float,
                altitude_m: float, values: dict):
        """
        Take one fix; return None, ``('position', text, values)`` or ``('far', text, None)``.

        ``values``: the node's parameter values now; 'position' gives them with the site of
        this fix (the node checks them, then calls :meth:`start`), 'far' is the warning about
        an explicit latitude.
        """
        self.received += 1
        if not position.valid_fixes(status, latitude_deg, longitude_deg):
            self.invalid += 1
            return None
        if not self.waiting:
            if self._far_warned or values.get('latitude_deg') is None:
                return None
            text = position.far_warning(values['latitude_deg'], latitude_deg, self.topic)
            self._far_warned = bool(text)
            return ('far', text, None) if text else None
        height = float(altitude_m) if math.isfinite(altitude_m) else values['height_m']
        self.position = position.Position(
            float(latitude_deg), float(longitude_deg), height, 'fix', self.topic, fixes=1,
            rejected=self.invalid, spread_m=0.0, height_spread_m=0.0 if math.isfinite(
                altitude_m) else math.nan,
            height_source='fix' if math.isfinite(altitude_m) else 'parameter')
        site = dict(values, latitude_deg=self.position.latitude_deg,
                    longitude_deg=self.position.longitude_deg, height_m=height)
        return 'position', f'position from NavSatFix: {self.position.describe()}', site

    def start(self) -> None:
        """Stop waiting: the site of the fix passed the parameter checks."""
        self.waiting = False

    def refuse(self) -> None:
        """Go on waiting: the site of that fix failed the parameter checks."""
        self.invalid += 1
        self.position = None

    def summary(self, summary):
        """Return the status summary: while waiting, say so (and no floors of the placeholder)."""
        if not self.waiting:
            return summary
        seen = (f'{self.received} received, none a valid fix' if self.received
                else 'none received yet')
        text = (f'waiting for a position: `latitude_deg` {position.REQUIRED_TEXT}; it is taken '
                f'from the first valid sensor_msgs/NavSatFix on {self.topic} ({seen}), or set '
                'the parameter')
        return dataclasses.replace(summary, message=text, heading_floor_deg=math.nan,
                                   tilt_floor_deg=math.nan)
