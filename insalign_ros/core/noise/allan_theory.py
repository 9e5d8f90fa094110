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
Closed-form Allan variances of the simulator's error processes (IEEE Std 952, Annex C).

These say what :mod:`insalign_ros.core.noise.allan` must find on simulated data, and define the
reference "bias instability" of a simulated sensor. The simulator has no flicker noise: its
bias instability is a first-order Gauss-Markov bias of steady-state sigma ``s`` and
correlation time ``T`` (:class:`insalign_ros.core.nav.imu_errors.ImuErrorSpec`). Its Allan
variance (driving-noise density ``q = 2 s^2 / T``) is::

    AVAR_GM(tau) = (q T^2 / tau) [1 - (T / 2 tau) (3 - 4 exp(-tau/T) + exp(-2 tau/T))]

a +1/2 slope (rate random walk ``K = sqrt(q) = s sqrt(2/T)``) for ``tau << T``, a peak of
about 0.62 s near tau = 1.9 T, and a -1/2 slope (white, ``N = s sqrt(2 T)``) beyond. Added to
the white noise ``N^2 / tau``, the sum has a minimum: the "flat region" a datasheet quotes as
bias instability. The reference figure the fit is checked against is therefore
:func:`bias_instability_reference`: that minimum over the record's cluster times, divided by
0.664 (what IEEE 952 reads off a flicker floor). It depends on the white noise and on the
record length, not only on ``s``; for the grades see ``test/core/test_allan.py``.
"""

import math

import numpy as np

from insalign_ros.core.noise.allan_fit import FLICKER_FLOOR


def white_avar(density: float, tau_s) -> np.ndarray:
    """Allan variance of white rate noise of density N [unit sqrt(s)] at tau [s]."""
    return density ** 2 / np.asarray(tau_s, dtype=float)


def random_walk_avar(k: float, tau_s) -> np.ndarray:
    """Allan variance of a rate random walk K [unit/sqrt(s)] at tau [s]: K^2 tau / 3."""
    return k ** 2 * np.asarray(tau_s, dtype=float) / 3.0


def gauss_markov_avar(sigma: float, correlation_time_s: float, tau_s) -> np.ndarray:
    """Allan variance of a first-order Gauss-Markov process (steady-state sigma) at tau [s]."""
    tau_s = np.asarray(tau_s, dtype=float)
    big_t = float(correlation_time_s)
    x = tau_s / big_t
    q = 2.0 * sigma ** 2 / big_t
    # Series for small x: the bracket is x^2/3 - x^3/4 + ..., which cancels badly in floats.
    bracket = np.where(
        x < 1e-3, x * x / 3.0 - x ** 3 / 4.0,
        1.0 - (3.0 - 4.0 * np.exp(-x) + np.exp(-2.0 * x)) / (2.0 * np.maximum(x, 1e-300)))
    return q * big_t ** 2 / tau_s * bracket


def sinusoid_avar(amplitude: float, frequency_hz: float, rate_hz: float, m) -> np.ndarray:
    """
    Allan variance of a sampled sinusoid A sin(2 pi f t) at cluster sizes m.

    Averages of m samples: ``A^2 sin^4(pi f tau) / (m sin(pi f dt))^2`` with tau = m dt
    (the continuous-time ``(sin^2(pi f tau) / (pi f tau))^2 A^2`` for dt -> 0); zero when tau
    holds whole periods.
    """
    m = np.asarray(m, dtype=float)
    dt = 1.0 / rate_hz
    phase_dt = math.pi * frequency_hz * dt
    return amplitude ** 2 * np.sin(phase_dt * m) ** 4 / (m * math.sin(phase_dt)) ** 2


def simulated_adev(white: float, gm_sigma: float, correlation_time_s: float, tau_s) \
        -> np.ndarray:
    """Allan deviation of white noise plus a Gauss-Markov bias (the simulator's sensor)."""
    avar = white_avar(white, tau_s)
    if gm_sigma > 0.0:
        avar = avar + gauss_markov_avar(gm_sigma, correlation_time_s, tau_s)
    return np.sqrt(avar)


def bias_instability_reference(white: float, gm_sigma: float, correlation_time_s: float,
                               tau_s) -> float:
    """
    Return the B the fit should read: the first minimum over tau_s of the simulated adev / 0.664.

    The first local minimum (white noise meeting the Gauss-Markov rise), not the global one:
    far beyond the correlation time the Gauss-Markov bias looks white again and the curve
    falls anew. If the curve still falls at the last tau_s, the value there (a bound).
    """
    adev = simulated_adev(white, gm_sigma, correlation_time_s, tau_s)
    rising = np.flatnonzero(np.diff(adev) > 0.0)
    floor = adev[rising[0]] if rising.size else adev[-1]
    return float(floor / FLICKER_FLOOR)
