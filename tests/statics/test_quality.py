"""epsilon_quality and volume_quality: analytic values, closure first, degenerate sets."""

import itertools
import logging

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from meshgrasp.statics import hull as _hull
from meshgrasp.statics import quality
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.quality import epsilon_quality, hull_distance, volume_quality
from meshgrasp.statics.wrench import wrench_matrix


def _cross_polytope(d):
    return np.hstack([np.eye(d), -np.eye(d)])


@pytest.mark.parametrize("d", [2, 3, 6])
def test_epsilon_of_cross_polytope_is_one_over_sqrt_d(d):
    assert epsilon_quality(_cross_polytope(d)) == pytest.approx(1 / np.sqrt(d), rel=1e-12)


def test_epsilon_of_cube_vertices_is_one():
    W = np.array(list(itertools.product([-1.0, 1.0], repeat=3))).T
    assert epsilon_quality(W) == pytest.approx(1.0, rel=1e-12)
    assert volume_quality(W) == pytest.approx(8.0, rel=1e-12)


def test_signed_epsilon_is_minus_the_distance_to_the_hull():
    for shift in (1.5, 3.0):
        W = _cross_polytope(4) + shift * np.eye(4)[:, :1]
        assert epsilon_quality(W) == 0.0
        assert epsilon_quality(W, signed=True) == pytest.approx(-(shift - 1), abs=1e-7)


def test_signed_epsilon_is_zero_on_the_boundary():
    W = np.array([[1.0, -1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 1.0]])  # origin on a facet
    assert epsilon_quality(W) == 0.0
    assert epsilon_quality(W, signed=True) == 0.0
    flat = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0], [0, 0, 0, 0]])
    assert epsilon_quality(flat, signed=True) == 0.0  # origin inside a flat hull


def test_epsilon_is_the_smallest_support_value_over_all_directions():
    # Independent of qhull's offsets: the inscribed radius is min over unit u of
    # max_j u . w_j, attained at a facet normal; random directions bound it from above.
    rng = np.random.default_rng(40)
    W = np.zeros((6, 0))
    while not is_force_closure(W):
        p = rng.normal(size=(4, 3))
        W = wrench_matrix(p, -p + 0.2 * rng.normal(size=p.shape), friction=0.6, num_edges=6)
    eps = epsilon_quality(W)
    u = rng.normal(size=(20000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    support = (u @ W).max(axis=1)
    assert eps > 0 and support.min() >= eps - 1e-12
    hull = ConvexHull(W.T)
    normals = hull.equations[:, :-1]
    assert ((normals @ W).max(axis=1)).min() == pytest.approx(eps, rel=1e-9)


def test_hull_equations_are_in_input_coordinates():
    rng = np.random.default_rng(41)
    p = 0.05 * rng.normal(size=(2, 3))
    W = wrench_matrix(p, -p + 0.01 * rng.normal(size=p.shape), friction=0.5, torsion=0.005,
                      characteristic_length=0.05)
    hull = ConvexHull(W.T)  # the options epsilon_quality uses (scipy's defaults)
    eq = hull.equations
    residual = np.einsum("fd,fvd->fv", eq[:, :-1], W.T[hull.simplices]) + eq[:, -1:]
    assert np.abs(residual).max() < 1e-12


def test_non_closure_grasps_never_build_a_hull(monkeypatch):
    calls = []
    real = quality.facets

    def counting(points):
        calls.append(points.shape)
        return real(points)

    monkeypatch.setattr(quality, "facets", counting)
    rng = np.random.default_rng(42)
    p = rng.normal(size=(40, 3, 3))
    W = wrench_matrix(p, -p + 0.5 * rng.normal(size=p.shape), friction=0.5, num_edges=4)
    closure = is_force_closure(W)
    eps = epsilon_quality(W)
    assert 0 < closure.sum() < 40
    assert len(calls) == closure.sum()
    np.testing.assert_array_equal(eps > 0, closure)


def test_degenerate_sets_score_zero_silently(capfd):
    rng = np.random.default_rng(43)
    p = rng.normal(size=(6, 3))
    p[:, 2] = 0.0  # all contacts in one plane, normals along z: rank < 6
    normals = np.tile([0.0, 0.0, 1.0], (6, 1))
    for W in (wrench_matrix(p, normals), wrench_matrix(p, normals, friction=0.5),
              np.zeros((6, 12)), np.ones((3, 2))):
        assert epsilon_quality(W) == 0.0
        assert volume_quality(W) == 0.0
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_no_facets_at_all_on_a_closure_grasp_is_nan_and_logged(monkeypatch, caplog):
    # every method of _hull.facets failing (qhull refusing alone is answered: see
    # tests/statics/test_hull.py) is NaN with a warning, never a silent 0
    monkeypatch.setattr(quality, "facets", lambda points: None)
    with caplog.at_level(logging.WARNING, logger="meshgrasp.statics.quality"):
        assert np.isnan(epsilon_quality(_cross_polytope(3)))
    assert "qhull" in caplog.text


def test_batched_equals_one_by_one():
    rng = np.random.default_rng(44)
    p = rng.normal(size=(12, 4, 3))
    W = wrench_matrix(p, -p + 0.4 * rng.normal(size=p.shape), friction=0.7, num_edges=4)
    for signed in (False, True):
        batch = epsilon_quality(W, signed=signed)
        assert batch.shape == (12,)
        assert 0 < np.count_nonzero(batch > 0) < 12  # closure and non-closure members
        np.testing.assert_allclose(batch, [epsilon_quality(w, signed=signed) for w in W])
    np.testing.assert_allclose(volume_quality(W), [volume_quality(w) for w in W])
    assert isinstance(epsilon_quality(W[0]), float)


def test_hull_distance_of_a_simplex_off_the_origin():
    W = np.array([[2.0, 3.0, 2.0], [1.0, 1.0, 4.0]])
    # nearest point of the triangle (2,1), (3,1), (2,4) to the origin is the vertex (2,1)
    assert hull_distance(W) == pytest.approx(np.sqrt(5.0), abs=1e-7)


@pytest.mark.parametrize("func", [epsilon_quality, volume_quality])
def test_bad_wrench_matrix_raises(func):
    with pytest.raises(ValueError, match="W"):
        func(np.full((6, 8), np.nan))
    with pytest.raises(ValueError, match="W"):
        func(np.zeros(4))


def test_qhull_failures_are_caught_silently(capfd):
    flat = np.zeros((12, 6))
    flat[:, :3] = np.random.default_rng(45).normal(size=(12, 3))
    assert _hull.qhull(flat) is None  # QH6154-style flat input: no exception
    assert _hull.facets(flat) is None
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_volume_is_nan_not_zero_when_qhull_refuses_a_full_rank_set(monkeypatch, caplog):
    from meshgrasp.statics import quality

    W = np.random.default_rng(0).normal(size=(6, 20))
    assert quality.volume_quality(W) > 0
    monkeypatch.setattr(quality, "qhull", lambda points, joggle=False: None)
    with caplog.at_level("WARNING", logger="meshgrasp.statics.quality"):
        assert np.isnan(quality.volume_quality(W))
    assert "volume is NaN" in caplog.text


# ------------------------------------------------------------- hull_distance (issue 8)

def _three_method_distance(W):
    """hull_distance before issue 8, kept as the reference its replacement was checked
    against: the closure LP for 0, a Clarabel QP polished on its support, and NNLS on
    the lifted columns, the best of the three."""
    import clarabel
    from scipy import sparse
    from scipy.optimize import linprog, nnls

    d, K = W.shape
    res = linprog(np.r_[np.zeros(K), -1.0], A_ub=np.hstack([-np.eye(K), np.ones((K, 1))]),
                  b_ub=np.zeros(K), A_eq=np.hstack([np.vstack([W, np.ones(K)]),
                                                    np.zeros((d + 1, 1))]),
                  b_eq=np.r_[np.zeros(d), 1.0], bounds=[(None, None)] * (K + 1),
                  method="highs")
    if res.status == 0 and -res.fun >= -1e-9:
        return 0.0
    P = sparse.csc_matrix(np.triu(2.0 * W.T @ W))
    A = sparse.csc_matrix(np.vstack([np.ones((1, K)), -np.eye(K)]))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    x = np.asarray(clarabel.DefaultSolver(P, np.zeros(K), A, np.r_[1.0, np.zeros(K)],
                                          [clarabel.ZeroConeT(1),
                                           clarabel.NonnegativeConeT(K)],
                                          settings).solve().x)
    x = np.clip(np.nan_to_num(x), 0.0, None)
    x = x / x.sum() if x.sum() > 0 else np.full(K, 1.0 / K)
    best = float(np.linalg.norm(W @ x))
    support = np.flatnonzero(x > 1e-6 * x.max())
    Ws = W[:, support]
    kkt = np.zeros((support.size + 1, support.size + 1))
    kkt[:-1, :-1] = 2.0 * Ws.T @ Ws
    kkt[:-1, -1] = kkt[-1, :-1] = 1.0
    z = np.linalg.lstsq(kkt, np.r_[np.zeros(support.size), 1.0], rcond=None)[0][:-1]
    if np.all(z >= 0) and abs(z.sum() - 1.0) < 1e-9:
        best = min(best, float(np.linalg.norm(Ws @ z)))
    y = nnls(np.vstack([W, np.ones((1, K))]), np.r_[np.zeros(d), 1.0])[0]
    return min(best, float(np.linalg.norm(W @ (y / y.sum()))))


def _non_closure_sets(rng, count):
    out = []
    while len(out) < count:
        k = int(rng.integers(2, 6))
        p = rng.normal(size=(k, 3))
        W = wrench_matrix(p, -p + rng.uniform(0.3, 1.5) * rng.normal(size=p.shape),
                          friction=rng.uniform(0.1, 1.0), num_edges=int(rng.choice([4, 8])))
        if not is_force_closure(W):
            out.append(W)
    return out


def test_hull_distance_equals_the_three_method_distance_it_replaced():
    rng = np.random.default_rng(49)
    for W in _non_closure_sets(rng, 15):
        old, new = _three_method_distance(W), hull_distance(W)
        assert new == pytest.approx(old, rel=1e-12, abs=1e-12)


def test_hull_distance_point_is_optimal_by_its_own_supporting_hyperplane():
    # h is the nearest point of conv(W) iff h . w_j >= |h|^2 for every column j.
    from scipy.optimize import nnls

    rng = np.random.default_rng(50)
    for W in _non_closure_sets(rng, 25):
        dist = hull_distance(W)
        x = nnls(np.vstack([W, np.ones((1, W.shape[1]))]), np.r_[np.zeros(6), 1.0])[0]
        h = W @ (x / x.sum())
        assert np.linalg.norm(h) == pytest.approx(dist, rel=1e-12)
        if dist > 1e-9:
            assert (h @ W).min() >= dist**2 * (1 - 1e-9)
