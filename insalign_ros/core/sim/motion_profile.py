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
Motion scenarios for the simulator: a vehicle that rests, is knocked, turns and drives.

A scenario is a list of segments, in the manner of gnss-ins-sim's motion definitions (each
row a duration and a command), but with closed-form commands so that the truth is a smooth
function of time and does not depend on the sample rate or on how a record is cut into blocks:

=========  ==============================================================================
``rest``   nothing moves
``knock``  a push of peak ``accel_mps2`` along a vehicle axis, one sine period (velocity
           ``A T/(2 pi) (1 - cos)``, back to zero), and a yaw excursion of ``yaw_deg`` that
           returns (``Y (1 - cos) / 2``)
``turn``   turn in place by ``angle_deg`` (raised-cosine rate: starts and ends at zero rate;
           ``abrupt: 1``: a constant rate that starts and stops in one sample, as a real
           turntable or a hand does)
``drive``  forward acceleration ``accel_mps2`` (constant; negative brakes) while the heading
           changes by ``turn_deg`` at a constant rate; the speed carries to the next segment
``shake``  a moving start: ``accel_mps2 cos(2 pi accel_hz t)`` along a vehicle axis (velocity
           ``A / (2 pi f) sin``) and a yaw of ``yaw_deg sin(2 pi yaw_hz t)``; whole periods
``index``  multi-position north finding: ``count`` times a ``turn`` by ``angle_deg`` lasting
           ``turn_s``, each followed by ``rest_s`` of rest (it expands to those segments; its
           duration is ``count (turn_s + rest_s)``)
=========  ==============================================================================

The vehicle frame is level: forward is the horizontal direction of the IMU's body x at rest,
turned by the accumulated yaw; right is 90 deg clockwise from it; down is down. The IMU keeps its
mounting (roll, pitch) and yaws about the local vertical with the vehicle, so its true heading is
the rest heading plus :meth:`MotionProfile.yaw_rad`. The IMU sits at the turning point (no
lever arm); the position is not integrated (a 30 s drive moves < 100 m: Earth rate and gravity
change by < 1e-5 relative), while the velocity enters Coriolis and transport rate.
"""

import dataclasses
import math

import numpy as np

KINDS = ('rest', 'knock', 'turn', 'drive', 'shake', 'index')
"""Segment kinds."""
AXES = {'x': 0, 'y': 1, 'z': 2}
"""Vehicle axes of a push: forward, right, down."""
_FIELDS = {
    'rest': {},
    'knock': {'accel_mps2': 1.5, 'yaw_deg': 0.0, 'axis': 'x'},
    'turn': {'angle_deg': 90.0, 'abrupt': 0.0},
    'drive': {'accel_mps2': 0.0, 'turn_deg': 0.0},
    'shake': {'accel_mps2': 0.0, 'accel_hz': 2.0, 'axis': 'x', 'yaw_deg': 0.0, 'yaw_hz': 0.2},
    'index': {'angle_deg': 180.0, 'count': 1.0, 'turn_s': 10.0, 'rest_s': 0.0},
}
_DEFAULT_DURATION_S = {'knock': 2.0, 'turn': 5.0}


@dataclasses.dataclass(frozen=True)
class Segment:
    """One command of a scenario; times [s], accelerations [m/s^2], angles [deg]."""

    kind: str
    duration_s: float
    params: tuple = ()
    """(name, value) pairs of the kind's parameters (see the module table)."""
    start_s: float | None = None
    """Start time [s]; None: right after the previous segment."""

    def param(self, name):
        """Return a parameter's value (the kind's default when not given)."""
        return dict(self.params).get(name, _FIELDS[self.kind][name])

    @classmethod
    def make(cls, kind, duration_s=None, start_s=None, **params) -> 'Segment':
        """Build and validate a segment; ValueError names the bad field."""
        if kind not in KINDS:
            raise ValueError(f'motion segment kind must be one of {KINDS}, got {kind!r}')
        unknown = set(params) - set(_FIELDS[kind])
        if unknown:
            raise ValueError(f'`{kind}` segment: unknown field(s) {sorted(unknown)}; known: '
                             f'{sorted(_FIELDS[kind]) + ["at", "duration_s"]}')
        if kind == 'index':
            duration_s = _index_duration(kind, duration_s, params)
        if duration_s is None:
            if kind not in _DEFAULT_DURATION_S:
                raise ValueError(f'`{kind}` segment needs `duration_s`')
            duration_s = _DEFAULT_DURATION_S[kind]
        duration_s = float(duration_s)
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f'`{kind}` segment: `duration_s` must be positive, got {duration_s}')
        if start_s is not None:
            start_s = float(start_s)
            if not (math.isfinite(start_s) and start_s >= 0.0):
                raise ValueError(f'`{kind}` segment: `at` must be >= 0 s, got {start_s}')
        clean = []
        for name, value in sorted(params.items()):
            if name == 'axis':
                if value not in AXES:
                    raise ValueError(f'`{kind}` segment: `axis` must be x, y or z, got {value!r}')
            else:
                value = float(value)
                if not math.isfinite(value):
                    raise ValueError(f'`{kind}` segment: `{name}` must be finite')
                if name.endswith('_hz') and value <= 0.0:
                    raise ValueError(f'`{kind}` segment: `{name}` must be positive')
            clean.append((name, value))
        segment = cls(kind, duration_s, tuple(clean), start_s)
        if kind == 'shake':
            for name in ('accel_hz', 'yaw_hz'):
                periods = segment.param(name) * duration_s
                if abs(periods - round(periods)) > 1e-9 * max(1.0, periods):
                    raise ValueError(f'`shake` segment: `duration_s` must hold whole periods of '
                                     f'`{name}` (got {periods:g}), so that it ends at rest')
        return segment


def _index_duration(kind, duration_s, params) -> float:
    """Return an ``index`` segment's duration ``count (turn_s + rest_s)`` [s], checked."""
    fields = {**_FIELDS[kind], **{k: float(v) for k, v in params.items()
                                  if k in _FIELDS[kind]}}
    count, turn_s, rest_s = fields['count'], fields['turn_s'], fields['rest_s']
    if not (count >= 1 and count == round(count)):
        raise ValueError(f'`index` segment: `count` must be a whole number >= 1, got {count:g}')
    if not (math.isfinite(turn_s) and turn_s > 0.0 and math.isfinite(rest_s) and rest_s >= 0.0):
        raise ValueError('`index` segment: `turn_s` must be positive and `rest_s` >= 0')
    total = count * (turn_s + rest_s)
    if duration_s is not None and abs(float(duration_s) - total) > 1e-9 * total:
        raise ValueError(f'`index` segment: `duration_s` is count (turn_s + rest_s) = {total:g} '
                         f's, got {duration_s}')
    return total


def expand(segments) -> list:
    """Replace every ``index`` segment by its turns and rests; the others pass unchanged."""
    out = []
    for segment in segments:
        if segment.kind != 'index':
            out.append(segment)
            continue
        start = segment.start_s
        for _ in range(int(round(segment.param('count')))):
            out.append(Segment.make('turn', segment.param('turn_s'), start,
                                    angle_deg=segment.param('angle_deg')))
            start = None
            if segment.param('rest_s') > 0.0:
                out.append(Segment.make('rest', segment.param('rest_s')))
    return out


def parse_segment(text: str) -> Segment:
    """
    Parse a segment from a flag: ``kind[,at=S][,duration_s=S][,name=value...]``.

    Example: ``knock,at=300,accel_mps2=1.5,yaw_deg=10``.
    """
    parts = [p.strip() for p in str(text).split(',') if p.strip()]
    if not parts:
        raise ValueError('empty motion segment')
    fields = {}
    for part in parts[1:]:
        name, sep, value = part.partition('=')
        if not sep:
            raise ValueError(f'motion segment {text!r}: expected name=value, got {part!r}')
        fields[name.strip()] = value.strip()
    return segment_from_mapping({'type': parts[0], **fields})


def segment_from_mapping(mapping) -> Segment:
    """
    Build a segment from a mapping (a YAML list entry).

    Keys: ``type``, optional ``at`` and ``duration_s``, and the kind's fields.
    """
    fields = dict(mapping)
    kind = fields.pop('type', None)
    start = fields.pop('at', None)
    duration = fields.pop('duration_s', None)
    return Segment.make(kind, duration, start, **fields)


def load_scenario(path) -> list:
    """Segments from a YAML file: a list of mappings, or a mapping with a ``segments`` list."""
    import yaml  # lazily: only scenario files need it
    with open(path, encoding='utf-8') as stream:
        data = yaml.safe_load(stream)
    if isinstance(data, dict):
        data = data.get('segments')
    if not isinstance(data, list) or not all(isinstance(s, dict) for s in data):
        raise ValueError(f'{path}: a motion scenario is a list of segments (mappings with '
                         '`type`), optionally under `segments:`')
    return [segment_from_mapping(s) for s in data]


class MotionProfile:
    """
    The closed-form trajectory of a scenario: yaw and NED velocity at any time.

    Parameters
    ----------
    segments : list of Segment
        In order; a segment with ``start_s`` starts then (the gap before it is rest), one
        without starts where the previous one ends. Overlaps raise ValueError. ``index``
        segments are expanded (:func:`expand`).

    """

    def __init__(self, segments):
        segments = expand(segments)
        self.segments = []
        t = 0.0
        psi, speed = 0.0, 0.0
        self._table = []  # (t0, t1, segment, yaw at start [rad], speed at start [m/s])
        for segment in segments:
            t0 = t if segment.start_s is None else segment.start_s
            if t0 < t - 1e-9:
                raise ValueError(f'motion segment `{segment.kind}` at {t0:g} s overlaps the '
                                 f'previous one (ends at {t:g} s)')
            t1 = t0 + segment.duration_s
            self._table.append((t0, t1, segment, psi, speed))
            self.segments.append(segment)
            psi += self._segment_yaw(segment, np.array([segment.duration_s]))[0]
            if segment.kind == 'drive':
                speed += segment.param('accel_mps2') * segment.duration_s
            t = t1
        self.end_s = t
        self.final_yaw_rad = psi
        self.final_speed_mps = speed

    @property
    def moves(self) -> bool:
        """Whether any segment is not rest."""
        return any(s.kind != 'rest' for s in self.segments)

    def motion_intervals(self) -> list:
        """(start, end) [s] of every segment that is not rest."""
        return [(t0, t1) for t0, t1, s, _, _ in self._table if s.kind != 'rest']

    # -- evaluation ---------------------------------------------------------------------
    @staticmethod
    def _segment_yaw(segment, tau):
        """Yaw change since the segment start [rad] at local times ``tau`` [s]."""
        T = segment.duration_s
        if segment.kind == 'knock':
            return math.radians(segment.param('yaw_deg')) * 0.5 * (1.0 - np.cos(
                2.0 * np.pi * tau / T))
        if segment.kind == 'turn':
            u = tau / T
            if segment.param('abrupt'):
                return math.radians(segment.param('angle_deg')) * u
            return math.radians(segment.param('angle_deg')) * (u - np.sin(2.0 * np.pi * u)
                                                               / (2.0 * np.pi))
        if segment.kind == 'drive':
            return math.radians(segment.param('turn_deg')) * tau / T
        if segment.kind == 'shake':
            return math.radians(segment.param('yaw_deg')) * np.sin(
                2.0 * np.pi * segment.param('yaw_hz') * tau)
        return np.zeros_like(tau)

    @staticmethod
    def _segment_push(segment, tau):
        """Velocity of the push [m/s] along its vehicle axis at local times ``tau``."""
        if segment.kind == 'knock':
            T = segment.duration_s
            return segment.param('accel_mps2') * T / (2.0 * np.pi) * (
                1.0 - np.cos(2.0 * np.pi * tau / T))
        if segment.kind == 'shake':
            w = 2.0 * np.pi * segment.param('accel_hz')
            return segment.param('accel_mps2') / w * np.sin(w * tau)
        return np.zeros_like(tau)

    def yaw_rad(self, t_s) -> np.ndarray:
        """Accumulated vehicle yaw (heading change, clockwise) [rad] at ``t_s``, shape (n,)."""
        return self.evaluate(t_s, 0.0)[0]

    def evaluate(self, t_s, heading0_rad):
        """
        Yaw change [rad], shape (n,), and NED velocity [m/s], shape (n, 3), at ``t_s`` [s].

        ``heading0_rad`` is the heading of the vehicle's forward axis at rest (the IMU's).
        """
        t_s = np.asarray(t_s, dtype=float)
        yaw = np.full(t_s.shape, 0.0)
        speed = np.zeros(t_s.shape)
        push = np.zeros(t_s.shape + (3,))
        push_heading = np.zeros(t_s.shape)
        for t0, t1, segment, psi0, speed0 in self._table:
            inside = (t_s >= t0) & (t_s < t1)
            after = t_s >= t1
            if segment.kind != 'rest':
                tau = t_s[inside] - t0
                yaw[inside] = psi0 + self._segment_yaw(segment, tau)
                speed[inside] = speed0
                if segment.kind == 'drive':
                    speed[inside] += segment.param('accel_mps2') * tau
                elif segment.kind in ('knock', 'shake'):
                    push[inside, AXES[segment.param('axis')]] = self._segment_push(segment, tau)
                    push_heading[inside] = heading0_rad + psi0
            else:
                yaw[inside] = psi0
                speed[inside] = speed0
            if not np.any(after):
                continue
            yaw[after] = psi0 + self._segment_yaw(segment, np.array([segment.duration_s]))[0]
            speed[after] = speed0 + (segment.param('accel_mps2') * segment.duration_s
                                     if segment.kind == 'drive' else 0.0)
        heading = heading0_rad + yaw
        v_n = np.zeros(t_s.shape + (3,))
        v_n[..., 0] = speed * np.cos(heading)
        v_n[..., 1] = speed * np.sin(heading)
        c, s = np.cos(push_heading), np.sin(push_heading)
        v_n[..., 0] += c * push[..., 0] - s * push[..., 1]
        v_n[..., 1] += s * push[..., 0] + c * push[..., 1]
        v_n[..., 2] += push[..., 2]
        return yaw, v_n
