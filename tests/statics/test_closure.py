"""is_force_closure: methods, certificates, degenerate sets, batching, validation."""

import numpy as np
import pytest
from scipy.optimize import linprog

from meshgrasp.statics._certify import decide
from meshgrasp.statics.closure import METHODS, balancing_support, closure_margin, is_force_closure
from meshgrasp.statics.closure_exact import is_force_closure_exact
from meshgrasp.statics.wrench import wrench_matrix
from meshgrasp.tolerances import CLOSURE_MARGIN


def _random_grasps(rng, b, n, *, torsion=0.0, num_edges=6, noise=0.4):
    p = rng.normal(size=(b, n, 3))
    p /= np.linalg.norm(p, axis=-1, keepdims=True)
    normals = -p + noise * rng.normal(size=p.shape)
    mu = rng.uniform(0.2, 1.0, size=(b, n))
    return wrench_matrix(p, normals, friction=mu, num_edges=num_edges, torsion=torsion)


def _textbook_lp(W):
    """max t s.t. W x = 0, sum x = 1, x >= t, x >= 0 (scipy.optimize.linprog)."""
    d, K = W.shape
    res = linprog(np.r_[np.zeros(K), -1.0],
                  A_ub=np.hstack([-np.eye(K), np.ones((K, 1))]), b_ub=np.zeros(K),
                  A_eq=np.hstack([np.vstack([W, np.ones(K)]), np.zeros((d + 1, 1))]),
                  b_eq=np.r_[np.zeros(d), 1.0],
                  bounds=[(0, None)] * K + [(None, None)], method="highs")
    return res.status == 0 and -res.fun > CLOSURE_MARGIN and np.linalg.matrix_rank(W) == d


def test_simple_planar_sets_from_fig_3_5():
    # eq. 3.11: columns (1,0), (0,1), (-1,1) do not positively span R^2; (-1,-1) does.
    assert not is_force_closure([[1, 0, -1], [0, 1, 1]])
    assert is_force_closure([[1, 0, -1], [0, 1, -1]])


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_methods_agree_with_textbook_linprog_on_random_grasps(method):
    rng = np.random.default_rng(10)
    W = np.concatenate([_random_grasps(rng, 40, 3), _random_grasps(rng, 40, 4)[..., :18]])
    expected = np.array([_textbook_lp(w) for w in W])
    assert 0.1 < expected.mean() < 0.9  # both verdicts are exercised
    np.testing.assert_array_equal(is_force_closure(W, method=method), expected)


def test_certificates_give_the_solver_verdict():
    rng = np.random.default_rng(11)
    W = np.concatenate([_random_grasps(rng, 60, 2, torsion=0.05), _random_grasps(rng, 60, 4)
                        [..., :12 * 2]])
    np.testing.assert_array_equal(decide(W, certificates=True), decide(W, certificates=False))


@pytest.mark.parametrize("method", METHODS)
def test_batched_equals_one_by_one(method):
    # 60 grasps take the vectorised path, single ones the grasp-by-grasp path.
    rng = np.random.default_rng(12)
    W = _random_grasps(rng, 60, 3)
    W[:5] = 0.0  # degenerate members of a batch
    W[5:10, :, 9:] = W[5:10, :, :9]  # duplicated contacts
    batch = is_force_closure(W, method=method)
    assert batch.dtype == bool and batch.shape == (60,)
    assert 0 < batch.sum() < 50
    assert [is_force_closure(w, method=method) for w in W] == batch.tolist()
    assert isinstance(is_force_closure(W[0]), bool)


@pytest.mark.parametrize("method", METHODS)
def test_degenerate_sets_are_false_silently(method, capfd):
    rng = np.random.default_rng(13)
    p = rng.normal(size=(2, 3))
    hard_pair = wrench_matrix(p, -p, friction=0.8)  # two hard contacts: rank 5
    same = wrench_matrix(np.zeros((4, 3)), -np.eye(3)[[0, 1, 2, 0]], friction=0.5)
    flat = np.zeros((6, 20))
    few = rng.normal(size=(6, 6))  # K = d columns never positively span
    for W in (hard_pair, same, flat, few):
        assert is_force_closure(W, method=method) is False
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_boundary_case_is_not_closure_for_every_method():
    # Origin on a facet: columns (1,0), (-1,0), (0,1) -> null vector (1,1,0) not positive.
    W = np.array([[1.0, -1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 1.0]])
    assert [is_force_closure(W, method=m) for m in METHODS] == [False] * 3
    assert closure_margin(W) == pytest.approx(0.0, abs=1e-9)


def test_closure_margin_sign_matches_verdict():
    rng = np.random.default_rng(14)
    W = _random_grasps(rng, 40, 3)
    t = closure_margin(W)
    verdict = is_force_closure(W)
    far = np.abs(t) > 1e-6
    assert 0 < verdict[far].sum() < far.sum() > 30  # both signs, most grasps off the boundary
    np.testing.assert_array_equal((t > 0)[far], verdict[far])


@pytest.mark.parametrize("bad", [np.full((6, 8), np.nan), np.array([[np.inf, 0, 0, 1]]),
                                 np.zeros(5), np.zeros((2, 2, 2, 2))])
def test_bad_wrench_matrix_raises(bad):
    with pytest.raises(ValueError, match="W"):
        is_force_closure(bad)


def test_unknown_method_raises():
    with pytest.raises(ValueError, match="method"):
        is_force_closure(np.eye(3), method="simplex")


# ------------------------------------------------------------- exact (true-cone) test

def test_exact_two_soft_fingers_squeezing_close_and_hard_ones_do_not():
    p = np.array([[0.0, 0, 0.05], [0.0, 0, -0.05]])
    n = np.array([[0.0, 0, -1], [0.0, 0, 1]])
    assert is_force_closure_exact(p, n, friction=0.5, torsion=0.005)
    assert not is_force_closure_exact(p, n, friction=0.5)  # no torsion about the line
    assert not is_force_closure_exact(p, n, friction=0.0, torsion=0.005)


def test_exact_frictionless_matches_the_lp_verdict():
    # mu = 0: each cone is its normal ray, so the exact and linearized tests coincide.
    rng = np.random.default_rng(15)
    p = rng.normal(size=(40, 8, 3))
    n = -p + rng.normal(size=p.shape)
    exact = is_force_closure_exact(p, n, friction=0.0)
    assert 0 < exact.sum() < 40
    np.testing.assert_array_equal(exact, is_force_closure(wrench_matrix(p, n)))


def test_exact_planar_contacts_use_the_planar_cones():
    p, n = [[-1.0, 0], [1.0, 0]], [[1.0, 0.2], [-1.0, 0.1]]
    assert is_force_closure_exact(p, n, friction=0.5)
    assert not is_force_closure_exact(p, n, friction=0.05)


def test_exact_verdict_does_not_depend_on_center_or_length():
    rng = np.random.default_rng(16)
    p = rng.normal(size=(12, 3, 3))
    n = -p + 0.5 * rng.normal(size=p.shape)
    base = is_force_closure_exact(p, n, friction=0.6)
    moved = is_force_closure_exact(p, n, friction=0.6, center=[0.3, -0.2, 0.1],
                                   characteristic_length=7.0)
    np.testing.assert_array_equal(base, moved)


@pytest.mark.parametrize(("kwargs", "name"), [
    (dict(friction=-0.5), "friction"),
    (dict(friction=[0.5, 0.5, 0.5]), "friction"),
    (dict(friction=0.5, torsion=-1.0), "torsion"),
    (dict(friction=0.5, center=[0.0, np.nan, 0.0]), "center"),
    (dict(friction=0.5, characteristic_length=-1.0), "characteristic_length"),
])
def test_exact_bad_input_raises_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        is_force_closure_exact(np.zeros((2, 3)), np.ones((2, 3)), **kwargs)


def test_balancing_support_is_a_force_closure_subset_of_at_most_d_plus_one_columns():
    rng = np.random.default_rng(3)
    # frictionless contacts all round a ball: some 7-subset is form closure
    normals = rng.normal(size=(40, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    points = -normals * 0.05  # on a sphere, pushing inwards ...
    points += rng.normal(scale=0.01, size=points.shape)  # ... off-centre, so torques vary
    W = wrench_matrix(points, normals, characteristic_length=0.05)
    support = balancing_support(W, rng, max_size=7)
    assert support is not None and len(support) <= 7
    assert is_force_closure(W[:, support])


def test_balancing_support_is_none_when_nothing_balances():
    # every normal has a positive z component: no positive combination cancels the force
    W = wrench_matrix(np.random.default_rng(0).normal(size=(12, 3)),
                      np.tile([0.1, 0.0, 1.0], (12, 1)))
    assert balancing_support(W, np.random.default_rng(0), max_size=7) is None
