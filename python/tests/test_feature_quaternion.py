"""quatfeat.FeatureQuaternion and the one-feature functions against the numpy reference."""

import copy
import math
import pathlib
import pickle
import re

import numpy as np
import pytest

import quatfeat
from quatfeat import FeatureQuaternion as FQ

import reference as ref

RNG_SEED = 7
ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_from_point_matches_reference_and_round_trips():
    rng = np.random.default_rng(RNG_SEED)
    for p in rng.normal(scale=5.0, size=(20, 3)):
        f = FQ.from_point(p)
        np.testing.assert_allclose(f.coeffs(), ref.from_point(p), rtol=0, atol=1e-15)
        np.testing.assert_allclose(f.point(), p, rtol=1e-14)
        assert not f.is_at_infinity()


def test_inputs_may_be_lists_tuples_and_int_arrays():
    a = FQ.from_point([1, 2, 3]).coeffs()
    np.testing.assert_array_equal(FQ.from_point((1.0, 2.0, 3.0)).coeffs(), a)
    np.testing.assert_array_equal(FQ.from_point(np.array([1, 2, 3])).coeffs(), a)


def test_coeffs_are_xyzw_vector_part_first():
    f = FQ.from_coeffs([0.0, 0.0, 3.0, 4.0], normalize=True)
    c = f.coeffs()
    assert isinstance(c, np.ndarray) and c.dtype == np.float64 and c.shape == (4,)
    np.testing.assert_allclose(c, [0.0, 0.0, 0.6, 0.8], atol=1e-16)
    np.testing.assert_allclose(f.vec(), [0.0, 0.0, 0.6], atol=1e-16)
    assert f.w() == pytest.approx(0.8, abs=1e-16)
    np.testing.assert_allclose(f.point(), [0.0, 0.0, 0.75], atol=1e-15)


def test_from_bearing_is_at_infinity():
    f = FQ.from_bearing([0.0, 3.0, 4.0])
    np.testing.assert_allclose(f.coeffs(), [0.0, 0.6, 0.8, 0.0], atol=1e-16)
    assert f.is_at_infinity()
    np.testing.assert_allclose(f.bearing(), [0.0, 0.6, 0.8], atol=1e-16)
    assert f.inverse_depth() == 0.0
    assert FQ.from_point([0.0, 0.0, 1.0]).is_at_infinity(tolerance=0.8)
    assert not FQ.from_point([0.0, 0.0, 1.0]).is_at_infinity(tolerance=0.7)


def test_from_inverse_depth_and_bearing_depth():
    u = np.array([1.0, -2.0, 2.0])
    np.testing.assert_allclose(FQ.from_inverse_depth(u, 0.5).point(), u / 3.0 * 2.0, rtol=1e-14)
    np.testing.assert_allclose(FQ.from_bearing_depth(u, 6.0).point(), u * 2.0, rtol=1e-14)
    assert FQ.from_inverse_depth(u, 0.0).is_at_infinity()
    assert FQ.from_bearing_depth(u, math.inf).is_at_infinity()
    assert FQ.from_point(u).inverse_depth() == pytest.approx(1.0 / 3.0, rel=1e-14)


@pytest.mark.parametrize(
    "make",
    [
        lambda: FQ.from_coeffs([0.0, 0.0, 0.0, 0.0]),
        lambda: FQ.from_coeffs([0.0, math.nan, 0.0, 1.0]),
        lambda: FQ.from_coeffs([0.0, 0.0, math.inf, 1.0]),
        lambda: FQ.from_point([1.0, math.nan, 0.0]),
        lambda: FQ.from_point([1.0, 2.0]),
        lambda: FQ.from_point([[1.0, 2.0, 3.0]]),
        lambda: FQ.from_point(["a", "b", "c"]),
        lambda: FQ.from_bearing([0.0, 0.0, 0.0]),
        lambda: FQ.from_bearing([math.inf, 0.0, 0.0]),
        lambda: FQ.from_inverse_depth([1.0, 0.0, 0.0], math.nan),
        lambda: FQ.from_bearing_depth([1.0, 0.0, 0.0], math.nan),
        lambda: FQ.from_coeffs([1.0, 0.0, 0.0]),
    ],
)
def test_bad_input_raises_value_error(make):
    with pytest.raises(ValueError):
        make()


def test_from_coeffs_refuses_a_non_unit_input_unless_asked_to_normalize():
    c = np.array([1.0, 2.0, 2.0, 4.0])
    with pytest.raises(ValueError, match="unit"):
        FQ.from_coeffs(c)
    np.testing.assert_allclose(FQ.from_coeffs(c, normalize=True).coeffs(), c / 5.0, atol=1e-16)
    # Within 1e-6 of unit is accepted (and normalized).
    near = np.array([0.0, 0.0, 0.6, 0.8]) * (1.0 + 5e-7)
    np.testing.assert_allclose(FQ.from_coeffs(near).coeffs(), [0.0, 0.0, 0.6, 0.8], atol=1e-15)
    with pytest.raises(ValueError):
        FQ.from_coeffs([0.0, 0.0, 0.0, 0.0], normalize=True)


def test_default_is_the_origin():
    np.testing.assert_array_equal(FQ().coeffs(), [0.0, 0.0, 0.0, 1.0])


def test_boxplus_boxminus_match_reference():
    rng = np.random.default_rng(RNG_SEED)
    for f_c, d in zip(ref.random_features(rng, 20), rng.normal(size=(20, 3))):
        f = FQ.from_coeffs(f_c)
        y = f.boxplus(d)
        np.testing.assert_allclose(y.coeffs(), ref.boxplus(f_c, d), atol=1e-14)
        np.testing.assert_allclose(y.boxminus(f), ref.boxminus(y.coeffs(), f_c), atol=1e-12)
        # boxminus is the inverse of the chart for |d| < pi.
        d_small = d / np.linalg.norm(d) * 0.9 * math.pi * rng.uniform()
        np.testing.assert_allclose(f.boxplus(d_small).boxminus(f), d_small, atol=1e-12)


def test_shortest_boxminus_identifies_f_with_minus_f():
    f = FQ.from_point([1.0, 2.0, 3.0])
    g = FQ.from_coeffs(-f.coeffs())
    assert np.linalg.norm(g.boxminus(f)) == pytest.approx(math.pi, abs=1e-12)
    np.testing.assert_allclose(g.shortest_boxminus(f), 0.0, atol=1e-12)
    assert g.is_approx(f)
    assert not FQ.from_point([1.0, 2.0, 3.1]).is_approx(f)


def test_plus_jacobian_matches_formula_and_central_differences():
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-6
    for f_c in ref.random_features(rng, 10):
        f = FQ.from_coeffs(f_c)
        J = f.plus_jacobian()
        assert J.shape == (4, 3)
        np.testing.assert_allclose(J, ref.plus_jacobian(f.coeffs()), atol=1e-15)
        num = np.column_stack(
            [(f.boxplus(h * e).coeffs() - f.boxplus(-h * e).coeffs()) / (2 * h) for e in np.eye(3)]
        )
        np.testing.assert_allclose(J, num, atol=1e-9)
        np.testing.assert_allclose(f.minus_jacobian(), J.T, atol=0)


def test_transform_matches_reference_and_jacobians():
    rng = np.random.default_rng(RNG_SEED)
    R = ref.rotation(rng.normal(size=3))
    p = rng.normal(size=3)
    h = 1e-6
    for f_c in ref.random_features(rng, 8):
        f = FQ.from_coeffs(f_c)
        g, J_f, J_pose = quatfeat.transform(f, R, p)
        np.testing.assert_allclose(g.coeffs(), ref.transform(f_c[None, :], R, p)[0], atol=1e-14)
        assert J_f.shape == (3, 3) and J_pose.shape == (3, 6)
        num_f = np.column_stack(
            [
                (
                    quatfeat.transform(f.boxplus(h * e), R, p)[0].boxminus(g)
                    - quatfeat.transform(f.boxplus(-h * e), R, p)[0].boxminus(g)
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(J_f, num_f, atol=1e-8)
        # The pose error: R_KJ = (I - [theta x]) R^ to first order, p_J_K = p^ + p~.
        def moved(x):
            return quatfeat.transform(f, ref.rotation(-x[:3]) @ R, p + x[3:])[0].boxminus(g)

        num_pose = np.column_stack([(moved(h * e) - moved(-h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(J_pose, num_pose, atol=1e-8)


def test_project_matches_reference_and_jacobian():
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-6
    for p in rng.normal(size=(10, 3)) + [0.0, 0.0, 3.0]:
        g = FQ.from_point(p)
        y, J, valid = quatfeat.project(g)
        assert valid is True
        np.testing.assert_allclose(y, p[:2] / p[2], rtol=1e-14)
        num = np.column_stack(
            [(quatfeat.project(g.boxplus(h * e))[0] - quatfeat.project(g.boxplus(-h * e))[0]) / (2 * h)
             for e in np.eye(3)]
        )
        np.testing.assert_allclose(J, num, atol=1e-8)
    assert quatfeat.project(FQ.from_point([0.0, 0.0, -2.0]))[2] is False
    y, J, valid = quatfeat.project(FQ.from_bearing([1.0, 0.0, 0.0]))
    assert valid is False
    np.testing.assert_array_equal(y, 0.0)
    np.testing.assert_array_equal(J, 0.0)


def test_initial_covariance():
    np.testing.assert_allclose(quatfeat.initial_covariance("vector"), 5.0 / 18.0 * np.eye(3), atol=1e-16)
    # E[arccos^2(|sin phi| c)] / 3 with phi, c uniform (docs/math.md section 5), by the
    # midpoint rule on a grid.
    n = 1500
    phi = (np.arange(n) + 0.5) / n * (math.pi / 2)
    c = (np.arange(n) + 0.5) / n
    var = np.mean(np.arccos(np.abs(np.sin(phi))[:, None] * c[None, :]) ** 2) / 3.0
    log_cov = quatfeat.initial_covariance()
    np.testing.assert_allclose(quatfeat.initial_covariance("log"), log_cov, atol=0)
    np.testing.assert_allclose(log_cov, var * np.eye(3), rtol=1e-5, atol=1e-12)
    with pytest.raises(ValueError, match="chart"):
        quatfeat.initial_covariance("quaternion")


def test_repr_copy_and_version():
    f = FQ.from_point([1.0, 2.0, 3.0])
    r = repr(f)
    assert r.startswith("FeatureQuaternion([")
    parsed = eval(r, {"FeatureQuaternion": FQ.from_coeffs})
    np.testing.assert_allclose(parsed.coeffs(), f.coeffs(), rtol=0, atol=1e-16)
    g = copy.deepcopy(f)
    np.testing.assert_array_equal(g.coeffs(), f.coeffs())
    header = (ROOT / "include" / "quatfeat" / "version.hpp").read_text()
    parts = [re.search(rf"QUATFEAT_VERSION_{k} (\d+)", header).group(1) for k in ("MAJOR", "MINOR", "PATCH")]
    assert quatfeat.__version__ == ".".join(parts)


def test_pickle_round_trips_exactly():
    f = FQ.from_point([1.0, -2.0, 3.0]).boxplus([0.3, 0.2, 0.1])
    g = pickle.loads(pickle.dumps(f))
    np.testing.assert_array_equal(g.coeffs(), f.coeffs())
