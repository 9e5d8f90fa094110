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
A heading reference checked against the gyrocompass before it is applied.

A reference more than :data:`Z_LIMIT` combined sigma from a gyrocompassed heading is a mistake
far more often than a gyro failure: an ENU yaw given as a heading (``90 - heading``), radians
given as degrees, a magnetic heading for a true one. It is not applied (unless forced); the text
says which of these fits.
"""

import math

import numpy as np

from insalign_ros.core.nav import frames

Z_LIMIT = 5.0
"""Combined sigma beyond which a reference contradicts the gyrocompass."""
MAX_DECLINATION_DEG = 30.0
"""A difference up to this could be a magnetic heading given as true."""


def contradiction(fine_filter, heading_rad, sigma_rad) -> str:
    """
    Return why a reference contradicts the filter's gyrocompassed heading ('' if it does not).

    ``heading_rad`` (scalar or (runs,)) and ``sigma_rad`` are the reference and its 1-sigma;
    the filter must know its heading (gyrocompass), else there is nothing to contradict.
    """
    if fine_filter is None or fine_filter.heading_ref_rad is not None:
        return ''
    known = np.asarray(fine_filter.heading_known).reshape(-1)
    if not np.all(known):
        return ''
    ins = fine_filter.heading_rad
    ins_sd = np.sqrt(fine_filter.heading_variance())
    ref = np.broadcast_to(np.asarray(heading_rad, dtype=float), ins.shape)
    diff = frames.wrap_to_pi(ref - ins)
    z = np.abs(diff) / np.hypot(ins_sd, sigma_rad)
    run = int(np.argmax(z))
    if z[run] <= Z_LIMIT:
        return ''
    ref_deg, ins_deg = math.degrees(ref[run]), math.degrees(ins[run]) % 360.0
    causes = []
    if _close(90.0 - ref_deg, ins_deg, z[run], diff[run]):
        causes.append(f'an ENU yaw given as a heading (90 - {ref_deg:.4g} = '
                      f'{(90.0 - ref_deg) % 360.0:.4g} deg fits)')
    if _close(math.degrees(ref[run] * 180.0 / math.pi), ins_deg, z[run], diff[run]):
        causes.append(f'radians given as degrees ({ref_deg:.4g} rad = '
                      f'{math.degrees(math.radians(ref_deg) * 180.0 / math.pi) % 360.0:.4g} deg)')
    if abs(math.degrees(diff[run])) <= MAX_DECLINATION_DEG:
        causes.append('a magnetic heading given as true (declination)')
    if not causes:
        causes = ['an ENU yaw given as a heading, degrees vs radians, or magnetic vs true']
    return (f'heading reference {ref_deg % 360.0:.3f} deg contradicts the gyrocompass '
            f'{ins_deg:.3f} +- {math.degrees(ins_sd[run]):.3g} deg by {z[run]:.0f} sigma: NOT '
            f'applied. Likely: {"; or ".join(causes)}. Apply it anyway with heading_force')


def _close(candidate_deg, ins_deg, z, diff_rad) -> bool:
    """Return whether ``candidate_deg`` is within the reference's tolerance of the INS."""
    tol = Z_LIMIT * abs(math.degrees(diff_rad)) / z  # Z_LIMIT combined sigma
    return abs((candidate_deg - ins_deg + 180.0) % 360.0 - 180.0) <= tol
