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
The aligner's gyro-rate glue: a removed rate offset tracked, the Earth-rate check fed.

A fine interval's rotation follows the drift of a removed gyro offset
(:mod:`insalign_ros.core.motion.rate_offset`) while at rest. The coarse window and every fine
interval go to :mod:`earth_monitor` with the gyro ARW the data show; its warnings and fields go
to the noise supervisor's checks, and what it refuses or restarts is handed back to the aligner
as a reason.
"""


class RateChecks:
    """Track the rate offset, feed the Earth monitor, report its findings to the supervisor."""

    def __init__(self, rate_offset, earth, noise):
        """Keep the aligner's RateOffset, EarthMonitor and NoiseSupervisor."""
        self._rate_offset = rate_offset
        self._earth = earth
        self._noise = noise

    def track(self, rotvec_b, C_bb, dv_b, duration_s, at_rest):
        """Return an interval's (rotvec_b, C_bb), a removed offset's drift tracked at rest."""
        if not self._rate_offset.active:
            return rotvec_b, C_bb
        return self._rate_offset.track(rotvec_b, dv_b, duration_s, at_rest)

    def identified_arw(self) -> float:
        """Return the gyro ARW the data show [rad/sqrt(s)] (0 before any estimate)."""
        estimate = self._noise.identifier.estimate()
        return 0.0 if estimate is None else estimate.gyro_arw

    def window(self, f_all, w_raw, window, run_config, latitude_known):
        """Check a coarse window; return (refusal or '', the configuration to run with)."""
        checked = self._earth.window(f_all, w_raw, window.duration_s, run_config,
                                     window.angular_motion, latitude_known,
                                     self.identified_arw())
        self._noise.add_check(checked.warnings, checked.fields())
        if checked.refusal:
            return checked.refusal, run_config
        return '', self._earth.apply(run_config, checked)

    def interval(self, rotvec_b, dv_b, duration_s, at_rest, run_config) -> str:
        """Check one fine interval; return why the alignment must restart ('' if not)."""
        reason, warnings = self._earth.interval(rotvec_b, dv_b, duration_s, at_rest,
                                                run_config, self.identified_arw)
        if warnings or self._earth.checked:
            self._noise.add_check(warnings, self._earth.fields)
        return reason
