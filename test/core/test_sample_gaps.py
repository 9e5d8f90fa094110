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
"""Samples lost in transport: the gap bridged, its rotation's uncertainty in the covariance."""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment import sample_gaps
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames
from insalign_ros.options.sim import SimConfig


def test_bridge_interpolates_the_gap_and_prices_it():
    dt = np.array([0.01, 0.01, 0.05, 0.01, 0.01])
    w = np.array([[[0.0, 0.0, 0.1], [0.0, 0.0, 0.2], [0.0, 0.0, 0.6], [0.0, 0.0, 0.7],
                   [0.0, 0.0, 0.7]]])
    f = np.ones((1, 5, 3))
    w2, f2, var = sample_gaps.bridge(w, f, dt, [0])
    np.testing.assert_allclose(w2[0, 2], [0.0, 0.0, 0.4])  # the mean of the gap's ends
    np.testing.assert_array_equal(np.delete(w2, 2, axis=1), np.delete(w, 2, axis=1))
    np.testing.assert_allclose(var[0], [0.0, 0.0, (0.5 * 0.4 * 0.05) ** 2, 0.0, 0.0])
    np.testing.assert_array_equal(f2, f)
    same = sample_gaps.bridge(w, f, np.full(5, 0.01), [0])
    assert same[0] is w and same[1] is f and same[2] is None


def test_the_gap_before_a_batch_is_bridged_with_the_sample_before_it():
    w = np.arange(12.0).reshape(1, 4, 3)
    dt = np.array([0.03, 0.01, 0.01, 0.01])
    previous = (np.zeros((1, 3)), np.zeros((1, 3)))
    w2, _, var = sample_gaps.bridge(w, w, dt, [0], previous)
    np.testing.assert_allclose(w2[0, 0], 0.5 * w[0, 0])
    assert var[0, 0] > 0.0 and not var[0, 1:].any()
    assert sample_gaps.bridge(w, w, dt, [0])[2] is None  # no neighbour: left alone


def test_a_starved_subscriber_loses_samples_in_a_turn_and_says_so():
    """
    The demo's moves (knock, drive turning 90 deg, turn back) with bursts of 5-50 samples lost.

    28 % of the samples from 21 s on, as a starved node lost them live. Held over each gap,
    the sample after it gave RMS(error/sigma) 2.6/2.2/2.9 over these runs; bridged and priced,
    every angle within 3.5 sigma.
    """
    motion = ('knock,at=20,accel_mps2=1.5,yaw_deg=10;drive,at=30,duration_s=5,accel_mps2=0.5;'
              'drive,duration_s=10,turn_deg=-90;drive,duration_s=5,accel_mps2=-0.5;'
              'turn,at=52,duration_s=5,angle_deg=90')  # tools/demo.py motion_scenario(60)
    truth = np.radians([1.0, -2.0, 137.0])
    ratios = []
    for seed in range(5):
        config = SimConfig('cli', grade='paper', seed=seed, duration_s=70.0, latitude_deg=35.7,
                           roll_deg=1.0, pitch_deg=-2.0, heading_deg=137.0, motion=motion)
        block = config.simulator().next_block(7000)
        keep = np.ones(7000, dtype=bool)
        rng, k = np.random.default_rng(100 + seed), 2100
        while k < 5800:
            n = int(rng.integers(5, 50))
            keep[k:k + n] = False
            k += n + int(rng.integers(10, 40))
        cfg = AlignmentConfig(latitude_rad=math.radians(35.7), zero_rate='auto',
                              noise_auto=True, stationarity_detector=True)
        last = StaticAligner(cfg).add_samples(config.stamps_ns(0, 7000)[keep],
                                              block.f_b[None, keep],
                                              block.omega_ib_b[None, keep])[-1]
        assert last.heading_known
        ratios.append(np.abs(frames.wrap_to_pi(last.rph[0] - truth)) / last.rph_sd[0])
    ratios = np.array(ratios)
    assert ratios.max() < 3.5, ratios
    assert np.sqrt(np.mean(ratios ** 2)) < 1.5, ratios


@pytest.mark.parametrize('dt_s', [0.01, 0.02])
def test_no_gap_no_change(dt_s):
    w = np.random.default_rng(1).normal(size=(2, 50, 3))
    assert sample_gaps.bridge(w, w, np.full(50, dt_s), [0, 20])[2] is None
    jittered = dt_s * (1.0 + 0.02 * np.random.default_rng(2).standard_normal(50))
    assert sample_gaps.bridge(w, w, jittered, [0, 20])[2] is None


@pytest.mark.parametrize('seed', [0, 1])
def test_a_gap_too_long_to_bridge_sample_by_sample_in_a_turn(seed):
    # The slow suite's demo, live under load: 1.07 s lost at 40 s, in the drive's 9 deg/s turn
    # (longer than max_gap_s = 1 s: a gap, not a bridged sample). Held over it, the attitude
    # ended 9.6 deg off at a 0.57 deg sigma (17 sigma); carried on the ends' mean, within 3.
    motion = ('knock,at=20,accel_mps2=1.5,yaw_deg=10;drive,at=30,duration_s=5,accel_mps2=0.5;'
              'drive,duration_s=10,turn_deg=-90;drive,duration_s=5,accel_mps2=-0.5;'
              'turn,at=52,duration_s=5,angle_deg=90')
    truth = np.radians([1.0, -2.0, 137.0])
    config = SimConfig('cli', grade='paper', seed=seed, duration_s=70.0, latitude_deg=35.7,
                       roll_deg=1.0, pitch_deg=-2.0, heading_deg=137.0, motion=motion)
    block = config.simulator().next_block(7000)
    keep = np.ones(7000, dtype=bool)
    keep[4000:4107] = False
    cfg = AlignmentConfig(latitude_rad=math.radians(35.7), zero_rate='auto', noise_auto=True,
                          stationarity_detector=True)
    aligner = StaticAligner(cfg)
    last = aligner.add_samples(config.stamps_ns(0, 7000)[keep], block.f_b[None, keep],
                               block.omega_ib_b[None, keep])[-1]
    assert aligner.gate.counters.gaps == 1 and aligner.resets == 0 and last.heading_known
    ratios = np.abs(frames.wrap_to_pi(last.rph[0] - truth)) / last.rph_sd[0]
    assert ratios.max() < 3.0, ratios
    assert abs(math.degrees(frames.wrap_to_pi(last.rph[0, 2] - truth[2]))) < 2.0
