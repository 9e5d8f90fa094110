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
Figures of the Monte Carlo study: what the paper's Figs. 1-8 show, one PNG each.

Matplotlib is used through its object-oriented API with the Agg canvas (no pyplot, no global
backend switch, no display needed). Every figure has one column per case, so the paper's
comparison of case 1 (ZUPT) and case 2 (ZUPT + heading) is side by side.

Error figures (4, 5, 7) show every run's error (thin), the RMS over runs (solid) and the
filter's mean +-1 sigma (dashed) on a logarithmic time axis, so both the first seconds and the
slow convergence are visible. History figures (1, 2, 3, 6, 8) show the estimates of the first
runs with their truth dashed in the same colour.
"""

import math
import os

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from insalign_ros.core.nav import units

FIGURES = ('fig1_velocity.png', 'fig2_attitude.png', 'fig3_attitude_zoom.png',
           'fig4_roll_pitch_error.png', 'fig5_heading_error.png',
           'fig6_accel_bias_down.png', 'fig7_accel_bias_down_error.png',
           'fig8_gyro_drift.png')
"""File names, in the paper's order."""
SHOWN_RUNS = 5
"""Runs drawn individually in the history figures."""
ZOOM_S = 30.0
"""Length of the zoom window of Fig. 3 [s]."""
DPI = 110
_RAD_TO_DEG = 1.0 / units.DEG
_MPS2_TO_UG = 1.0 / units.MICRO_G
_RADPS_TO_DPH = 1.0 / units.DEG_PER_HOUR
_COLORS = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown',
           'tab:pink', 'tab:gray', 'tab:olive', 'tab:cyan')


def case_title(result) -> str:
    """Column title of a case."""
    if result.case == 1:
        return f'Case 1: ZUPT ({result.runs} runs)'
    return (f'Case 2: ZUPT + heading ({math.degrees(result.heading_sigma_rad):g} deg, '
            f'{result.heading_model}; {result.runs} runs)')


def _figure(rows, results, title, height_per_row=2.6):
    cols = len(results)
    fig = Figure(figsize=(6.2 * cols, 0.9 + height_per_row * rows), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False, sharex='col')
    fig.suptitle(title, fontsize=12)
    for col, result in enumerate(results):
        axes[0, col].set_title(case_title(result), fontsize=10)
    for ax in axes.flat:
        ax.grid(True, which='both', alpha=0.3)
        ax.tick_params(labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    return fig, axes


def _save(fig, directory, name, legend_handles=None):
    # Fixed margins [inch] instead of tight_layout, which draws the figure once more.
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.075, right=0.985, top=1.0 - 0.75 / height,
                        bottom=(0.95 if legend_handles else 0.6) / height,
                        hspace=0.12 + 0.25 / fig.axes[0].get_subplotspec().get_geometry()[0],
                        wspace=0.17)
    if legend_handles:
        handles, labels = legend_handles
        fig.legend(handles, labels, loc='lower center', ncol=len(labels), fontsize=9,
                   frameon=False)
    path = os.path.join(directory, name)
    fig.savefig(path)
    return path


def _histories(ax, t, estimate, truth=None, zoom=None):
    """
    Plot estimates of the first runs (solid) and the truth.

    Per run (dashed, same colour) for an array, one black dashed line for a number.
    """
    n = t.size if zoom is None else int(np.searchsorted(t, zoom, side='right'))
    shown = min(SHOWN_RUNS, estimate.shape[0])
    for r in range(shown):
        color = _COLORS[r % len(_COLORS)]
        ax.plot(t[:n], estimate[r, :n], color=color, lw=1.0)
        if truth is not None and np.ndim(truth):
            ax.axhline(truth[r], color=color, lw=1.0, ls='--', alpha=0.8)
    if truth is not None and not np.ndim(truth):
        ax.axhline(truth, color='black', lw=1.0, ls='--')


def _errors(ax, t, error, sd, scale, settle_s=3.0):
    """Every run's error (thin), RMS over runs, mean +-1 sigma; log time axis (t > 0)."""
    keep = t > 0.0
    t, error, sd = t[keep], error[:, keep], sd[:, keep]
    for r in range(error.shape[0]):
        ax.plot(t, error[r] * scale, color='tab:blue', lw=0.5, alpha=0.35)
    rms = np.sqrt(np.mean(error ** 2, axis=0)) * scale
    sigma = np.mean(sd, axis=0) * scale
    ax.plot(t, rms, color='black', lw=1.6)
    ax.plot(t, sigma, color='tab:red', lw=1.4, ls='--')
    ax.plot(t, -sigma, color='tab:red', lw=1.4, ls='--')
    ax.set_xscale('log')
    ax.set_xlim(t[0], t[-1])
    # Fit the y range to the envelope after ``settle_s`` (the start may be off-scale).
    late = t >= min(settle_s, t[-1])
    limit = 3.0 * float(np.max(sigma[late]))
    ax.set_ylim(-limit, limit)


def _error_legend(ax):
    lines = ax.get_lines()
    return ([lines[0], lines[-3], lines[-2]],
            ['error of each run', 'RMS over runs', 'filter mean \u00b11\u03c3'])


def _history_legend(ax, what='estimate', truth='truth of the same run (dashed)'):
    """Legend of a history panel: first line = estimate, second = truth (if ``truth``)."""
    lines = ax.get_lines()
    truth_line = lines[-1] if truth == 'truth' else lines[1]
    handles = [lines[0]] + ([truth_line] if truth else [])
    labels = [f'{what} (first {SHOWN_RUNS} runs, one colour each)'] + ([truth] if truth else [])
    return handles, labels


def fig1_velocity(results, directory):
    """Fig. 1: INS velocity before each ZUPT, NED [mm/s]."""
    motion = results[0].rest_motion_sd_mps
    fig, axes = _figure(3, results, 'Fig. 1 - INS velocity components (NED) before each ZUPT'
                        + (f' (true body velocity N(0, {motion * 1e3:g} mm/s) at each update)'
                           if motion else ''))
    for col, res in enumerate(results):
        for i, name in enumerate(('V_N', 'V_E', 'V_D')):
            _histories(axes[i, col], res.t_s, res.velocity_n[..., i] * 1e3)
            axes[i, col].set_ylabel(f'{name} [mm/s]')
    return _save(fig, directory, FIGURES[0],
                 _history_legend(axes[0, 0], 'INS velocity', truth=None))


def _attitude(results, directory, name, title, zoom=None):
    fig, axes = _figure(3, results, title)
    for col, res in enumerate(results):
        truth = res.rph_true * _RAD_TO_DEG
        for i, label in enumerate(('roll', 'pitch', 'heading')):
            _histories(axes[i, col], res.t_s, res.rph[..., i] * _RAD_TO_DEG, float(truth[i]),
                       zoom)
            axes[i, col].set_ylabel(f'{label} [deg]')
        if zoom is not None:
            axes[-1, col].set_xlim(0.0, zoom)
    return _save(fig, directory, name, _history_legend(axes[0, 0], truth='truth'))


def fig2_attitude(results, directory):
    """Fig. 2: roll, pitch and heading history [deg]."""
    return _attitude(results, directory, FIGURES[1], 'Fig. 2 - Roll, pitch and heading history')


def fig3_attitude_zoom(results, directory):
    """Fig. 3: the same over the first :data:`ZOOM_S` seconds."""
    return _attitude(results, directory, FIGURES[2],
                     f'Fig. 3 - Roll, pitch and heading, first {ZOOM_S:g} s (zoom)', ZOOM_S)


def fig4_roll_pitch_error(results, directory):
    """Fig. 4: roll and pitch errors with the filter's +-1 sigma [deg]."""
    fig, axes = _figure(2, results, 'Fig. 4 - Roll and pitch errors and standard deviation '
                                    '(\u00b11\u03c3)')
    for col, res in enumerate(results):
        for i, label in enumerate(('roll', 'pitch')):
            _errors(axes[i, col], res.t_s, res.rph_error[..., i], res.rph_sd[..., i],
                    _RAD_TO_DEG, settle_s=8.0)
            axes[i, col].set_ylabel(f'{label} error [deg]')
    return _save(fig, directory, FIGURES[3], _error_legend(axes[0, 0]))


def fig5_heading_error(results, directory):
    """Fig. 5: heading error with the filter's +-1 sigma [deg]."""
    fig, axes = _figure(1, results, 'Fig. 5 - Heading error and standard deviation '
                                    '(\u00b11\u03c3)', height_per_row=3.6)
    for col, res in enumerate(results):
        _errors(axes[0, col], res.t_s, res.rph_error[..., 2], res.rph_sd[..., 2], _RAD_TO_DEG)
        axes[0, col].set_ylabel('heading error [deg]')
    return _save(fig, directory, FIGURES[4], _error_legend(axes[0, 0]))


def fig6_accel_bias_down(results, directory):
    """Fig. 6: down accelerometer bias estimate B_D [ug]."""
    fig, axes = _figure(1, results, 'Fig. 6 - Down component of the accelerometer bias, '
                                    'estimate', height_per_row=3.6)
    for col, res in enumerate(results):
        _histories(axes[0, col], res.t_s, res.accel_bias_n[..., 2] * _MPS2_TO_UG,
                   res.accel_bias_n_true[:, 2] * _MPS2_TO_UG)
        axes[0, col].set_ylabel('B_D [\u00b5g]')
    return _save(fig, directory, FIGURES[5], _history_legend(axes[0, 0]))


def fig7_accel_bias_down_error(results, directory):
    """Fig. 7: error of B_D with the filter's +-1 sigma [ug]."""
    fig, axes = _figure(1, results, 'Fig. 7 - Estimation error of the down accelerometer bias '
                                    'and standard deviation (\u00b11\u03c3)', height_per_row=3.6)
    for col, res in enumerate(results):
        _errors(axes[0, col], res.t_s, res.accel_bias_n_error[..., 2],
                res.accel_bias_n_sd[..., 2], _MPS2_TO_UG)
        axes[0, col].set_ylabel('B_D error [\u00b5g]')
    return _save(fig, directory, FIGURES[6], _error_legend(axes[0, 0]))


def fig8_gyro_drift(results, directory):
    """Fig. 8: gyro drift estimates in NED, D = C_nb D_b [deg/h]."""
    fig, axes = _figure(3, results, 'Fig. 8 - Gyro drifts in NED (D = C_nb D_b), estimate')
    for col, res in enumerate(results):
        for i, label in enumerate(('D_N', 'D_E', 'D_D')):
            _histories(axes[i, col], res.t_s, res.gyro_drift_n[..., i] * _RADPS_TO_DPH,
                       res.gyro_drift_n_true[:, i] * _RADPS_TO_DPH)
            axes[i, col].set_ylabel(f'{label} [deg/h]')
    return _save(fig, directory, FIGURES[7], _history_legend(axes[0, 0]))


def write_figures(results, directory) -> list:
    """
    Write the eight PNGs for the studies ``results`` (one column each) into ``directory``.

    Returns the paths written, in the paper's order.
    """
    results = list(results)
    if not results:
        raise ValueError('`results` must hold at least one study')
    os.makedirs(directory, exist_ok=True)
    return [figure(results, directory) for figure in (
        fig1_velocity, fig2_attitude, fig3_attitude_zoom, fig4_roll_pitch_error,
        fig5_heading_error, fig6_accel_bias_down, fig7_accel_bias_down_error, fig8_gyro_drift)]
