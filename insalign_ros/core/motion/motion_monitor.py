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
Motion events of the aligner: when the IMU moves, for how long, and when that is too long.

An interval is *moving* when the stationarity detector says so or, as a second opinion, when
the ZUPT innovation gate rejects it (a constant velocity is invisible to the detector). A
motion event runs from the first moving interval to the next interval whose ZUPT is applied
in every run. While it runs the filter coasts (INS and covariance only); it restarts the
alignment only when

- the event lasts longer than ``max_motion_s``: the INS drift is then outside what the
  filter was built for; or
- the detector calls the IMU at rest but ``motion_reset_count`` ZUPTs in a row are still
  rejected: the INS velocity does not return to zero, so the body moves at constant velocity
  or the INS error is beyond the filter's linear range.
"""

import numpy as np


class MotionMonitor:
    """Counts motion events and their durations; says when one forces a restart."""

    def __init__(self, max_motion_s: float, reset_count: int):
        self.max_motion_s = float(max_motion_s)
        self.reset_count = int(reset_count)
        self.events = 0
        """Motion events since start-up (restarts do not clear it)."""
        self.durations_s = []
        """Durations of the finished events [s]."""
        self.moving = False
        """True while an event runs."""
        self._start_ns = None
        self._gate_only = None

    @property
    def current_s(self) -> float:
        """Duration of the running event so far [s] (0 at rest)."""
        return 0.0 if self._start_ns is None else (self._last_ns - self._start_ns) * 1e-9

    @property
    def total_s(self) -> float:
        """Time spent moving since start-up [s], the running event included."""
        return float(sum(self.durations_s)) + self.current_s

    def restart(self):
        """Start a new alignment: the gate history goes; a running event goes on."""
        self._gate_only = None

    def coarse_window(self, t_start_ns, t_end_ns, moving: bool):
        """Record a detector window of coarse alignment (no filter yet, nothing to restart)."""
        self._track(t_start_ns, t_end_ns, bool(moving))

    def interval(self, t_start_ns, t_end_ns, at_rest, accepted, velocity_n) -> str:
        """
        Record a filter interval; return why the alignment must restart, or ''.

        ``at_rest``: the detector's decision, ``accepted``: whether the ZUPT was applied, bool
        (runs,); ``velocity_n``: the INS velocity before the update, NED [m/s], (runs, 3).
        """
        at_rest = np.asarray(at_rest, dtype=bool)
        accepted = np.asarray(accepted, dtype=bool)
        if accepted.shape == (1,):  # one run: the same count on Python ints and bools
            accepted_one = bool(accepted[0])
            self._track(t_start_ns, t_end_ns, not accepted_one)
            gate_only = bool(at_rest.reshape(-1)[0]) and not accepted_one
            count = 0 if self._gate_only is None else self._gate_only[0]
            self._gate_only = [count + 1 if gate_only else 0]
            most = self._gate_only[0]
            gate_only = np.array([gate_only])
        else:
            self._track(t_start_ns, t_end_ns, not accepted.all())
            gate_only = at_rest & ~accepted
            self._gate_only = (np.where(gate_only, 1, 0) if self._gate_only is None
                               else np.where(gate_only, self._gate_only + 1, 0))
            most = np.max(self._gate_only)
        if self.moving and self.current_s > self.max_motion_s + 1e-9:
            return (f'moving for more than max_motion_s = {self.max_motion_s:g} s: the INS '
                    'drift is beyond what the filter keeps, alignment restarted')
        if most >= self.reset_count:
            speed = float(np.max(np.linalg.norm(velocity_n, axis=-1)[gate_only]))
            return (f'not at rest: the IMU looks still, but {self.reset_count} ZUPTs in a row '
                    f'were rejected (INS speed {speed:.3g} m/s): a constant-velocity move or an '
                    "INS error beyond the filter's linear range, alignment restarted")
        return ''

    def _track(self, t_start_ns, t_end_ns, moving):
        if moving and not self.moving:
            self.events += 1
            self.moving = True
            self._start_ns = int(t_start_ns)
        elif not moving and self.moving:
            self.durations_s.append((int(t_start_ns) - self._start_ns) * 1e-9)
            self.moving = False
            self._start_ns = None
        self._last_ns = int(t_end_ns)
