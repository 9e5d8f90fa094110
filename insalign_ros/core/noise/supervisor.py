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
The aligner's noise model over time: identified (``noise: auto``), monitored, adapted.

:class:`NoiseSupervisor` is the one object
:class:`~insalign_ros.core.alignment.aligner.StaticAligner` calls at three points:

1. the end of the coarse window (:meth:`~NoiseSupervisor.coarse_config`): with ``noise_auto``
   the white noise is identified from the window (:mod:`noise_online`) and the configuration of
   coarse and fine alignment gets those densities and the class's bias priors; implausible
   data are warned about (:mod:`plausibility`);
2. every completed filter interval (:meth:`~NoiseSupervisor.add_interval_data`): the
   identification is refined, and every ``REFINE_STEPS`` the filter's white noise follows it;
3. every filter step (:meth:`~NoiseSupervisor.after_step`): the NIS monitor
   (:mod:`nis_monitor`) and, on failure, its inflation of the filter's noise.
"""

import dataclasses

import numpy as np

from insalign_ros.core.nav import units
from insalign_ros.core.noise import online as noise_online, plausibility
from insalign_ros.core.noise.nis_monitor import NisMonitor

REFINE_STEPS = 60
"""Filter steps between refinements of the identified white noise."""


class NoiseSupervisor:
    """Identification, consistency monitoring and adaptation for one aligner."""

    def __init__(self, config):
        self.config = config
        # Identification needs the coarse window: with a given initial attitude there is none,
        # and the figures are used as given (the report says so).
        self.auto = bool(config.noise_auto) and config.coarse_duration_s > 0.0
        self.identifier = noise_online.NoiseIdentifier()
        self.monitor = NisMonitor()
        self.report = None if self.auto else noise_online.given_report(
            config, 'given figures' if not config.noise_auto else
            'given figures (noise auto needs a coarse window)')
        self._summary = None
        self._raw = []  # interval data not yet in the identifier (see add_interval_data)
        self._warnings = []
        self._checks = {}
        self._steps = 0
        self._uncommitted = 0  # steps whose queued interval data are not yet taken in
        self._at_rest = []  # per uncommitted step: was its interval at rest (for every run)?
        self._unqueued = False
        self._last_at_rest = True
        self._filter_noise = None  # (accel_vrw, gyro_arw) the filter runs with

    @property
    def warnings(self) -> list:
        """Warnings so far (plausibility, consistency), each once, oldest first."""
        text = self.monitor.warning()
        return self._warnings + ([text] if text else [])

    def _warn(self, text):
        """
        Add a warning, replacing one of the same kind.

        Add a warning; one of the same kind (the same first two words) is
        replaced by the newer one (a coarse window extended or restarted says it again).
        """
        if not text or text in self._warnings:
            return
        kind = text.split()[:2]
        self._warnings = [w for w in self._warnings if w.split()[:2] != kind] + [text]
        self._summary = None

    def add_check(self, warnings, fields=None):
        """Take a data check's warnings and its status fields (``earth_check`` in the summary)."""
        for text in warnings:
            self._warn(text)
        if fields is not None:
            self._checks = dict(fields)
        self._summary = None

    def coarse_config(self, f_b, omega_ib_b, dt_s):
        """Return the configuration for a finished coarse window (runs, n, 3 FRD; dt (n,))."""
        # Identified in both modes (1000 samples: cheap); only auto tunes the filter with it.
        self.identifier = noise_online.NoiseIdentifier()
        self._raw = []  # kept interval data of a previous fine alignment belong to it
        self.identifier.add_samples(f_b, omega_ib_b, dt_s)
        block = max(1, int(round(self.config.filter_period_s / max(dt_s.mean(), 1e-9))))
        k = f_b.shape[1] // block
        if k >= 2:
            shape = (f_b.shape[0], k, block, 3)
            w = dt_s[:k * block].reshape(1, k, block, 1)
            dv = (f_b[:, :k * block].reshape(shape) * w).sum(axis=2)
            rotvec = (omega_ib_b[:, :k * block].reshape(shape) * w).sum(axis=2)
            self.identifier.add_periods(dv, rotvec, w.sum(axis=2).reshape(-1))
        estimate = self.identifier.estimate()
        for text in plausibility.rest_warnings(f_b.mean(axis=1), omega_ib_b.mean(axis=1),
                                               estimate):
            self._warn(text)
        if not self.auto:
            self._warn(plausibility.given_figures_warning(self.config, estimate))
            return self.config
        if estimate is None:
            return self.config
        tuned, self.report = noise_online.auto_config(self.config, estimate)
        self._summary = None
        self._filter_noise = (tuned.accel_vrw, tuned.gyro_arw)
        self._bias_rw = (tuned.accel_bias_rw, tuned.gyro_bias_rw)  # the class's, in Q
        self._class_rw = self._bias_rw
        self._prior_added = np.zeros(2)
        self.identifier.restart()  # fine data do not follow the window's last block
        return tuned

    def start_filter(self, fine_filter):
        """Carry the inflation the monitor found over to a new filter."""
        self.monitor.restart()
        self._steps = self._uncommitted = 0
        self._at_rest = []
        self._last_at_rest = True  # a new filter follows a coarse window at rest
        if self.monitor.inflation != 1.0:
            fine_filter.inflate_noise(self.monitor.inflation)

    def add_interval_data(self, f_b, omega_ib_b, dt_s, dv_b, rotvec_b, duration_s, starts):
        """
        Keep the samples and increments of completed intervals for the identification.

        Samples (runs, n, 3) and the increments (runs, k, 3) of ``k`` completed intervals
        (``starts``: index of each interval's first sample). They are kept raw and taken in at
        the next refinement, one interval per filter step since the last (:meth:`after_step`),
        so a bag in one call and the live node's sample-by-sample feed give the same
        estimates, and the live node pays the numpy calls once per refinement.
        """
        if self.auto:
            self._raw.append((f_b, omega_ib_b, dt_s, dv_b, rotvec_b, duration_s, starts))

    def _absorb(self):
        """Queue the kept raw data in the identifier (in order, intervals labelled)."""
        if not self._raw:
            return
        raw, self._raw = self._raw, []
        labels, offset = [], 0
        for _, _, dt_s, _, _, _, starts in raw:
            label = np.zeros(dt_s.size, dtype=np.int64)
            label[starts[1:]] = 1
            labels.append(np.cumsum(label) + offset)
            offset = int(labels[-1][-1]) + 1

        def joined(i, axis):
            return raw[0][i] if len(raw) == 1 else np.concatenate([r[i] for r in raw], axis)

        self.identifier.add_samples(joined(0, 1), joined(1, 1), joined(2, 0),
                                    np.concatenate(labels))
        self.identifier.add_periods(joined(3, 1), joined(4, 1), joined(5, 0), queued=True)

    def unqueued_step(self):
        """Note that the next step's interval was not queued (a partial one at a gap)."""
        self._uncommitted -= 1
        self._unqueued = True

    def restart_intervals(self):
        """Forget the last samples at a gap: the next ones do not follow them."""
        self._absorb()
        self.identifier.restart()

    def after_step(self, fine_filter, result):
        """Monitor one step; refine and adapt the filter's noise when due."""
        if self.config.adapt_noise:
            verdict = self.monitor.last
            factor = self.monitor.add(result.nis, result.nis_dof, result.accepted)
            if self.monitor.last is not verdict:
                self._summary = None
            if factor != 1.0:
                fine_filter.inflate_noise(self.monitor.matched_inflation(
                    factor, *fine_filter.zupt_innovation_parts()))
        self._steps += 1
        self._uncommitted += 1
        if self.auto and not self._unqueued:
            # Moving intervals (stationarity detector) are motion, not noise: left out (kept
            # for the refinement only: with given noise nothing takes them out again).
            self._at_rest.append(result.at_rest is None or bool(np.asarray(result.at_rest).all()))
        self._unqueued = False
        if not self.auto or self._steps % REFINE_STEPS or self._filter_noise is None:
            return
        # The intervals of the steps since the last refinement (queued ahead in bulk).
        self._absorb()
        n = max(self._uncommitted, 0)
        rest = np.ones(n, dtype=bool)
        flags = self._at_rest[-n:] if n else []
        rest[n - len(flags):] = flags
        # The first interval after a motion is left out too: its differences reach back into
        # the motion (and the body may have turned since the last rest values).
        keep = rest & np.concatenate([[self._last_at_rest], rest[:-1]])
        if n:
            self._last_at_rest = bool(rest[-1])
        self.identifier.commit(self._uncommitted, keep)
        self._uncommitted = 0
        self._at_rest = []
        estimate = self.identifier.estimate()
        if estimate is None:
            return
        old_vrw, old_arw = self._filter_noise
        if (noise_online.changed_enough(old_vrw, estimate.accel_vrw)
                or noise_online.changed_enough(old_arw, estimate.gyro_arw)):
            fine_filter.set_white_noise(estimate.accel_vrw, estimate.gyro_arw)
            self._filter_noise = (estimate.accel_vrw, estimate.gyro_arw)
        accel_rw = max(self._bias_rw[0], float(np.max(estimate.accel_bias_rw_b)))
        gyro_rw = max(self._bias_rw[1], float(np.max(estimate.gyro_bias_rw_b)))
        source = self.report.bias_rw_source
        if accel_rw > 1.1 * self._bias_rw[0] or gyro_rw > 1.1 * self._bias_rw[1]:
            # More bias instability than the class has: the data's enters Q (never less), and
            # the bias priors widen by what that random walk does over the record seen (a
            # Gauss-Markov bias of that K with a correlation time >= the record has at least
            # that variance, K^2 t / 2, at any moment, turn-on included).
            fine_filter.set_bias_noise(accel_rw, gyro_rw)
            self._bias_rw = (accel_rw, gyro_rw)
            source = 'data'
        if source == 'data':
            extra = np.array([self._bias_rw[0] ** 2 - self._class_rw[0] ** 2,
                              self._bias_rw[1] ** 2 - self._class_rw[1] ** 2]) \
                * estimate.record_s / 2.0
            fine_filter.add_bias_variance(*np.maximum(extra - self._prior_added, 0.0))
            self._prior_added = np.maximum(extra, self._prior_added)
        self.report = dataclasses.replace(
            self.report, gyro_arw_dpsh=estimate.gyro_arw / units.DEG_PER_SQRT_HOUR,
            accel_vrw_mps_sqrth=estimate.accel_vrw / units.MPS_PER_SQRT_HOUR,
            samples=estimate.samples,
            scales=f'accel {estimate.accel_scale}, gyro {estimate.gyro_scale}',
            gyro_bias_rw_dph_sqrth=self._bias_rw[1] / noise_online.GYRO_RW_UNIT,
            accel_bias_rw_ug_sqrth=self._bias_rw[0] / noise_online.ACCEL_RW_UNIT,
            bias_rw_source=source)
        self._summary = None

    def summary(self) -> dict:
        """
        Return everything for the JSON, the status and /diagnostics.

        Everything for the JSON, the status and /diagnostics (cached until it changes:
        every solution carries it).
        """
        if self._summary is None:
            self._summary = self._make_summary()
        return self._summary

    def _make_summary(self) -> dict:
        report = self.report
        return {
            'noise_mode': 'auto' if self.auto else 'given',
            'noise_identified': {} if report is None else report.identified,
            'assumptions': {} if report is None else report.assumptions,
            'noise_text': 'noise auto: identifying' if report is None else report.describe(),
            'consistency': self.monitor.summary(),
            'noise_warnings': self.warnings,
            'earth_check': self._checks,
        }
