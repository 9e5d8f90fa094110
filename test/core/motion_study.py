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
"""Seeded Monte Carlo of the aligner through motion scenarios (random attitude per run)."""

import dataclasses
import math

import numpy as np

from helpers import phi_errors, rph_errors, stamps_ns, T0_NS
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim, motion_profile as mp

L = math.radians(35.7)
PAPER = imu_errors.GRADES['paper']


def segments(name, at_s=300.0):
    """Return the issue's scenarios, starting at ``at_s``."""
    if name == 'rest':
        return []
    if name == 'knock':
        return [mp.Segment.make('knock', 2.0, at_s, accel_mps2=1.5, yaw_deg=10.0)]
    if name == 'turn':
        return [mp.Segment.make('turn', 5.0, at_s, angle_deg=90.0)]
    if name.startswith('drive'):
        cruise = {'drive': 10.0, 'drive60': 50.0}[name]
        return [mp.Segment.make('drive', 5.0, at_s, accel_mps2=0.5),
                mp.Segment.make('drive', cruise, None, turn_deg=-90.0),
                mp.Segment.make('drive', 5.0, None, accel_mps2=-0.5)]
    if name == 'startup':
        return [mp.Segment.make('shake', 30.0, 0.0, accel_mps2=0.5, accel_hz=2.0,
                                yaw_deg=20.0, yaw_hz=0.2)]
    if name == 'startup_drive':
        return [mp.Segment.make('drive', 5.0, 0.0, accel_mps2=0.5),
                mp.Segment.make('drive', 10.0, None, turn_deg=90.0),
                mp.Segment.make('drive', 5.0, None, accel_mps2=-0.5)]
    raise ValueError(name)


@dataclasses.dataclass
class Study:
    solutions: list
    rot_true: list  # per solution: true Rotation stack over runs
    aligner: StaticAligner
    rph_true_deg: np.ndarray


def run(name, runs=25, seed=1, duration_s=600.0, rate_hz=50.0, spec=PAPER, config=None,
        at_s=300.0, disturbances=None):
    rng = np.random.default_rng(seed)
    rph = np.column_stack([rng.uniform(-20, 20, runs), rng.uniform(-20, 20, runs),
                           rng.uniform(0, 360, runs)])
    profile = mp.MotionProfile(segments(name, at_s))
    f_b, w_b, rph_true = [], [], []
    for r in range(runs):
        data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians(rph[r]), duration_s,
                                           rate_hz, spec, seed * 1000 + r, disturbances,
                                           motion=profile)
        f_b.append(data.f_b)
        w_b.append(data.omega_ib_b)
        rph_true.append(data.rph_true)
    f_b, w_b, rph_true = np.array(f_b), np.array(w_b), np.array(rph_true)
    t_ns = stamps_ns(f_b.shape[1], rate_hz)
    config = config or AlignmentConfig(latitude_rad=L).with_sensor(spec)
    aligner = StaticAligner(config, runs=runs)
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    rot_true = []
    for s in solutions:
        k = int(round((s.t_ns - T0_NS) * 1e-9 * rate_hz))
        rot_true.append(frames.rot_nb_from_rph(*rph_true[:, k].T))
    return Study(solutions, rot_true, aligner, rph)


def z_scores(study, index):
    s, rot = study.solutions[index], study.rot_true[index]
    return rph_errors(s, rot) / s.rph_sd


def attitude_nees(study, index):
    s, rot = study.solutions[index], study.rot_true[index]
    e = phi_errors(s, rot)
    return np.einsum('ri,rij,rj->r', e, np.linalg.inv(s.phi_cov_n), e)
