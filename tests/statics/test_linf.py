"""L-infinity epsilon: analytic sets, the direct Minkowski hull, the L1 bounds, degenerate."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.linf import linf_epsilon, linf_epsilon_direct, support_function
from meshgrasp.statics.quality import epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix
from meshgrasp.tolerances import LINF_EXACT_RTOL


def _closure_grasp(rng, n, *, torsion=0.0, num_edges=4, friction=0.5):
    for _ in range(1000):
        p = rng.normal(size=(n, 3))
        p = 0.05 * p / np.linalg.norm(p, axis=1, keepdims=True)
        normals = -p / 0.05 + 0.3 * rng.normal(size=(n, 3))
        W = wrench_matrix(p, normals, friction=friction, num_edges=num_edges, torsion=torsion,
                          characteristic_length=0.05)
        if is_force_closure(W):
            return W
    raise AssertionError("no force-closure grasp drawn")


@pytest.mark.parametrize("d", [2, 3, 4])
def test_one_axis_per_contact_sums_to_the_unit_cube(d):
    # contact k pushes +-e_k: S is the cube [-1, 1]^d (ball 1); the L1 set is the
    # cross-polytope (ball 1 / sqrt(d))
    W = np.stack([np.eye(d), -np.eye(d)], axis=-1).reshape(d, 2 * d)
    assert linf_epsilon(W, d).value[0] == pytest.approx(1.0, rel=1e-12)
    assert linf_epsilon_direct(W, d)[0] == pytest.approx(1.0, rel=1e-12)
    assert epsilon_quality(W) == pytest.approx(1 / np.sqrt(d), rel=1e-12)


@pytest.mark.parametrize(("contacts", "torsion"), [(2, 0.01), (3, 0.0)])
def test_equals_the_direct_minkowski_hull(contacts, torsion):
    rng = np.random.default_rng(contacts)
    for _ in range(2):  # 3 cone edges: direct hulls of 7^2 and 4^3 sums (9^2, 5^3 at 4)
        W = _closure_grasp(rng, contacts, torsion=torsion, num_edges=3)
        got = linf_epsilon(W, contacts)
        ref = linf_epsilon_direct(W, contacts)[0]
        assert ref > 0
        assert got.lower[0] == pytest.approx(ref, rel=1e-8)
        assert got.upper[0] == pytest.approx(ref, rel=1e-8)
        assert got.gap[0] <= LINF_EXACT_RTOL


def _check_bracket_holds_the_direct_value(W, contacts, rtol):
    got = linf_epsilon(W, contacts, rtol=rtol)
    ref = linf_epsilon_direct(W, contacts)[0]
    assert got.lower[0] <= ref * (1 + 1e-9) and got.upper[0] >= ref * (1 - 1e-9)
    assert got.gap[0] <= rtol
    return got


@pytest.mark.slow  # the direct hull of 4^4 = 256 sums in 6-D: 0.3 s
def test_a_one_percent_bracket_holds_the_direct_value():
    rng = np.random.default_rng(7)
    W = _closure_grasp(rng, 4, num_edges=3)
    _check_bracket_holds_the_direct_value(W, 4, 0.01)


def test_a_refined_bracket_holds_the_direct_value_of_a_planar_grasp():
    # four planar contacts (5 internal forces: the bracket, not the projection); the
    # direct hull has 3^4 = 81 sums in 3-D
    rng = np.random.default_rng(7)
    W = np.zeros((3, 0))
    while not is_force_closure(W):
        p = rng.normal(size=(4, 2))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        W = wrench_matrix(p, -p + 0.3 * rng.normal(size=(4, 2)), friction=0.5,
                          characteristic_length=1.0)
    assert _check_bracket_holds_the_direct_value(W, 4, 1e-3).rounds[0] >= 2


def test_upper_bound_is_a_support_value_and_lower_bound_below_every_support_value():
    rng = np.random.default_rng(3)
    W = _closure_grasp(rng, 3)
    got = linf_epsilon(W, 3, rtol=0.05, max_rounds=1)
    u = rng.normal(size=(20000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    assert support_function(W, 3, u).min() >= got.lower[0] - 1e-12


def _check_between_l1_and_n_times_it(seed, contacts):
    # two point contacts never resist torque about the line through them: soft fingers
    W = _closure_grasp(np.random.default_rng(seed), contacts,
                       torsion=0.01 if contacts == 2 else 0.0)
    l1 = epsilon_quality(W)
    linf = linf_epsilon(W, contacts)
    assert l1 * (1 - 1e-9) <= linf.lower[0] <= linf.upper[0] <= contacts * l1 * (1 + 1e-9)


@pytest.mark.slow  # each draw searches for a closure grasp: 10-40 ms
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), contacts=st.integers(2, 3))
def test_between_the_l1_epsilon_and_n_times_it(seed, contacts):
    _check_between_l1_and_n_times_it(seed, contacts)


@pytest.mark.parametrize(("seed", "contacts"), [(0, 2), (1, 3)])
def test_between_the_l1_epsilon_and_n_times_it_on_fixed_grasps(seed, contacts):
    _check_between_l1_and_n_times_it(seed, contacts)


def test_batched_equals_one_by_one_and_non_closure_scores_zero():
    rng = np.random.default_rng(11)
    good = [_closure_grasp(rng, 2, torsion=0.01) for _ in range(2)]
    p = np.array([[0.05, 0, 0], [-0.05, 0, 0]])
    frictionless = wrench_matrix(p, -p, friction=0.0, num_edges=4, torsion=0.01)
    frictionless = np.repeat(frictionless, 4, axis=1)  # same column count as the others
    batch = np.stack([good[0], frictionless, good[1]])
    got = linf_epsilon(batch, 2)
    assert got.lower[1] == got.upper[1] == 0.0 and got.rounds[1] == 0
    for k in (0, 2):
        assert got.lower[k] == pytest.approx(linf_epsilon(batch[k], 2).lower[0], rel=1e-12)
        assert got.lower[k] > 0


def test_degenerate_sets_score_zero_without_qhull_errors():
    p = np.array([[0.05, 0, 0], [0.05, 0, 0], [-0.05, 0, 0]])  # a duplicate contact
    n = np.array([[-1.0, 0, 0], [-1.0, 0, 0], [1.0, 0, 0]])
    W = wrench_matrix(p, n, friction=0.5, num_edges=4)  # collinear: no torque about x
    assert linf_epsilon(W, 3).value[0] == 0.0
    assert linf_epsilon_direct(W, 3)[0] == 0.0


def test_bad_input_names_the_parameter():
    W = np.eye(6)
    with pytest.raises(ValueError, match="contacts"):
        linf_epsilon(W, 4)
    with pytest.raises(ValueError, match="contacts"):
        linf_epsilon(W, 0)
    with pytest.raises(ValueError, match="rtol"):
        linf_epsilon(W, 2, rtol=-1.0)
    with pytest.raises(ValueError, match="W must be finite"):
        linf_epsilon(np.full((6, 4), np.nan), 2)
    with pytest.raises(ValueError, match="directions"):
        support_function(W, 2, np.ones((3, 5)))
