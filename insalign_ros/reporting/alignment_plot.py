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
One PNG of an alignment: roll, pitch and heading against time, readable at a glance.

Each angle panel shows the estimate with its +-1 sigma band, the theoretical floor about the
final answer (dashed; the heading panel also the ARW limit ARW / (Omega cos L sqrt(t)),
dotted), and shades the motion events; a strip below shows when ZUPT, the zero-rate aid and a
heading reference were active. The final answer is the title. Input is a list of summaries
(:func:`insalign_ros.reporting.report.summarize` of each solution, or the fields of recorded
``AlignmentStatus`` messages), so ``insalign align --plot`` and ``insalign plot`` draw the
same figure. Matplotlib's object API on the Agg canvas (no pyplot, no display); import this
module only when a plot is asked for.
"""

import math
import os

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from insalign_ros.core.nav import earth, units

PANELS = ('roll', 'pitch', 'heading')
ACTIVITY = (('stationary', 'ZUPT', 'tab:green'), ('zero_rate_active', 'zero rate', 'tab:olive'),
            ('heading_aided', 'heading ref', 'tab:purple'), ('moving', 'moving', 'tab:red'))
"""Rows of the activity strip: summary key, label, colour."""
DPI = 110


def history(summaries, t0_ns=None) -> dict:
    """Stack summaries (dicts with the report keys) into arrays; time [s] from ``t0_ns``."""
    t_ns = np.array([s['stamp_ns'] for s in summaries], dtype=np.int64)
    t0_ns = int(t_ns[0]) if t0_ns is None else int(t0_ns)
    out = {'t_s': (t_ns - t0_ns) * 1e-9}
    for name in PANELS:
        out[name] = np.array([s[f'{name}_deg'] for s in summaries], dtype=float)
        out[f'{name}_sigma'] = np.array([s[f'{name}_sigma_deg'] for s in summaries],
                                        dtype=float)
    for key in ('heading_floor_deg', 'tilt_floor_deg'):
        out[key] = np.array([s[key] for s in summaries], dtype=float)
    for key in [row[0] for row in ACTIVITY] + ['heading_observable']:
        out[key] = np.array([bool(s[key]) for s in summaries])
    return out


def heading_arw_coefficient(gyro_arw_rad_sqrt_s: float, latitude_rad: float) -> float:
    """Return c [deg sqrt(s)] of the ARW limit of gyrocompassing, sigma(t) = c / sqrt(t)."""
    horizontal = earth.OMEGA_IE * math.cos(latitude_rad)
    return math.degrees(gyro_arw_rad_sqrt_s / horizontal) if horizontal > 0 else math.nan


def plot_solutions(path, solutions, config, summary, t0_ns=None):
    """Draw ``insalign align --plot``: the solutions of one run and its final summary."""
    from insalign_ros.reporting import report
    summaries = [report.summarize(s, config) for s in solutions]
    arw_dpsh = (summary.get('noise_identified') or {}).get('gyro_arw_dpsh')
    arw = config.gyro_arw if arw_dpsh is None else arw_dpsh * units.DEG_PER_SQRT_HOUR
    name = os.path.basename(os.fspath(summary.get('bag', '')))
    return plot(path, history(summaries, t0_ns), summary, name,
                heading_arw_coefficient(arw, config.latitude_rad))


def _spans(t, mask, period):
    """(start, width) of each run of True in ``mask``; a step covers [t - period, t]."""
    spans, start = [], None
    for k, on in enumerate(mask):
        if on and start is None:
            start = t[k] - period
        if not on and start is not None:
            spans.append((start, t[k - 1] - start))
            start = None
    if start is not None:
        spans.append((start, t[-1] - start))
    return spans


def _limits(estimate, sigma, final, floor, moving):
    """Return a y half-range showing convergence: the last three quarters, the floor."""
    index = np.arange(len(estimate))
    late = index >= len(estimate) // 4
    if moving.any() and np.count_nonzero(index > index[moving][-1]) >= 5:
        late = index > index[moving][-1]  # after the last move: a turn is shaded, not scaled to
    with np.errstate(invalid='ignore'):
        deviation = np.nanmax(np.abs(estimate[late] - final) + sigma[late], initial=0.0)
    candidates = [1.3 * deviation, 3.0 * np.nanmin(sigma, initial=np.inf)]
    if np.isfinite(floor):
        candidates.append(2.0 * floor)
    half = max(c for c in candidates if np.isfinite(c)) if any(map(np.isfinite, candidates)) \
        else 1.0
    return max(half, 1e-4)


def _title(summary, name):
    s = summary
    source = 'reference' if s.get('heading_aided') else 'gyrocompass'
    heading = (f'heading {s["heading_deg"]:.3f} \u00b1 {s["heading_sigma_deg"]:.3g}\u00b0 '
               f'({source})' if s.get('heading_observable') else 'heading unknown')
    return (f'{name + ": " if name else ""}{s["phase"]}, {heading}, roll '
            f'{s["roll_deg"]:.4f} \u00b1 {s["roll_sigma_deg"]:.2g}\u00b0, pitch '
            f'{s["pitch_deg"]:.4f} \u00b1 {s["pitch_sigma_deg"]:.2g}\u00b0')


def plot(path, hist: dict, summary: dict, name='', heading_arw=math.nan) -> Figure:
    """
    Draw the figure of :func:`history` arrays to ``path`` (PNG); return the Figure.

    ``summary``: the final answer (title and the centre of each panel); ``heading_arw``: the
    coefficient of :func:`heading_arw_coefficient` (NaN: no ARW line).
    """
    t = hist['t_s']
    if t.size == 0:
        raise ValueError('nothing to plot: no solution')
    period = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    fig = Figure(figsize=(10.0, 9.0), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={'height_ratios': (3, 3, 3, 1.1)})
    fig.suptitle(_title(summary, name), fontsize=10)
    moving = _spans(t, hist['moving'], period)
    for ax, angle in zip(axes, PANELS):
        estimate, sigma = hist[angle].copy(), hist[f'{angle}_sigma']
        final = float(summary[f'{angle}_deg'])
        if angle == 'heading':  # continuous about the final heading, not wrapped at 360
            estimate = final + (estimate - final + 180.0) % 360.0 - 180.0
            known = hist['heading_observable']
            estimate[~known] = np.nan
        floor = float(summary.get('heading_floor_deg' if angle == 'heading'
                                  else 'tilt_floor_deg', math.nan))
        ax.fill_between(t, estimate - sigma, estimate + sigma, color='tab:blue', alpha=0.25,
                        lw=0, label='\u00b11\u03c3')
        ax.plot(t, estimate, color='tab:blue', lw=1.2, label='estimate')
        if math.isfinite(floor):
            for sign in (-1.0, 1.0):
                ax.axhline(final + sign * floor, color='black', ls='--', lw=0.9,
                           label='theoretical floor' if sign > 0 else None)
        if angle == 'heading' and math.isfinite(heading_arw):
            with np.errstate(divide='ignore'):
                arw = heading_arw / np.sqrt(np.where(t > 0, t, np.nan))
            for sign in (-1.0, 1.0):
                ax.plot(t, final + sign * arw, color='tab:orange', ls=':', lw=1.2,
                        label='ARW limit' if sign > 0 else None)
        for start, width in moving:
            ax.axvspan(start, start + width, color='tab:red', alpha=0.12, lw=0)
        half = _limits(estimate, sigma, final, floor, hist['moving'])
        ax.set_ylim(final - half, final + half)
        ax.set_ylabel(f'{angle} [deg]')
        ax.ticklabel_format(axis='y', useOffset=False)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper right', fontsize=8, ncol=4, framealpha=0.8)
    strip = axes[-1]
    for row, (key, label, color) in enumerate(ACTIVITY):
        strip.broken_barh(_spans(t, hist[key], period), (row + 0.15, 0.7), color=color)
    strip.set_yticks([row + 0.5 for row in range(len(ACTIVITY))],
                     [label for _, label, _ in ACTIVITY], fontsize=8)
    strip.set_ylim(0, len(ACTIVITY))
    strip.set_xlabel('time since the first sample [s]')
    strip.set_xlim(0.0, t[-1])
    strip.grid(True, axis='x', alpha=0.3)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.94, bottom=0.07, hspace=0.12)
    fig.savefig(path, format='png')
    return fig
