"""Projection of per-contact wrench sets: exact rows, against the hull and LP methods."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from meshgrasp.statics import _minkowski
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.linf import _bracket_one, linf_epsilon, linf_epsilon_direct
from meshgrasp.statics.resistance import _lp_one, _task_wrenches, wrench_resistance
from meshgrasp.statics.wrench import wrench_matrix

RADIUS = 0.04


def _contacts(rng, n, *, antipodal=True, spread=0.2):
    p = rng.normal(size=(n, 3))
    p = RADIUS * p / np.linalg.norm(p, axis=1, keepdims=True)
    if antipodal and n == 2:
        p[1] = -p[0] + 0.004 * rng.normal(size=3)
    normals = -p / RADIUS + spread * rng.normal(size=p.shape)
    return p, normals / np.linalg.norm(normals, axis=1, keepdims=True)


def _closure_W(rng, n, torsion, edges, friction=0.5):
    for _ in range(500):
        p, nrm = _contacts(rng, n, antipodal=False, spread=0.3)
        W = wrench_matrix(p, nrm, friction=friction, num_edges=edges, torsion=torsion,
                          characteristic_length=RADIUS)
        if is_force_closure(W):
            return W
    raise AssertionError("no force-closure grasp drawn")


def _rows(W, n):
    g = W.shape[1] // n
    parts = [_minkowski.local_rows(W[:, c * g:(c + 1) * g]) for c in range(n)]
    G, C, d = _minkowski.product_rows(parts)
    return _minkowski.project(G[None], C[None], d[None])


def _check_projection_against_refinement(seed, n, torsion, edges):
    W = _closure_W(np.random.default_rng(seed), n, torsion, edges)
    got = linf_epsilon(W, n)
    assert got.rounds[0] == 0  # the projection answered
    lower, upper, _ = _bracket_one(W, n, 1e-10, 400, 8)
    assert got.value[0] == pytest.approx(lower, rel=1e-8)
    assert got.value[0] == pytest.approx(upper, rel=1e-8)


@pytest.mark.slow  # the reference refines a hull to 1e-10: 15-30 ms a draw
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), case=st.sampled_from([(2, 0.005), (3, 0.0)]),
       edges=st.integers(3, 8))
def test_projection_equals_the_hull_refinement(seed, case, edges):
    _check_projection_against_refinement(seed, *case, edges)


@pytest.mark.parametrize(("n", "torsion", "edges"), [(2, 0.005, 8), (3, 0.0, 6)])
def test_projection_equals_the_hull_refinement_on_one_grasp_of_each_kind(n, torsion, edges):
    # two soft fingers and three point contacts: the two kinds the projection answers
    _check_projection_against_refinement(0, n, torsion, edges)


def test_planar_two_contacts_equal_the_direct_minkowski_hull():
    # chapter 3's planar two-contact grasp: two frictional fingers squeezing a disc
    rng = np.random.default_rng(4)
    for _ in range(5):
        ang = rng.uniform(0, 2 * np.pi)
        p = np.array([[np.cos(ang), np.sin(ang)], [-np.cos(ang), -np.sin(ang)]])
        p = p + 0.1 * rng.normal(size=p.shape)
        W = wrench_matrix(p, -p, friction=0.6, characteristic_length=1.0)
        ref = linf_epsilon_direct(W, 2)[0]
        assert ref > 0
        assert linf_epsilon(W, 2).value[0] == pytest.approx(ref, rel=1e-9)


def test_every_row_holds_at_points_of_the_set_and_one_is_tight():
    rng = np.random.default_rng(11)
    W = _closure_W(rng, 2, 0.005, 6)
    A, b, live, full = _rows(W, 2)
    assert full[0]
    a, r = A[0][0][live[0][0]], b[0][0][live[0][0]]
    g = W.shape[1] // 2
    # random points of S: per contact, weights >= 0 summing to at most 1
    lam = rng.dirichlet(np.ones(g + 1), size=(2000, 2))[..., :g].reshape(2000, 2 * g)
    pts = lam @ W.T
    assert np.all(pts @ a.T <= r + 1e-12)
    # each vertex of S (one generator or 0 per contact) meets the rows, and some rows
    # are tight there
    verts = (np.vstack([np.zeros(6), W[:, :g].T])[:, None, :]
             + np.vstack([np.zeros(6), W[:, g:].T])[None, :, :]).reshape(-1, 6)
    slack = r[None, :] - verts @ a.T
    assert slack.min() > -1e-12
    assert np.isclose(slack.min(axis=0), 0.0, atol=1e-12).any()


def _in_set(W, contacts, w):
    """LP feasibility of w in S (scipy's HiGHS), the reference for ray exits."""
    d, K = W.shape
    g = K // contacts
    sums = np.kron(np.eye(contacts), np.ones((1, g)))
    res = linprog(np.zeros(K), A_ub=sums, b_ub=np.ones(contacts), A_eq=W, b_eq=w,
                  bounds=[(0, None)] * K, method="highs")
    return res.status == 0


def test_ray_exits_lie_on_the_boundary():
    rng = np.random.default_rng(5)
    W = _closure_W(rng, 2, 0.005, 8)
    A, b, live, _ = _rows(W, 2)
    V = rng.normal(size=(6, 6))
    t = np.array([_minkowski.first_exit(A, b, live, v[None])[0] for v in V])
    assert np.all(np.isfinite(t)) and np.all(t > 0)
    for tk, v in zip(t, V, strict=True):
        assert _in_set(W, 2, (1 - 1e-6) * tk * v)
        assert not _in_set(W, 2, (1 + 1e-6) * tk * v)
    assert _minkowski.first_exit(A, b, live, V)[0] == pytest.approx(t.min(), rel=1e-12)


def _check_resistance_against_the_lp(seed, torsion, friction, edges):
    rng = np.random.default_rng(seed)
    p, nrm = _contacts(rng, 2)
    mu = {"zero": np.zeros(2), "mixed": np.array([0.0, 0.7]),
          "random": rng.uniform(0.1, 1.0, 2)}[friction]
    dirs = rng.normal(size=(int(rng.integers(1, 27)), 3))
    got = wrench_resistance(p, nrm, friction=mu, max_force=20.0, mass=0.3, torsion=torsion,
                            directions=dirs, num_edges=edges)
    W = wrench_matrix(p, nrm, friction=mu, num_edges=edges, torsion=torsion,
                      characteristic_length=1.0)
    ref = _lp_one(W, 2, _task_wrenches(dirs, None, 0.3, 9.81), 20.0)
    assert got == pytest.approx(ref, rel=1e-7, abs=1e-9)
    return got


@pytest.mark.slow  # 30 draws, a HiGHS LP each
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), torsion=st.sampled_from([0.0, 0.003]),
       friction=st.sampled_from(["zero", "mixed", "random"]), edges=st.integers(3, 10))
def test_resistance_by_projection_equals_the_highs_lp(seed, torsion, friction, edges):
    _check_resistance_against_the_lp(seed, torsion, friction, edges)


def test_resistance_by_projection_equals_the_highs_lp_on_fixed_grasps():
    # soft fingers with friction resisting 10 directions; frictionless ones resist none
    assert _check_resistance_against_the_lp(1, 0.003, "random", 5) > 0
    assert _check_resistance_against_the_lp(0, 0.0, "zero", 8) == 0.0


def test_coincident_contacts_fall_back_to_the_lp():
    # both fingers at one point: the grasp map loses rank and the projection steps aside
    p = np.array([[0.0, 0.0, 0.02], [0.0, 0.0, 0.02]])
    nrm = np.array([[0.0, 0.0, -1.0], [0.0, 0.6, -0.8]])
    C, d = _minkowski.pyramid_rows(np.full((1, 2), 0.5), 8, 0.0)
    C, d = _minkowski.block_rows(C, d)
    G = _minkowski.contact_maps(p[None], nrm[None], np.zeros((1, 3)))
    assert not _minkowski.project(G, C, d)[3][0]
    W = wrench_matrix(p, nrm, friction=0.5, num_edges=8, characteristic_length=1.0)
    tasks = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    got = wrench_resistance(p, nrm, friction=0.5, max_force=5.0, wrenches=tasks)
    assert got == pytest.approx(_lp_one(W, 2, tasks, 5.0), abs=1e-9)


def test_pyramid_rows_hold_exactly_the_soft_finger_generators():
    mu, gamma, m = 0.4, 0.01, 6
    C, d = _minkowski.pyramid_rows(np.array(mu), m, gamma, cap=2.0)
    phi = 2 * np.pi * np.arange(m) / m
    gens = np.array([(2.0, 2 * mu * np.cos(f), 2 * mu * np.sin(f), s * 2 * gamma)
                     for f in phi for s in (1, -1)])
    slack = d[None, :] - gens @ C.T
    assert slack.min() > -1e-12
    # every generator is a vertex: tight on at least 4 independent rows
    for row in np.isclose(slack, 0.0, atol=1e-12):
        assert np.linalg.matrix_rank(C[row]) == 4
    # a point just outside the true tangential bound breaks a side row
    out = np.array([1.0, mu * 1.0001, 0.0, 0.0])
    assert (C @ out - d).max() > 0


def test_more_internal_forces_than_handled_are_refused():
    G = np.zeros((1, 6, 10))
    with pytest.raises(ValueError, match="4 internal forces"):
        _minkowski.project(G, np.zeros((1, 8, 10)), np.zeros((1, 8)))


@pytest.mark.parametrize(("dim", "torsion", "friction"),
                         [(3, 0.0, 0.5), (3, 0.0, 0.0), (6, 0.0, 0.5), (6, 0.004, 0.5),
                          (6, 0.004, 0.0), (6, 0.0, 0.0), (6, 0.004, (0.0, 0.6))])
def test_wrench_matrices_are_recognised_exactly_and_others_are_not(dim, torsion, friction):
    rng = np.random.default_rng(dim)
    p, nrm = _contacts(rng, 2)
    if dim == 3:
        p, nrm = p[:, :2], nrm[:, :2]
    W = wrench_matrix(p, nrm, friction=np.broadcast_to(friction, (2,)), num_edges=5,
                      torsion=torsion, characteristic_length=RADIUS)
    G, C, d, fits = _minkowski.fit_standard(W[None], 2)
    assert fits[0]
    # the recognised sets map onto the generators: every column is G y for a vertex y
    g = W.shape[1] // 2
    A, b, live, full = _minkowski.project(G, C, d)
    if full[0]:
        a, r = A[0][live[0]], b[0][live[0]]
        assert np.all(W.T @ a.T <= r + 1e-12)
    shuffled = W[:, np.r_[rng.permutation(g), g + rng.permutation(g)]]
    if g >= 3 and not np.allclose(shuffled, W):
        out = _minkowski.fit_standard(shuffled[None], 2)
        assert out is None or not out[3][0]


def test_columns_in_another_order_take_the_hull_rows_and_agree():
    rng = np.random.default_rng(8)
    W = _closure_W(rng, 2, 0.005, 4)  # 8 columns a contact: a direct hull of 81 sums
    g = W.shape[1] // 2
    shuffled = W[:, np.r_[rng.permutation(g), g + rng.permutation(g)]]
    fitted = _minkowski.fit_standard(shuffled[None], 2)
    assert fitted is None or not fitted[3][0]
    got = linf_epsilon(shuffled, 2)
    assert got.rounds[0] == 0
    assert got.value[0] == pytest.approx(linf_epsilon_direct(W, 2)[0], rel=1e-9)
