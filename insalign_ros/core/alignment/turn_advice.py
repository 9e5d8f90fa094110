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
What turning would buy: advice when the heading sigma is held up by the gyro bias.

At one position the heading sigma cannot fall below ``D_E / (Omega cos L)``. When it is near
that floor, the filter's own covariance is propagated (:func:`~.multi_position.sequence_bound`,
from the filter's ``P``) over "turn 180 deg in place, then rest" and over "stay", and the
shortest rest that gets most of the gain is advised: "heading limited by gyro bias (floor
4.9 deg): turn the vehicle ~180 deg in place and keep it still for 120 s to reach ~2.0 deg".
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.alignment import coarse

BIAS_LIMITED_RATIO = 1.5
"""The heading counts as bias-limited below this many times the single-position floor."""
MIN_GAIN = 0.7
"""Advise a turn only if it brings the heading sigma below this fraction of staying."""
RESTS_S = (60.0, 120.0, 180.0, 300.0)
"""Rest lengths after the turn that may be advised [s]."""
TURN_S = 10.0
"""Assumed duration of the turn [s] (propagated without updates)."""
BOUND_PERIOD_S = 10.0
"""ZUPT period of the prediction [s]: within 1 % of the filter's 1 s (tactical, 60-300 s
after the turn) at a tenth of the cost."""


@dataclasses.dataclass(frozen=True)
class TurnAdvice:
    """The advice for one run; angles [rad], times [s]."""

    floor_rad: float
    """Single-position heading floor ``D_E / (Omega cos L)`` of the filter's gyro-bias prior."""
    turn_deg: float
    """Turn to make about the vertical [deg]."""
    rest_s: float
    """Rest after the turn [s]."""
    reach_rad: float
    """Heading sigma predicted after the turn and the rest."""
    stay_rad: float
    """Heading sigma predicted for staying put as long."""

    @property
    def text(self) -> str:
        """Return the advice as one line."""
        return (f'heading limited by gyro bias (floor {math.degrees(self.floor_rad):.1f} deg): '
                f'turn the vehicle ~{self.turn_deg:.0f} deg in place and keep it still for '
                f'{self.rest_s:.0f} s to reach ~{math.degrees(self.reach_rad):.1f} deg')


def advise(P, heading_rad, heading_sd_rad, config, turn_deg=180.0):
    """
    Return a :class:`TurnAdvice` for one run, or None when turning would not help.

    ``P`` is the filter's covariance (at least the 12 paper states, SI, NED errors and
    body-frame biases), ``heading_rad`` its heading, ``heading_sd_rad`` the heading sigma now.
    """
    floor = coarse.heading_floor(config.gyro_bias_sd, config.latitude_rad)
    if not (math.isfinite(heading_sd_rad) and heading_sd_rad < BIAS_LIMITED_RATIO * floor):
        return None
    # Only when an advice is read (deferred): the bound's module is 6 ms of start-up.
    from insalign_ros.core.nav import multi_position
    figures = multi_position.SensorFigures.of(config)
    longest = max(RESTS_S)
    period = BOUND_PERIOD_S
    common = {'latitude_rad': config.latitude_rad, 'height_m': config.height_m,
              'period_s': period, 'zupt_sigma_mps': config.zupt_sigma_mps,
              'P0': np.asarray(P)[:12, :12]}
    turn = multi_position.sequence_bound(
        [multi_position.Rest(heading_rad, period),
         multi_position.Rest(heading_rad + math.radians(turn_deg), longest, TURN_S)],
        figures, **common)
    stay = multi_position.sequence_bound(
        [multi_position.Rest(heading_rad, period + TURN_S + longest)], figures, **common)
    t0 = period + TURN_S
    best = turn.heading_sd_at(t0 + longest)
    for rest_s in RESTS_S:
        reach = turn.heading_sd_at(t0 + rest_s)
        # The shortest rest that gets within 35 % of what the longest would.
        if reach <= 1.35 * best:
            break
    staying = stay.heading_sd_at(t0 + rest_s)
    if reach > MIN_GAIN * staying:
        return None
    return TurnAdvice(floor, float(turn_deg), rest_s, reach, staying)


class TurnAdvisor:
    """Advice for the newest solution, recomputed at most every ``period_s`` of data."""

    def __init__(self, config, period_s=60.0):
        """``config``: the filter's configuration (bias priors, noise, latitude)."""
        self.config = config
        self.period_s = float(period_s)
        self._last = (-math.inf, None)

    def advice(self, fine_filter, elapsed_s, run=0):
        """Return the TurnAdvice (or None) for ``run`` of a filter at ``elapsed_s`` [s]."""
        result = self.deferred(fine_filter, elapsed_s, run)
        return result() if callable(result) else result

    def deferred(self, fine_filter, elapsed_s, run=0):
        """
        Return :meth:`advice` as a callable that computes it on its first call, or None.

        The filter's state is taken now; the two covariance sequences (about 40 Kalman steps)
        run only if someone asks: a bag aligned in bulk keeps one solution of thousands.
        """
        if not fine_filter.heading_known or fine_filter.heading_ref_rad is not None:
            return None
        if elapsed_s - self._last[0] < self.period_s:
            return self._last[1]
        heading_sd = float(np.sqrt(fine_filter.heading_variance()[run]))
        result = _Deferred(advise, fine_filter.P[run].copy(), float(fine_filter.heading_rad[run]),
                           heading_sd, fine_filter.config)
        self._last = (elapsed_s, result)
        return result


class _Deferred:
    """A call of ``function(*args)`` made on first use, its result kept."""

    def __init__(self, function, *args):
        self._call = (function, args)
        self._result = None

    def __call__(self):
        if self._call is not None:
            function, args = self._call
            self._result, self._call = function(*args), None
        return self._result
