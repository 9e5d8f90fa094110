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
ROS-free alignment core (numpy, scipy and the standard library only).

The contract every module here follows
--------------------------------------
Frames (single letters, as in Groves and pyins):

- ``n``: local navigation frame, **NED** (x north, y east, z down).
- ``b``: body frame, **FRD** (x forward, y right, z down), the paper's convention.
- ``e``: Earth-fixed, ``i``: inertial.

ROS frames appear only at the edge and always carry their name: ``enu`` (REP-103 world,
x east, y north, z up) and ``flu`` (REP-103 body, x forward, y left, z up). The one module that
converts between NED/FRD and ENU/FLU is :mod:`insalign_ros.core.nav.frames`.

Naming: a vector ``v`` expressed in frame ``a`` is ``v_a`` (``f_b`` specific force in body,
``omega_ie_n`` Earth rate in NED). A direction-cosine matrix taking ``b`` vectors to ``n`` is
``C_nb`` (``v_n = C_nb @ v_b``); the same rotation as a :class:`scipy.spatial.transform.Rotation`
is ``rot_nb``. Quaternions are scalar-last ``(x, y, z, w)``, the order of
``geometry_msgs/Quaternion`` and of scipy's default.

Units: SI everywhere inside (m, s, m/s, m/s^2, rad, rad/s). Angles given by people (latitude,
roll, pitch, heading) carry ``_deg`` in their names and are converted once, with
:mod:`insalign_ros.core.nav.units`. A white-noise intensity is the root of its power spectral
density (VRW in m/s/sqrt(s), ARW in rad/sqrt(s)).

Attitude: roll, pitch and heading are the aerospace Euler angles of ``C_nb``
(``Rotation.from_euler('ZYX', [heading, pitch, roll])``): heading clockwise from true north,
pitch nose-up positive, roll right-side-down positive.

Attitude error ``phi_n`` (the paper's phi_N, phi_E, phi_D) is the psi-angle convention of
Titterton & Weston: ``C_nb_est = (I - [phi x]) C_nb_true``, so the correction is
``rot_nb_true = Rotation.from_rotvec(phi_n) * rot_nb_est``.

Errors: functions raise ``ValueError`` naming the argument in backticks with the unit; nothing in
the core logs or prints. Time enters as float seconds.
"""
