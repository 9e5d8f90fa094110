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
The Allan deviation figure of ``insalign characterize``: six channels, fitted slopes drawn.

Like :mod:`insalign_ros.reporting.plots`, matplotlib's object-oriented API on the Agg canvas
(no pyplot, no display). Gyro (deg/h) and accelerometer (ug) side by side, log-log; per axis
the curve with its 1-sigma band, the -1/2 line read at 1 s, the flat line at 0.664 B and the
+1/2 line read at 3 s. Lines of figures the record only bounds are dotted.
"""

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from insalign_ros.core.nav import units
from insalign_ros.core.noise import allan

AXIS_COLORS = ('tab:red', 'tab:green', 'tab:blue')
DPI = 110


def _panel(ax, axes, scale, title, unit):
    for name, axis, color in zip('xyz', axes, AXIS_COLORS):
        tau, adev = axis.tau_s, axis.adev / scale
        band = axis.adev_sigma / scale
        ax.loglog(tau, adev, color=color, lw=1.5, label=f'{name}')
        ax.fill_between(tau, np.maximum(adev - band, adev * 1e-3), adev + band, color=color,
                        alpha=0.12, lw=0)
        lines = (
            (axis.white_noise / scale / np.sqrt(tau), axis.white_noise_resolved),
            (np.full_like(tau, allan.FLICKER_FLOOR * axis.bias_instability / scale),
             axis.bias_instability_resolved),
            (axis.rate_random_walk / scale * np.sqrt(tau / 3.0), axis.rate_random_walk_resolved),
        )
        for line, resolved in lines:
            ax.loglog(tau, line, color=color, lw=0.8, ls='--' if resolved else ':')
        ax.plot([allan.WHITE_READ_TAU_S], [axis.white_noise / scale], 'o', color=color, ms=5)
        ax.plot([axis.bias_instability_tau_s],
                [allan.FLICKER_FLOOR * axis.bias_instability / scale], '^', color=color, ms=6)
        ax.plot([allan.RRW_READ_TAU_S], [axis.rate_random_walk / scale], '*', color=color, ms=7)
    top = max(float(np.max(axis.adev)) for axis in axes) / scale
    bottom = min(float(np.min(axis.adev)) for axis in axes) / scale
    ax.set_ylim(bottom / 3.0, top * 3.0)
    ax.set_title(title)
    ax.set_xlabel('cluster time tau [s]')
    ax.set_ylabel(f'Allan deviation [{unit}]')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(loc='lower left', fontsize=8)


def write_allan_figure(noise, path, title='') -> str:
    """Write the PNG of an :class:`~.allan.ImuNoise` to path; return path."""
    fig = Figure(figsize=(12.0, 5.0), dpi=DPI)
    FigureCanvasAgg(fig)
    gyro_ax, accel_ax = fig.subplots(1, 2)
    _panel(gyro_ax, noise.gyro, units.DEG_PER_HOUR, 'gyroscopes', 'deg/h')
    _panel(accel_ax, noise.accel, units.MICRO_G, 'accelerometers', 'ug')
    fig.suptitle((title + '\n' if title else '') +
                 'dashed: -1/2 line (o at 1 s), 0.664 B (^ at the floor), +1/2 line (* at 3 s); '
                 'dotted: bounds only', fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    return path
