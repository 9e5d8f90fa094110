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
"""WGS-84 Earth model against published constants (NIMA TR8350.2) and closed forms."""

import math

import numpy as np
import pytest

from insalign_ros.core.nav import earth

A = 6378137.0
B = 6356752.3142  # WGS-84 semi-minor axis [m], TR8350.2 table 3.3
E2 = 6.69437999014e-3  # first eccentricity squared, TR8350.2 table 3.3
GAMMA_E = 9.7803253359  # normal gravity at the equator [m/s^2], TR8350.2 table 3.4
GAMMA_P = 9.8321849378  # normal gravity at the poles [m/s^2], TR8350.2 table 3.4
M_RATIO = 0.00344978650684  # omega^2 a^2 b / GM, TR8350.2 table 3.4


def test_constants():
    assert earth.A == A
    assert earth.OMEGA_IE == 7.292115e-5
    assert earth.E2 == pytest.approx(E2, rel=1e-11)
    assert A * (1 - earth.F) == pytest.approx(B, abs=1e-4)
    assert earth._M == pytest.approx(M_RATIO, rel=1e-9)


@pytest.mark.parametrize('latitude_deg, expected', [(0.0, GAMMA_E), (90.0, GAMMA_P),
                                                    (-90.0, GAMMA_P)])
def test_normal_gravity_equator_and_poles(latitude_deg, expected):
    assert earth.normal_gravity(math.radians(latitude_deg)) == pytest.approx(expected,
                                                                             abs=1e-9)


@pytest.mark.parametrize('latitude_deg', [12.0, 35.7, 45.0, -60.0, 80.0])
def test_normal_gravity_is_somigliana(latitude_deg):
    # Somigliana's closed form written with both published end values.
    s2 = math.sin(math.radians(latitude_deg)) ** 2
    c2 = 1.0 - s2
    expected = (A * GAMMA_E * c2 + B * GAMMA_P * s2) / math.sqrt(A ** 2 * c2 + B ** 2 * s2)
    assert earth.normal_gravity(math.radians(latitude_deg)) == pytest.approx(expected,
                                                                             abs=2e-9)
    assert earth.normal_gravity(math.radians(-latitude_deg)) == earth.normal_gravity(
        math.radians(latitude_deg))


@pytest.mark.parametrize('latitude_deg', [0.0, 35.7, 90.0])
def test_gravity_height_gradient_is_free_air(latitude_deg):
    L = math.radians(latitude_deg)
    gradient = (earth.normal_gravity(L, 10.0) - earth.normal_gravity(L, -10.0)) / 20.0
    assert gradient == pytest.approx(-3.086e-6, rel=2e-3)
    # Second-order term 3 gamma h^2 / a^2 (TR8350.2 eq. 4-3).
    g0, h = earth.normal_gravity(L), 10_000.0
    s2 = math.sin(L) ** 2
    expected = g0 * (1 - 2 / A * (1 + earth.F + M_RATIO - 2 * earth.F * s2) * h
                     + 3 * h ** 2 / A ** 2)
    assert earth.normal_gravity(L, h) == pytest.approx(expected, abs=1e-9)
    assert earth.normal_gravity(L, h) - g0 == pytest.approx(-0.03086, rel=5e-3)


def test_gravity_vector_points_down():
    L = math.radians(35.7)
    np.testing.assert_array_equal(earth.gravity_n(L, 120.0),
                                  [0.0, 0.0, earth.normal_gravity(L, 120.0)])
    assert earth.gravity_n(L)[2] == pytest.approx(9.797, abs=1e-3)  # the g = 9.797


def test_radii_of_curvature_at_equator_and_pole():
    r_n, r_e = earth.radii_of_curvature(0.0)
    assert r_n == pytest.approx(A * (1 - E2), abs=1e-3)      # 6335439.327 m
    assert r_n == pytest.approx(6335439.327, abs=1e-3)
    assert r_e == pytest.approx(A, abs=1e-6)
    r_n, r_e = earth.radii_of_curvature(math.pi / 2)
    assert r_n == pytest.approx(A ** 2 / B, abs=1e-3)        # 6399593.626 m, both equal
    assert r_e == pytest.approx(A ** 2 / B, abs=1e-3)
    assert r_n == pytest.approx(6399593.626, abs=1e-3)


def test_radii_of_curvature_mid_latitude():
    L = math.radians(45.0)
    w = math.sqrt(1 - E2 * 0.5)
    r_n, r_e = earth.radii_of_curvature(L)
    assert r_n == pytest.approx(A * (1 - E2) / w ** 3, rel=1e-12)
    assert r_e == pytest.approx(A / w, rel=1e-12)
    assert r_n < r_e


@pytest.mark.parametrize('latitude_deg', [0.0, 35.7, -35.7, 60.0, 90.0])
def test_earth_rate_ned(latitude_deg):
    L = math.radians(latitude_deg)
    w = earth.omega_ie_n(L)
    np.testing.assert_allclose(w, 7.292115e-5 * np.array([math.cos(L), 0.0, -math.sin(L)]),
                               rtol=0, atol=1e-18)
    assert np.linalg.norm(w) == pytest.approx(7.292115e-5, rel=1e-14)


def test_earth_rate_values():
    np.testing.assert_allclose(earth.omega_ie_n(0.0), [7.292115e-5, 0.0, 0.0], atol=1e-20)
    # Northern hemisphere: the Earth-rate vector points up (negative down component).
    w = earth.omega_ie_n(math.radians(35.7))
    assert w[0] == pytest.approx(5.92181e-5, rel=1e-5)
    assert w[2] == pytest.approx(-4.25525e-5, rel=1e-5)
    assert earth.omega_ie_n(math.radians(-35.7))[2] == pytest.approx(4.25525e-5, rel=1e-5)


@pytest.mark.parametrize('bad', [math.radians(90.01), -2.0, math.nan, math.inf])
def test_check_latitude_rejects(bad):
    with pytest.raises(ValueError, match='`latitude`'):
        earth.check_latitude(bad)


def test_check_latitude_accepts_the_range():
    assert earth.check_latitude(np.float32(0.5)) == pytest.approx(0.5)
    assert earth.check_latitude(-math.pi / 2) == -math.pi / 2
