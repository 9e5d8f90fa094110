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
``/diagnostics`` of the fine_alignment node: three statuses with levels a user can act on.

diagnostic_updater has no PyPI wheel, so the node builds ``diagnostic_msgs/DiagnosticArray``
itself from these functions, once per :data:`PERIOD_S` of wall time:

- ``<node>: alignment``: OK once aligned at rest; WARN while waiting/aligning, with the heading
  unknown (call ~/set_heading) or not stationary. Phase, angles, sigmas, floors, NIS.
- ``<node>: input``: ERROR after ``no_data_timeout_s`` without IMU data or on repeated
  rejections (>= 10 and >= 10 % of the window), WARN on a low rate (< 90 % of expected), any
  rejection, time jump, gap or frame_id change in the window. Counts by reason.
- ``<node>: recorder``: ERROR once recording failed (path, disk), else OK.
"""

import statistics
import time

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from insalign_ros.core.alignment.solution import Phase

PERIOD_S = 1.0
"""Diagnostics period [s of wall time]."""
LOW_RATE = 0.9
"""Measured/expected rate below which the input is WARN."""
REJECT_ERROR_COUNT, REJECT_ERROR_FRACTION = 10, 0.1
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
_GATE_REASONS = ('non_finite', 'zero_stamp', 'duplicate', 'out_of_order', 'implausible')
_EVENTS = ('time_jumps', 'gaps', 'frame_id_changes')


def _text(value) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value).lower() if isinstance(value, bool) else str(value)


def status(name, level, message, hardware_id, values) -> DiagnosticStatus:
    """Build a DiagnosticStatus with key/values from (key, value) pairs."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=_text(v)) for k, v in values])


class InputMonitor:
    """What the IMU callback counts, and the rates of one diagnostics window."""

    def __init__(self):
        self.received = 0
        self.decode_errors = 0
        self.callback_errors = 0
        self.frame_id_changes = 0
        self.heading_accepted = 0
        self.heading_rejected = 0
        self.last_rx = None  # time.monotonic() of the last IMU message
        self.stamps = []  # accepted stamps [ns] of the current window
        self._started = time.monotonic()
        self._prev = {}
        self._prev_stamp = None

    def window(self, counts: dict) -> dict:
        """Close the window: messages, stamp rate and per-counter increments since the last."""
        now = dict(counts, received=self.received, decode_errors=self.decode_errors,
                   callback_errors=self.callback_errors, frame_id_changes=self.frame_id_changes)
        delta = {k: v - self._prev.get(k, 0) for k, v in now.items()}
        self._prev = now
        stamps, self.stamps = self.stamps, []
        rate = nominal = None
        if stamps:
            first = self._prev_stamp if self._prev_stamp is not None else stamps[0]
            count = len(stamps) - (self._prev_stamp is None)
            if stamps[-1] > first and count > 0:
                rate = count / ((stamps[-1] - first) * 1e-9)
            diffs = [b - a for a, b in zip(stamps, stamps[1:]) if b > a]
            if diffs:
                nominal = 1e9 / statistics.median(diffs)
            self._prev_stamp = stamps[-1]
        delta['rate_hz'], delta['nominal_rate_hz'] = rate, nominal
        return delta

    def silent_s(self) -> float:
        """Wall time since the last IMU message (or since start) [s]."""
        return time.monotonic() - (self.last_rx if self.last_rx is not None else self._started)


def input_status(name, monitor, counts, window, settings, topic, frame_id, stamp_lag_s):
    """Build the input status: rates, rejections by reason, events, with its level."""
    expected = settings.expected_rate_hz or window['nominal_rate_hz']
    rate = window['rate_hz']
    rejected = window['rejected'] + window['decode_errors'] + window['callback_errors']
    silent = monitor.silent_s()
    if silent > settings.no_data_timeout_s:
        level, text = ERROR, f'no IMU data on {topic} for {silent:.1f} s'
    elif rejected >= REJECT_ERROR_COUNT and rejected >= REJECT_ERROR_FRACTION * max(
            window['received'], 1):
        level, text = ERROR, (f'repeated rejections: {rejected} of {window["received"]} '
                              f'messages in the last {PERIOD_S:g} s')
    elif rate is not None and expected and rate < LOW_RATE * expected:
        level, text = WARN, f'low rate: {rate:.1f} Hz of IMU time, expected {expected:.1f} Hz'
    elif rejected:
        level, text = WARN, f'{rejected} messages rejected in the last {PERIOD_S:g} s'
    elif any(window[k] for k in _EVENTS):
        level, text = WARN, ', '.join(f'{window[k]} {k.replace("_", " ")}'
                                      for k in _EVENTS if window[k])
    else:
        level, text = OK, f'receiving {rate:.1f} Hz' if rate else 'receiving'
    values = [('topic', topic), ('frame_id', frame_id or ''),
              ('rate_measured_hz', '' if rate is None else rate),
              ('rate_expected_hz', expected or ''),
              ('expected_rate_source', 'parameter' if settings.expected_rate_hz else 'stamps'),
              ('messages_received', monitor.received), ('samples_used', counts['processed']),
              ('last_message_age_s', silent),
              ('stamp_lag_s', '' if stamp_lag_s is None else stamp_lag_s),
              ('rejected_total', counts['rejected'] + monitor.decode_errors
               + monitor.callback_errors)]
    values += [(f'rejected_{k}', counts[k]) for k in _GATE_REASONS]
    values += [('rejected_undecodable', monitor.decode_errors),
               ('callback_errors', monitor.callback_errors),
               ('time_jumps', counts['time_jumps']), ('gaps', counts['gaps']),
               ('frame_id_changes', monitor.frame_id_changes), ('resets', counts['resets']),
               ('heading_messages_accepted', monitor.heading_accepted),
               ('heading_messages_rejected', monitor.heading_rejected)]
    return status(f'{name}: input', level, text, frame_id or '', values)


def alignment_status(name, summary, frame_id, last_error):
    """Build the alignment status from an AlignmentSummary (of a solution, or waiting)."""
    aligned = summary.phase == Phase.ALIGNED and summary.stationary
    keys = ('roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg',
            'pitch_sigma_deg', 'heading_sigma_deg', 'heading_floor_deg', 'tilt_floor_deg',
            'heading_aided', 'heading_observable', 'stationary', 'last_nis', 'last_nis_dof',
            'elapsed_s', 'zero_rate', 'zero_rate_active')
    values = [('phase', summary.phase_name)] + [(k, getattr(summary, k)) for k in keys]
    sigma = summary.zero_rate_sigma_urad
    values.append(('zero_rate_sigma_urad', '' if sigma is None else sigma))
    values += [(k, getattr(summary, k)) for k in ('moving', 'motion_events', 'motion_s')]
    values += [('heading_bias_limited', summary.heading_bias_limited),
               ('turn_advice', summary.turn_advice.get('text', ''))]
    values += [('gyro_bias_flu_radps', ' '.join(_text(v) for v in summary.gyro_bias_radps)),
               ('accel_bias_flu_mps2', ' '.join(_text(v) for v in summary.accel_bias_mps2)),
               ('last_restart_reason', last_error)]
    values += noise_values(summary)
    warnings = summary.warnings
    message = summary.message
    if warnings:  # a mismatch or implausible data: WARN even when aligned, the text first
        message = f'{warnings[-1]}; {message}'
    return status(f'{name}: alignment', OK if aligned and not warnings else WARN, message,
                  frame_id or '', values)


def noise_values(summary) -> list:
    """Key/values of the noise model: what was identified, what is assumed, the monitor."""
    values = [('noise_mode', summary.noise_mode), ('noise', summary.noise_text)]
    values += [(f'identified_{k}', v) for k, v in summary.noise_identified.items()]
    values += [(f'assumed_{k}', v) for k, v in summary.assumptions.items()]
    values += [(f'consistency_{k}', '' if v is None else v)
               for k, v in summary.consistency.items()]
    values += [(k, '' if v is None else v)  # the Earth-rate check (issue 15)
               for k, v in summary.earth_check.items()]
    values += [(f'warning_{i}', text) for i, text in enumerate(summary.warnings)]
    return values


def recorder_status(name, recorder, frame_id):
    """Build the recorder status: off, recording (path, messages) or failed (ERROR)."""
    if recorder is None:
        return status(f'{name}: recorder', OK, 'off (record_path is empty)', frame_id or '',
                      [('state', 'off')])
    failed = recorder.state == 'failed'
    text = (f'recording failed: {recorder.error}' if failed
            else f'{recorder.state} {recorder.path}')
    values = [('path', recorder.path), ('state', recorder.state),
              ('messages_written', recorder.message_count),
              ('messages_flushed', recorder.flushed_count), ('error', recorder.error)]
    return status(f'{name}: recorder', ERROR if failed else OK, text, frame_id or '', values)
