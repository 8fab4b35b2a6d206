"""quatfeat.batch against the numpy reference, the one-feature API and central differences."""

import concurrent.futures
import threading
import time

import numpy as np
import pytest

import quatfeat
from quatfeat import FeatureQuaternion as FQ
from quatfeat import batch

import reference as ref

N = 200


@pytest.fixture
def rng():
    return np.random.default_rng(11)


def test_boxplus_matches_reference_and_one_feature_api(rng):
    F = ref.random_features(rng, N)
    D = rng.normal(size=(N, 3))
    out = batch.boxplus(F, D)
    assert out.shape == (N, 4) and out.dtype == np.float64 and out.flags["C_CONTIGUOUS"]
    np.testing.assert_allclose(out, ref.boxplus(F, D), atol=1e-14)
    for i in range(0, N, 17):
        np.testing.assert_allclose(out[i], FQ.from_coeffs(F[i]).boxplus(D[i]).coeffs(), atol=1e-15)


def test_boxminus_matches_reference_and_inverts_boxplus(rng):
    X = ref.random_features(rng, N)
    Y = ref.random_features(rng, N)
    out = batch.boxminus(Y, X)
    assert out.shape == (N, 3)
    np.testing.assert_allclose(out, ref.boxminus(Y, X), atol=1e-12)
    np.testing.assert_allclose(batch.boxplus(X, out), Y, atol=1e-14)


def test_strided_and_fortran_inputs_give_the_same_result(rng):
    big = ref.random_features(rng, 2 * N)
    F = big[::2]  # row stride 8 elements
    D = np.asfortranarray(rng.normal(size=(N, 3)))
    assert not F.flags["C_CONTIGUOUS"] and not D.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(batch.boxplus(F, D), batch.boxplus(F.copy(), D.copy()))
    F_T = np.ascontiguousarray(F.T).T  # column-major view
    np.testing.assert_array_equal(batch.boxminus(F_T, F), batch.boxminus(F.copy(), F.copy()))
    ro = F.copy()
    ro.flags.writeable = False
    np.testing.assert_array_equal(batch.boxplus(ro, D), batch.boxplus(F, D))


def test_lists_are_converted():
    F = [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]]
    out = batch.boxplus(F, [[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(out, ref.boxplus(np.array(F), [[0.1, 0, 0], [0, 0, 0]]), atol=1e-16)


def test_empty_batch():
    assert batch.boxplus(np.zeros((0, 4)), np.zeros((0, 3))).shape == (0, 4)
    G, Jf, Jp = batch.transform(np.zeros((0, 4)), np.eye(3), np.zeros(3))
    assert G.shape == (0, 4) and Jf.shape == (0, 3, 3) and Jp.shape == (0, 3, 6)


def test_transform_matches_reference_one_feature_api_and_differences(rng):
    F = ref.random_features(rng, N)
    R = ref.rotation(rng.normal(size=3))
    p = rng.normal(size=3)
    G, J_f, J_pose = batch.transform(F, R, p)
    assert G.shape == (N, 4) and J_f.shape == (N, 3, 3) and J_pose.shape == (N, 3, 6)
    np.testing.assert_allclose(G, ref.transform(F, R, p), atol=1e-14)
    for i in range(0, N, 23):
        g, jf, jp = quatfeat.transform(FQ.from_coeffs(F[i]), R, p)
        np.testing.assert_allclose(G[i], g.coeffs(), atol=1e-15)
        np.testing.assert_allclose(J_f[i], jf, atol=1e-14)
        np.testing.assert_allclose(J_pose[i], jp, atol=1e-14)
    h = 1e-6
    for k, e in enumerate(np.eye(3)):
        E = np.tile(h * e, (N, 1))
        plus = batch.boxminus(batch.transform(batch.boxplus(F, E), R, p)[0], G)
        minus = batch.boxminus(batch.transform(batch.boxplus(F, -E), R, p)[0], G)
        np.testing.assert_allclose(J_f[:, :, k], (plus - minus) / (2 * h), atol=1e-8)
    for k, e in enumerate(np.eye(6)):
        x = h * e  # R_KJ = (I - [theta x]) R^ to first order, p_J_K = p^ + p~
        plus = batch.boxminus(batch.transform(F, ref.rotation(-x[:3]) @ R, p + x[3:])[0], G)
        minus = batch.boxminus(batch.transform(F, ref.rotation(x[:3]) @ R, p - x[3:])[0], G)
        np.testing.assert_allclose(J_pose[:, :, k], (plus - minus) / (2 * h), atol=1e-8)


def test_project_matches_reference_and_differences(rng):
    G = ref.random_features(rng, N)
    G[5] = [1.0, 0.0, 0.0, 0.0]  # on the principal plane
    y, J, valid = batch.project(G)
    assert y.shape == (N, 2) and J.shape == (N, 2, 3) and valid.shape == (N,)
    assert valid.dtype == np.bool_
    y_ref, valid_ref = ref.project(G)
    valid_ref[5] = False
    np.testing.assert_array_equal(valid, valid_ref)
    assert 0 < valid.sum() < N
    finite = np.abs(G[:, 2]) > 1e-12
    np.testing.assert_allclose(y[finite], y_ref[finite], rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(y[5], 0.0)
    np.testing.assert_array_equal(J[5], 0.0)
    h = 1e-7
    far = np.abs(G[:, 2]) > 0.2  # keep the differences away from the principal plane
    for k, e in enumerate(np.eye(3)):
        E = np.tile(h * e, (N, 1))
        num = (batch.project(batch.boxplus(G, E))[0] - batch.project(batch.boxplus(G, -E))[0]) / (2 * h)
        np.testing.assert_allclose(J[far, :, k], num[far], rtol=1e-5, atol=1e-6)
    for i in range(0, N, 19):
        yi, Ji, vi = quatfeat.project(FQ.from_coeffs(G[i]))
        np.testing.assert_allclose(y[i], yi, rtol=1e-15)
        assert valid[i] == vi


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: batch.boxplus(np.zeros((3, 4), np.float32), np.zeros((3, 3))), "dtype float32"),
        (lambda: batch.boxplus(np.zeros((3, 4), np.int64), np.zeros((3, 3))), "dtype int64"),
        (lambda: batch.boxplus(np.zeros((3, 3)), np.zeros((3, 3))), r"F: expected .* shape \(N, 4\), got shape \(3, 3\)"),
        (lambda: batch.boxplus(np.zeros(4), np.zeros(3)), r"got shape \(4,\)"),
        (lambda: batch.boxplus(np.zeros((3, 4)), np.zeros((2, 3))), "F has 3 rows but D has 2"),
        (lambda: batch.boxplus(np.zeros((1, 3, 4)), np.zeros((1, 3))), r"got shape \(1, 3, 4\)"),
        (lambda: batch.boxminus(np.zeros((3, 4)), np.zeros((3, 3))), r"X: expected"),
        (lambda: batch.transform(np.zeros((3, 4)), np.eye(4), np.zeros(3)), r"R_KJ: .*\(3, 3\)"),
        (lambda: batch.transform(np.zeros((3, 4)), np.eye(3), np.zeros(4)), r"p_J_K: .*\(3,\)"),
        (lambda: batch.project(np.zeros((3, 2))), r"G: expected"),
        (lambda: batch.project([["a", "b", "c", "d"]]), "G: cannot be converted"),
        (lambda: batch.project(np.zeros((2, 4), np.complex128)), "dtype complex128"),
    ],
)
def test_bad_shapes_and_dtypes_raise_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("bad", [2.0, 1.0 + 3e-6, np.nan, np.inf])
def test_rows_that_are_not_unit_raise_value_error_naming_the_row(rng, bad):
    # The one-feature policy (from_coeffs, C++ FeatureQuaternion::IsUnitCoeffs) for every row.
    F = ref.random_features(rng, 6)
    good = ref.random_features(rng, 6)
    F[4] = F[4] * bad if np.isfinite(bad) else [0.0, bad, 0.0, 1.0]
    D = rng.normal(size=(6, 3))
    for call, name in [(lambda: batch.boxplus(F, D), "F"), (lambda: batch.boxminus(F, good), "Y"),
                       (lambda: batch.boxminus(good, F), "X"),
                       (lambda: batch.transform(F, np.eye(3), np.zeros(3)), "F"),
                       (lambda: batch.project(F), "G")]:
        with pytest.raises(ValueError, match=rf"{name}\[4\] is not a unit quaternion"):
            call()
    with pytest.raises(ValueError, match="must be unit" if np.isfinite(bad) else "non-finite"):
        FQ.from_coeffs(F[4])


def test_rows_within_the_unit_tolerance_are_accepted(rng):
    F = ref.random_features(rng, 6)
    F[2] *= 1.0 + 5e-7
    F[3] *= 1.0 - 5e-7
    np.testing.assert_allclose(batch.boxplus(F, np.zeros((6, 3))), F, atol=1e-6)
    FQ.from_coeffs(F[2])
    FQ.from_coeffs(F[3])


def test_broadcast_inputs_are_read_in_place():
    f = FQ.from_point([1.0, 2.0, 3.0]).coeffs()
    F = np.broadcast_to(f, (5, 4))  # row stride 0
    D = np.broadcast_to([0.1, -0.2, 0.3], (5, 3))
    np.testing.assert_array_equal(batch.boxplus(F, D), batch.boxplus(F.copy(), D.copy()))


def test_threads_share_batches_and_the_gil_is_released(rng):
    F = ref.random_features(rng, 5000)
    D = rng.normal(size=(5000, 3))
    expected = batch.boxplus(F, D)
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        for out in pool.map(lambda _: batch.boxplus(F, D), range(8)):
            np.testing.assert_array_equal(out, expected)

    # While one thread runs a long batch, this thread keeps running: the longest pause it
    # sees is much shorter than the batch (with the GIL held it would be the whole batch).
    n = 2_000_000
    Fb = np.broadcast_to(F[0], (n, 4))
    Db = np.broadcast_to(D[0], (n, 3))
    duration = []

    def work():
        t0 = time.perf_counter()
        batch.boxplus(Fb, Db)
        duration.append(time.perf_counter() - t0)

    worker = threading.Thread(target=work)
    last = time.perf_counter()
    longest = 0.0
    worker.start()
    while worker.is_alive():
        now = time.perf_counter()
        longest = max(longest, now - last)
        last = now
    worker.join()
    assert duration[0] > 0.02, "the batch is too short to tell"
    assert longest < 0.5 * duration[0], (longest, duration[0])
