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
A streaming simulator of a real part: a preset's grade plus its real errors, block by block.

:class:`RealImuSimulator` wraps a :class:`~insalign_ros.core.sim.imu_sim.StaticImuSimulator`
(the preset's grade: white noise, turn-on and Gauss-Markov biases, the truth) and adds what the
part really does (:class:`~insalign_ros.core.sim.sensor_errors.RealErrors`: offsets, scale
errors, warm-up, engine lines, LSB steps, time-tag jitter), drawn once. ``insalign sim
--preset`` and the ``imu_sim`` node's ``preset`` parameter use it.
"""

import dataclasses

import numpy as np

from insalign_ros.core.sim.imu_sim import StaticImuData, StaticImuSimulator
from insalign_ros.core.sim.sensor_errors import RealErrorModel, RealErrors


class RealImuSimulator:
    """
    ``simulator``'s blocks with a real part's errors added (one run).

    The real errors are drawn from ``rng`` (a generator of their own: the grade's draws stay
    what they are without a preset). Every attribute not defined here is the wrapped
    simulator's (rate, time, ``reconfigure`` ...).
    """

    def __init__(self, simulator: StaticImuSimulator, errors: RealErrors, rng):
        if simulator.accel_turn_on_bias_b.ndim != 1:
            raise ValueError('a real part is simulated one run at a time')
        self._simulator = simulator
        self.model = RealErrorModel(errors, np.random.default_rng(rng))

    def __getattr__(self, name):
        return getattr(self._simulator, name)

    @property
    def accel_turn_on_bias_b(self) -> np.ndarray:
        """Constant accelerometer bias: the grade's plus the part's offset, FRD [m/s^2] (3,)."""
        return self._simulator.accel_turn_on_bias_b + self.model.accel_offset_b

    @property
    def gyro_turn_on_bias_b(self) -> np.ndarray:
        """Constant gyro bias: the grade's plus the part's offset, FRD [rad/s] (3,)."""
        return self._simulator.gyro_turn_on_bias_b + self.model.gyro_offset_b

    def next_block(self, n: int) -> StaticImuData:
        """
        Simulate the next ``n`` samples of the part.

        The truth biases carry the offsets and the warm-up (what a calibration at rest would
        find); the scale errors, lines and LSB steps are in the data only (the truth record's
        ``real_errors`` has them).
        """
        block = self._simulator.next_block(n)
        jitter, f_b, omega_ib_b = self.model.apply(block.t_s, block.f_b, block.omega_ib_b)
        return dataclasses.replace(
            block, f_b=f_b, omega_ib_b=omega_ib_b, stamp_offset_s=jitter,
            accel_bias_b=block.accel_bias_b + self.model.accel_offset_b,
            gyro_bias_b=block.gyro_bias_b + self.model.gyro_offset_b
            + self.model.warmup_b(block.t_s))
