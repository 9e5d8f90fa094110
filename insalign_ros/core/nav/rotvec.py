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
The DCM of one rotation vector on Python floats, bit for bit scipy's.

``Rotation.from_rotvec(v).as_matrix()`` costs 20-30 us per call through scipy's array-API
wrapper, far more than its arithmetic: one-run paths (the fine filter, the rate-offset
tracking) call :func:`rotvec_to_dcm` instead. ``test/core/test_single_run.py`` compares the bits
on random inputs.
"""

import math


def rotvec_to_dcm(x, y, z):
    """
    Return the DCM of the rotation vector ``(x, y, z)`` [rad] as nested lists (3 x 3).

    Active rotation, the same convention as ``Rotation.from_rotvec(...).as_matrix()``.
    """
    angle = math.sqrt(x * x + y * y + z * z)
    if angle <= 1e-3:
        angle2 = angle * angle
        scale = 0.5 - angle2 / 48 + angle2 * angle2 / 3840
    else:
        scale = math.sin(angle / 2) / angle
    qx, qy, qz, w = scale * x, scale * y, scale * z, math.cos(angle / 2)
    x2, y2, z2, w2 = qx * qx, qy * qy, qz * qz, w * w
    xy, zw, xz, yw, yz, xw = qx * qy, qz * w, qx * qz, qy * w, qy * qz, qx * w
    return [[x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
            [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
            [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2]]
