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
What replaces scipy in ``insalign align`` (issue 16, start-up) gives scipy's results.

Rotation formulas (``nav/dcm.py``, ``frames``), the matrix exponential (``nav/matrix_exp.py``),
the cached quantiles (``nav/quantile_table.py``) and the spectral floor's dilation, each against
the scipy function it stands for, on seeded random inputs.
"""

import math
import warnings

import numpy as np
import pytest
from scipy import linalg, ndimage, special
from scipy.spatial.transform import Rotation

from insalign_ros.core.ekf.discretization import Discretizer
from insalign_ros.core.ekf.process_noise import ProcessNoise
from insalign_ros.core.nav import (dcm, earth, frames, imu_errors, kalman, matrix_exp,
                                   quantile_table, quantiles)
from insalign_ros.core.nav.matrix_exp import expm
from insalign_ros.core.noise.spectral_floor import _dilate

RNG_SEED = 16


def _rotvecs(rng):
    """Rotation vectors from 0 through 1e-5 rad (the series branch) to near pi."""
    v = np.concatenate([rng.normal(size=(300, 3)) * s for s in (1e-5, 3e-4, 0.3, 1.5)])
    v[0] = 0.0
    v[1] = [math.pi - 1e-9, 0.0, 0.0]
    return v


def test_rotvec_and_quaternion_formulas_are_scipys_bit_for_bit():
    rng = np.random.default_rng(RNG_SEED)
    v = _rotvecs(rng)
    C = Rotation.from_rotvec(v).as_matrix()
    assert np.array_equal(dcm.from_rotvec(v), C)
    assert np.array_equal(dcm.quat_from_dcm(C), Rotation.from_matrix(C).as_quat())
    assert np.array_equal(dcm.rotvec_from_dcm(C), Rotation.from_matrix(C).as_rotvec())
    skewed = C + rng.normal(size=C.shape) * 1e-9  # not orthogonal to 1e-12: projected
    assert np.array_equal(dcm.orthonormalize(skewed), Rotation.from_matrix(skewed).as_matrix())
    for one in list(C[::6]) + list(skewed[::6]):  # one matrix: the float path
        assert np.array_equal(dcm.quat_from_dcm(one), Rotation.from_matrix(one).as_quat())
        assert np.array_equal(dcm.quat_from_dcm(one[None]),
                              Rotation.from_matrix(one[None]).as_quat())
    assert dcm.from_rotvec(v[5]).shape == (3, 3)
    with pytest.raises(ValueError, match='determinant'):
        dcm.quat_from_dcm(-np.eye(3))


def _same_bits(ours, theirs):
    """Equal shapes and bytes (``array_equal`` would let -0.0 stand for 0.0)."""
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    return ours.shape == theirs.shape and ours.tobytes() == theirs.tobytes()


def test_quaternion_product_is_scipys_composition_bit_for_bit():
    from scipy.spatial.transform import _rotation_cy  # the backend numpy Rotations use
    rng = np.random.default_rng(RNG_SEED)
    p, q = Rotation.from_rotvec(_rotvecs(rng)), Rotation.from_rotvec(_rotvecs(rng))
    pq, qq = p.as_quat(), q.as_quat()
    assert _same_bits(dcm.quat_multiply(pq, qq), np.asarray(_rotation_cy.compose_quat(pq, qq)))
    assert _same_bits(dcm.quat_compose(pq, qq), (p * q).as_quat())
    assert not _same_bits(dcm.quat_compose(pq, qq), dcm.quat_multiply(pq, qq))  # normalized
    assert _same_bits(dcm.quat_compose(pq[7], qq), (p[7] * q).as_quat())  # broadcast
    for k in range(0, len(pq), 11):  # one pair: the float path
        assert _same_bits(dcm.quat_compose(pq[k], qq[k]), (p[k] * q[k]).as_quat())
        assert _same_bits(dcm.quat_multiply(pq[k], qq[k]),
                          np.asarray(_rotation_cy.compose_quat(pq[k:k + 1], qq[k:k + 1]))[0])


def _attitudes(rng):
    """Return (roll, pitch, heading) and DCMs FRD -> NED of them, then of rotation vectors."""
    n = 600
    rph = np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-1.5, 1.5, n),
                           rng.uniform(0.0, 2 * math.pi, n)])
    rph[:50, 1] = math.pi / 2  # gimbal lock: scipy sets roll to 0
    rph[50:100, 1] = -math.pi / 2
    rph[100:150, 1] = math.pi / 2 - rng.uniform(0.0, 1e-6, 50)  # either side of scipy's 1e-7
    rph[150:200, 1] = -math.pi / 2 + rng.uniform(0.0, 1e-6, 50)
    rph[200:250] = rng.normal(size=(50, 3)) * 1e-9  # near identity, heading either side of 0
    C_euler = frames.C_nb_from_rph(rph[:, 0], rph[:, 1], rph[:, 2])
    C_filter = dcm.from_rotvec(_rotvecs(rng))  # orthonormal DCMs, as the filter's
    return rph, np.concatenate([C_euler, C_filter])


def test_attitude_angles_and_ros_quaternion_are_those_of_rotation_bit_for_bit():
    rng = np.random.default_rng(RNG_SEED)
    rph, C = _attitudes(rng)
    rot = frames.rot_nb_from_rph(rph[:, 0], rph[:, 1], rph[:, 2])
    assert _same_bits(C[:len(rph)], rot.as_matrix())  # from_euler's composition
    with pytest.warns(UserWarning, match='Gimbal lock'):
        theirs = np.stack(frames.rph_from_rot_nb(Rotation.from_matrix(C)), -1)
    ours = np.stack(frames.rph_from_C_nb(C), -1)
    assert _same_bits(ours, theirs)
    locked = np.abs(np.abs(ours[:, 1]) - math.pi / 2) <= 1e-7
    assert 100 <= np.sum(locked) < 200 and np.all(ours[locked, 0] == 0.0)
    assert np.all((ours[:, 2] >= 0.0) & (ours[:, 2] < 2 * math.pi))
    assert np.any(ours[200:250, 2] > 6.28) and np.any(ours[200:250, 2] < 1e-8)  # wrapped
    # the report's quaternion: (enu_ned * Rotation.from_matrix(C_nb)) * frd_flu, sign included
    quat = frames.rot_enu_flu_from_rot_nb(Rotation.from_matrix(C)).as_quat()
    assert _same_bits(frames.quat_enu_flu_from_C_nb(C), quat)
    assert _same_bits(frames.quat_enu_flu_from_C_nb(C[:, None])[:, 0], quat)
    # every one through the float path (a libm hypot other than numpy's would show here)
    one_by_one = np.array([dcm.euler_zyx_from_dcm(m) for m in C])
    assert _same_bits(one_by_one, dcm.euler_zyx_from_dcm(C))  # = the batched, scipy's above
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # scipy's gimbal-lock warning, tested above
        for k in range(0, len(C), 7):  # one matrix (the report's): floats
            rot_k = Rotation.from_matrix(C[k])
            assert _same_bits(np.stack(frames.rph_from_C_nb(C[k])),
                              np.stack(frames.rph_from_rot_nb(rot_k)))
            assert _same_bits(frames.quat_enu_flu_from_C_nb(C[k]),
                              frames.rot_enu_flu_from_rot_nb(rot_k).as_quat())
        for k in range(0, 200, 40):  # a few (up to dcm._FEW): floats too
            rot_k = Rotation.from_matrix(C[k:k + 5])
            assert _same_bits(np.stack(frames.rph_from_C_nb(C[k:k + 5])),
                              np.stack(frames.rph_from_rot_nb(rot_k)))
            assert _same_bits(frames.quat_enu_flu_from_C_nb(C[k:k + 5]),
                              frames.rot_enu_flu_from_rot_nb(rot_k).as_quat())
    assert _same_bits(frames.C_nb_from_rph(0.1, 0.2, 0.3),
                      frames.rot_nb_from_rph(0.1, 0.2, 0.3).as_matrix())


def _van_loan_matrices():
    """Van Loan's M of the fine filter: paper, tactical and MEMS noise; 0.01 to 10 s."""
    lat = math.radians(35.7)
    disc = Discretizer(1, earth.gravity_n(lat, 0.0), lat, 0.0)
    C = Rotation.from_rotvec([0.01, -0.02, 2.0]).as_matrix()[None]
    F = disc.system_matrix(C)[0]
    n = F.shape[0]
    for arw, vrw in ((1.7e-5, 2.9e-8), (1e-3, 3e-6), (1e-2, 1e-4)):
        Qc = ProcessNoise(arw, vrw, 1e-9, 1e-11).Qc
        for T in (0.01, 1.0, 2.0, 10.0):
            M = np.zeros((2 * n, 2 * n))
            M[:n, :n], M[:n, n:], M[n:, n:] = -F * T, Qc * T, F.T * T
            yield M


def _filter_van_loan_matrices(monkeypatch):
    """
    Return every M ``kalman.van_loan`` builds for these filter cases.

    12 and 13 states (heading reference), the four grades, four latitudes, at rest and moving,
    over 0.01 s to an hour's gap.
    """
    seen = []

    def recording_expm(M):
        seen.append(M.copy())
        return expm(M)

    monkeypatch.setattr(kalman, 'expm', recording_expm)
    rng = np.random.default_rng(RNG_SEED)
    for name, spec in imu_errors.GRADES.items():
        noise = ProcessNoise(spec.accel_vrw, spec.gyro_arw, spec.accel_bias_sd * 1e-3,
                             spec.gyro_bias_sd * 1e-3)
        for latitude_deg in (0.0, 32.8, 51.08, 80.0):
            lat = math.radians(latitude_deg)
            disc = Discretizer(1, earth.gravity_n(lat, 0.0), lat, 0.0)
            C = Rotation.from_rotvec(rng.normal(size=3) * [0.02, 0.02, 3.0]).as_matrix()[None]
            f_n = -earth.gravity_n(lat, 0.0)[None] + rng.normal(size=(1, 3))
            for T in (0.01, 0.5, 1.0, 2.0, 10.0, 60.0, 600.0, 3600.0):  # to a data gap
                for F in (disc.system_matrix(C), disc.system_matrix(C, f_n)):
                    kalman.van_loan(F, noise.Qc, T)  # 13 states: the Discretizer's
                    kalman.van_loan(F[:, :12, :12], noise.Qc[:12, :12], T)  # multi_position
    monkeypatch.undo()
    return seen


def test_matrix_exponential_is_scipys_bit_for_bit_on_the_filters_van_loan_matrices(
        monkeypatch):
    matrices = _filter_van_loan_matrices(monkeypatch)
    assert len(matrices) == 4 * 4 * 8 * 2 * 2
    assert {M.shape for M in matrices} == {(24, 24), (26, 26)}
    degrees = set()
    for M in matrices:
        m, s, _ = matrix_exp._structure(M)
        degrees.add((m, s > 0))
        assert _same_bits(expm(M), linalg.expm(M))
    assert {3, 5, 7, 9, 13} <= {m for m, _ in degrees} and (13, True) in degrees


def _random_matrices(rng):
    """
    Yield sizes 1..30 at 1-norms from 1e-4 to 1e3 (every degree, up to 10 squarings).

    Dense, upper and lower triangular, sparse (zeros and -0.0 as the Van Loan M has).
    """
    for k in range(400):
        n = int(rng.integers(1, 31))
        A = rng.normal(size=(n, n)) * 10 ** rng.uniform(-4.0, 3.0) / n
        kind = k % 4
        if kind == 1:
            A = np.triu(A)
        elif kind == 2:
            A = np.tril(A)
        elif kind == 3:
            A[rng.random((n, n)) < 0.5] = 0.0
            A[rng.random((n, n)) < 0.1] = -0.0
        yield A


def test_matrix_exponential_is_scipys_bit_for_bit_on_random_matrices():
    rng = np.random.default_rng(RNG_SEED)
    degrees = set()
    for A in _random_matrices(rng):
        m, s, _ = matrix_exp._structure(A) if A.shape[0] > 1 else (0, 0, None)
        degrees.add((m, s > 0))
        assert _same_bits(expm(A), linalg.expm(A)), (A.shape, m, s)
    assert {3, 5, 7, 9, 13} <= {m for m, _ in degrees} and (13, True) in degrees
    for D in (np.diag([0.5, -1.0, 2.0]), np.array([[0.3]])):
        assert _same_bits(expm(D), linalg.expm(D))


def test_without_numpys_lapack_the_exponential_agrees_with_scipy_to_round_off(monkeypatch):
    # numpy built without a LAPACK ctypes can reach: numpy.linalg.solve of V - U, not its
    # transpose's factors, so not the same bits
    monkeypatch.setattr(matrix_exp, '_LAPACK', None)
    rng = np.random.default_rng(RNG_SEED)
    cases = [rng.normal(size=(8, 8)) * s for s in (1e-3, 0.03, 0.1, 0.5, 1.0, 3.0, 10.0)]
    differ = 0
    for A in cases + list(_van_loan_matrices()):
        ours, theirs = expm(A), linalg.expm(A)
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=2e-14 * np.abs(theirs).max())
        differ += not _same_bits(ours, theirs)
    assert differ > 0  # the fallback ran


def test_van_loan_noise_agrees_with_scipys_exponential():
    # Qd's blocks span ten decades (accelerometer to gyro-bias noise): compare each element
    # with the geometric mean of its two variances.
    for M in _van_loan_matrices():
        n = M.shape[0] // 2
        F, Qc, T = -M[:n, :n], M[:n, n:], 1.0
        Phi, Qd = kalman.van_loan(F, Qc, T)
        E = linalg.expm(M)
        Phi_ref = E[n:, n:].T
        Qd_ref = Phi_ref @ E[:n, n:]
        Qd_ref = 0.5 * (Qd_ref + Qd_ref.T)
        assert np.array_equal(Phi, Phi_ref)
        scale = np.sqrt(np.outer(np.diag(Qd_ref), np.diag(Qd_ref)))
        assert np.all(np.abs(Qd - Qd_ref) <= 1e-6 * scale + 1e-300)
        np.testing.assert_allclose(np.diag(Qd), np.diag(Qd_ref), rtol=1e-9)


def test_cached_quantiles_are_scipys_bit_for_bit():
    for (p, dof), value in quantile_table.CHI2_ISF.items():
        assert value == float(special.chdtri(dof, p)), (p, dof)
        assert quantiles.chi2_isf(p, dof) == value
    for (p, dof), value in quantile_table.CHI2_PPF.items():
        assert value == float(2.0 * special.gammaincinv(dof / 2, p)), (p, dof)
        assert quantiles.chi2_ppf(p, dof) == value
    for p, value in quantile_table.NORM_PPF.items():
        assert value == float(special.ndtri(p)), p
    # the NIS monitor's two-sided pair, and a value outside the table (scipy's, uncached)
    q = np.array([(1.0 - 0.999) / 2.0, (1.0 + 0.999) / 2.0])
    assert np.array_equal(quantiles.chi2_ppf(q, 180), 2.0 * special.gammaincinv(90.0, q))
    assert quantiles.chi2_ppf(0.3, 7.5) == 2.0 * special.gammaincinv(3.75, 0.3)


def test_the_table_holds_what_its_generator_writes():
    import importlib.util
    import pathlib
    path = pathlib.Path(__file__).resolve().parents[2] / 'tools' / 'make_quantile_table.py'
    spec = importlib.util.spec_from_file_location('make_quantile_table', path)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    isf, ppf, norm = tool.arguments()
    assert sorted(quantile_table.CHI2_ISF) == sorted(isf)
    assert sorted(quantile_table.CHI2_PPF) == sorted(ppf)
    assert sorted(quantile_table.NORM_PPF) == sorted(norm)


@pytest.mark.parametrize('bins', [1, 4, 9, 10, 57, 200])
def test_line_dilation_is_ndimage_binary_dilation(bins):
    rng = np.random.default_rng(RNG_SEED + bins)
    for share in (0.01, 0.1, 0.5):
        mask = rng.random((bins, 3)) < share
        expected = ndimage.binary_dilation(mask, structure=np.ones((9, 1), dtype=bool))
        assert np.array_equal(_dilate(mask, 4), expected)
