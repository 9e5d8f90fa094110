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
Where the aligner's latitude, longitude and height come from: the options, or GNSS fixes.

``latitude_deg`` given explicitly wins; without it the position is taken from
``sensor_msgs/NavSatFix`` fixes (``insalign align``: the median of every fix of the bag with
``status >= STATUS_FIX``, its spread reported; the node: its first valid fix). A fix more than
:data:`FAR_DEG` from an explicit latitude is a warning, not an override: the gyrocompass
heading depends on cos(latitude), so a wrong site is worth saying. ROS-free.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.nav import earth
from insalign_ros.options import ConfigError
from insalign_ros.options.align import OPTIONS_BY_NAME

STATUS_FIX = 0
"""``sensor_msgs/NavSatStatus.STATUS_FIX``: statuses >= it are fixes (-1: no fix)."""
FAR_DEG = 1.0
"""An explicit latitude this far from a fix [deg] is reported."""
REQUIRED_TEXT = 'is required: heading from gyrocompassing needs it (cos L)'
"""The error of a missing latitude (as :func:`insalign_ros.options.align.check_values`)."""


@dataclasses.dataclass(frozen=True)
class Position:
    """The site the aligner runs at, and where it came from."""

    latitude_deg: float
    longitude_deg: float
    height_m: float
    source: str
    """'parameters' (the options) or 'fix' (NavSatFix)."""
    topic: str = ''
    fixes: int = 0
    """Valid fixes used."""
    rejected: int = 0
    """Fixes dropped: status < STATUS_FIX, or a non-finite or out-of-range position."""
    spread_m: float = math.nan
    """Largest horizontal distance of a used fix from the median [m]."""
    height_spread_m: float = math.nan
    """Largest height difference of a used fix from the median [m] (NaN: no altitude)."""
    height_source: str = ''
    """'fix', 'parameter' or 'default' (the fixes had no altitude)."""

    def describe(self) -> str:
        """Return one line for people: the site and its source."""
        site = (f'latitude {self.latitude_deg:.7f} deg, longitude {self.longitude_deg:.7f} '
                f'deg, height {self.height_m:.2f} m')
        if self.source != 'fix':
            return f'{site} (parameters)'
        spread = f'spread {self.spread_m:.2f} m horizontal'
        if self.height_source == 'fix':
            spread += f', {self.height_spread_m:.2f} m vertical'
        else:
            spread += f'; height from the {self.height_source}'
        what = 'first valid fix' if self.fixes == 1 else f'median of {self.fixes} fixes'
        dropped = f', {self.rejected} without a fix dropped' if self.rejected else ''
        return f'{site} (NavSatFix {self.topic}: {what}{dropped}; {spread})'

    def as_dict(self) -> dict:
        """Return the JSON fields of ``insalign align --json``."""
        fields = {'position_source': self.source, 'position_text': self.describe()}
        if self.source == 'fix':
            fields['position_fix'] = {
                'topic': self.topic, 'fixes': self.fixes, 'rejected': self.rejected,
                'spread_m': self.spread_m, 'height_spread_m': _finite_or_none(
                    self.height_spread_m), 'height_source': self.height_source}
        return fields


def _finite_or_none(value):
    return float(value) if math.isfinite(value) else None


def valid_fixes(status, latitude_deg, longitude_deg) -> np.ndarray:
    """Return a mask of the usable fixes: status >= STATUS_FIX, finite lat/lon in range."""
    lat, lon = np.asarray(latitude_deg, float), np.asarray(longitude_deg, float)
    with np.errstate(invalid='ignore'):
        return ((np.asarray(status) >= STATUS_FIX) & np.isfinite(lat) & np.isfinite(lon)
                & (np.abs(lat) <= 90.0) & (np.abs(lon) <= 180.0))


def from_fixes(fixes: dict, given: dict = None) -> Position:
    """
    Return the median position of the valid fixes (arrays of :func:`bag.navsat.read_fixes`).

    ``given``: options given explicitly (``longitude_deg``, ``height_m``) win over the fixes.
    Raises ``ValueError`` naming the cause when no fix is valid.
    """
    given = given or {}
    ok = valid_fixes(fixes['status'], fixes['latitude_deg'], fixes['longitude_deg'])
    total = int(ok.size)
    if not ok.any():
        statuses = sorted(set(np.asarray(fixes['status']).tolist()))
        raise ValueError(f'none of the {total} NavSatFix messages on {fixes["topic"]} is a '
                         f'valid fix (status >= STATUS_FIX with a finite position; statuses '
                         f'seen: {statuses})')
    lat = np.asarray(fixes['latitude_deg'], float)[ok]
    lon = np.asarray(fixes['longitude_deg'], float)[ok]
    alt = np.asarray(fixes['altitude_m'], float)[ok]
    lat0, lon0 = float(np.median(lat)), float(np.median(lon))
    alt = alt[np.isfinite(alt)]
    if 'height_m' in given:
        height, height_source = float(given['height_m']), 'parameter'
    elif alt.size:
        height, height_source = float(np.median(alt)), 'fix'
    else:
        height, height_source = OPTIONS_BY_NAME['height_m'].default, 'default'
    r_m, r_n = earth.radii_of_curvature(math.radians(lat0))
    north = np.radians(lat - lat0) * (r_m + height)
    east = np.radians((lon - lon0 + 180.0) % 360.0 - 180.0) * (r_n + height) * math.cos(
        math.radians(lat0))
    spread = float(np.max(np.hypot(north, east)))
    height_spread = float(np.max(np.abs(alt - np.median(alt)))) if alt.size else math.nan
    return Position(lat0, float(given.get('longitude_deg', lon0)), height, 'fix',
                    fixes['topic'], int(ok.sum()), total - int(ok.sum()), spread,
                    height_spread, height_source)


def far_warning(latitude_deg: float, fix_latitude_deg: float, topic: str) -> str:
    """Return a warning if an explicit latitude is more than FAR_DEG from a fix ('' if not)."""
    if abs(latitude_deg - fix_latitude_deg) <= FAR_DEG:
        return ''
    return (f'latitude_deg {latitude_deg:g} deg is {abs(latitude_deg - fix_latitude_deg):.2f} '
            f'deg from the NavSatFix on {topic} ({fix_latitude_deg:.5f} deg): the explicit '
            'value is used; check the site')


def missing_error(why: str) -> ConfigError:
    """Return the error of no latitude at all: today's text, and why no fix could give it."""
    return ConfigError(OPTIONS_BY_NAME['latitude_deg'], f'{REQUIRED_TEXT}; {why}')


def resolve(values: dict, fixes) -> tuple:
    """
    Return ``(values, position, warnings)``: the option values with the site filled in.

    ``values``: the options given explicitly (as :func:`options.align.values_from_args`);
    ``fixes``: the arrays of :func:`insalign_ros.bag.navsat.read_fixes`, or None (no
    NavSatFix topic). Raises :class:`ConfigError` when neither gives a latitude.
    """
    values = dict(values)
    if values.get('latitude_deg') is not None:
        warnings = []
        if fixes is not None and valid_fixes(fixes['status'], fixes['latitude_deg'],
                                             fixes['longitude_deg']).any():
            text = far_warning(values['latitude_deg'], from_fixes(fixes).latitude_deg,
                               fixes['topic'])
            warnings += [text] if text else []
        default = {o: OPTIONS_BY_NAME[o].default for o in ('longitude_deg', 'height_m')}
        site = {o: values.get(o, default[o]) for o in default}
        position = Position(values['latitude_deg'], site['longitude_deg'], site['height_m'],
                            'parameters')
        return values, position, warnings
    if fixes is None:
        raise missing_error('the bag has no sensor_msgs/msg/NavSatFix topic to take it from '
                            '(pass --latitude-deg)')
    try:
        position = from_fixes(fixes, values)
    except ValueError as err:
        raise missing_error(f'{err} (pass --latitude-deg)') from None
    values.update(latitude_deg=position.latitude_deg, longitude_deg=position.longitude_deg,
                  height_m=position.height_m)
    return values, position, []


def from_bag(path, values: dict, topic=None) -> tuple:
    """
    Return :func:`resolve` with the fixes of a bag.

    ``BagReadError`` if they cannot be read; with an explicit latitude a fix topic that
    cannot be chosen (several, none named) only costs the far-from-the-fix check.
    """
    from insalign_ros.bag.navsat import BagReadError, read_fixes
    try:
        fixes = read_fixes(path, topic)
    except BagReadError:
        if values.get('latitude_deg') is None or topic is not None:
            raise
        fixes = None
    return resolve(values, fixes)
