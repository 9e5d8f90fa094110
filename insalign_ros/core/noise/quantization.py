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
Quantization: the LSB step of an output, recognised from the data, and the noise it is.

A quantized output takes values ``x0 + k * LSB``. Rounding adds an error uniform in
``+-LSB/2`` (variance ``LSB^2 / 12`` per sample), white when the signal moves by more than an
LSB between samples: a white-noise density ``LSB^2 dt / 12`` [unit^2 s]. The identified floor
is at least that (a part whose noise is below its LSB still has that error).
"""

import numpy as np

_GRID_TOLERANCE = 0.05  # of an LSB: float32 storage and unit conversions stay far inside
_MAX_SAMPLES = 4000  # the check looks at the first samples only (cheap, once)


def lsb_step(x) -> np.ndarray:
    """
    Return the quantization step per axis [unit], 0 where the data are not on a grid.

    ``x`` (runs, n, 3) or (n, 3) samples. The step is the smallest non-zero change between
    successive samples; it is a step only if every sample lies on ``x[0] + k * step`` (a
    float output fails this at once). A constant output shows no step.
    """
    x = np.asarray(x, dtype=float)
    x = x.reshape(-1, x.shape[-2], x.shape[-1])[:, :_MAX_SAMPLES]
    steps = np.zeros(x.shape[-1])
    if x.shape[1] < 3:
        return steps
    d = np.abs(np.diff(x, axis=1))
    for axis in range(x.shape[-1]):  # three axes: no per-sample loop
        da = d[..., axis]
        big = da.max()
        nonzero = da[da > 1e-6 * big]
        if big == 0.0 or nonzero.size == 0:
            continue
        step = float(nonzero.min())
        levels = (x[..., axis] - x[:, :1, axis]) / step
        if np.max(np.abs(levels - np.round(levels))) < _GRID_TOLERANCE:
            steps[axis] = step
    return steps


def density(step, dt_s) -> np.ndarray:
    """Return the white-noise density of rounding to ``step`` [unit^2 s] at ``dt_s`` [s]."""
    return np.asarray(step, dtype=float) ** 2 * float(dt_s) / 12.0
