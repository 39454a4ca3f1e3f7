"""Hypothesis properties of the statics core (wrench matrices, closure, epsilon).

The properties whose draws add up (an exact SOCP or several hulls a draw) are ``slow``;
the quick run checks each of them on fixed draws chosen so that every assertion is
reached (closure grasps where the check is conditional on closure, verdicts that change
where the check is about a change).
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from meshgrasp.statics._certify import decide
from meshgrasp.statics.closure import METHODS, closure_margin, is_force_closure
from meshgrasp.statics.closure_exact import exact_cone_margin, is_force_closure_exact
from meshgrasp.statics.quality import epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

seeds = st.integers(min_value=0, max_value=2**32 - 1)
frictions = st.floats(min_value=0.1, max_value=1.2)


def _contacts(seed, n, dim=3, noise=0.4):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, dim))
    p /= np.linalg.norm(p, axis=-1, keepdims=True)
    return p, -p + noise * rng.normal(size=p.shape)


def _rotation(seed, dim):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(dim, dim)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _check_linearized_implies_exact(seed, n, mu, m, soft):
    p, normals = _contacts(seed, n)
    gamma = 0.05 if soft else 0.0
    W = wrench_matrix(p, normals, friction=mu, num_edges=m, torsion=gamma)
    closure = is_force_closure(W)
    if closure:
        # Inscribed pyramids: a strictly positive combination of edges is strictly inside
        # the true cones, so the exact test can never answer no, and s* >= m t* (m
        # columns per contact: every f_i - m t* n_i lies in its pyramid).
        s = exact_cone_margin(p, normals, friction=mu, torsion=gamma)
        assert s >= W.shape[1] // n * closure_margin(W) * (1 - 1e-6)
        assert is_force_closure_exact(p, normals, friction=mu, torsion=gamma)
    return closure


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(2, 4), mu=frictions, m=st.sampled_from([3, 4, 8]),
       soft=st.booleans())
def test_linearized_closure_implies_exact_closure(seed, n, mu, m, soft):
    _check_linearized_implies_exact(seed, n, mu, m, soft)


@pytest.mark.parametrize(("seed", "n", "mu", "m", "soft"),
                         [(2, 2, 0.8, 8, True), (0, 4, 0.5, 3, False)])
def test_linearized_closure_implies_exact_closure_with_its_margin_bound(seed, n, mu, m,
                                                                        soft):
    # two soft fingers and four point contacts that are closure, so both checks run
    assert _check_linearized_implies_exact(seed, n, mu, m, soft)


def _check_epsilon_never_decreases_with_friction(seed, n, mu, factor):
    p, normals = _contacts(seed, n)
    low = epsilon_quality(wrench_matrix(p, normals, friction=mu, num_edges=4))
    high = epsilon_quality(wrench_matrix(p, normals, friction=mu * factor, num_edges=4))
    assert high >= low - 1e-12
    return low


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(3, 4), mu=frictions, factor=st.floats(1.0, 2.0))
def test_epsilon_never_decreases_with_friction(seed, n, mu, factor):
    _check_epsilon_never_decreases_with_friction(seed, n, mu, factor)


def _check_epsilon_never_decreases_when_num_edges_doubles(seed, n, mu, m):
    p, normals = _contacts(seed, n)
    coarse = epsilon_quality(wrench_matrix(p, normals, friction=mu, num_edges=m))
    fine = epsilon_quality(wrench_matrix(p, normals, friction=mu, num_edges=2 * m))
    assert fine >= coarse - 1e-12
    return coarse


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(3, 4), mu=frictions, m=st.sampled_from([3, 4, 6]))
def test_epsilon_never_decreases_when_num_edges_doubles(seed, n, mu, m):
    _check_epsilon_never_decreases_when_num_edges_doubles(seed, n, mu, m)


@pytest.mark.parametrize(("seed", "n"), [(49, 3), (8, 4)])
def test_epsilon_never_decreases_with_friction_or_cone_edges_on_closure_grasps(seed, n):
    # closure at friction 0.4 (3 and 4 edges): epsilon is positive, so "never decreases"
    # compares values, not zeros
    assert _check_epsilon_never_decreases_with_friction(seed, n, 0.4, 1.5) > 0
    assert _check_epsilon_never_decreases_when_num_edges_doubles(seed, n, 0.4, 3) > 0


def _check_epsilon_converges(seed, mu):
    p, normals = _contacts(seed, 3, noise=0.2)
    eps = [epsilon_quality(wrench_matrix(p, normals, friction=mu, num_edges=m))
           for m in (4, 8, 16)]
    assert eps[0] <= eps[1] + 1e-12 <= eps[2] + 2e-12
    shrunk = epsilon_quality(wrench_matrix(p, normals, friction=mu * np.cos(np.pi / 8),
                                           num_edges=16))
    assert shrunk <= eps[1] + 1e-12
    assert eps[2] - eps[1] <= eps[2] - shrunk + 1e-12
    return eps[0]


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(seed=seeds, mu=frictions)
def test_epsilon_converges_as_num_edges_grows(seed, mu):
    # The m-edge pyramid contains the true cone of friction mu cos(pi / m), which contains
    # the 2m-edge pyramid of that friction: eps_2m(mu cos(pi/m)) <= eps_m(mu) <= eps_2m(mu).
    # The gap therefore closes as cos(pi / m) -> 1.
    _check_epsilon_converges(seed, mu)


def test_epsilon_converges_as_num_edges_grows_on_a_closure_grasp():
    assert _check_epsilon_converges(2, 0.5) > 0


def _check_planar_rigid_motion(seed, n, mu, offset):
    p, normals = _contacts(seed, n, dim=2)
    c = np.array([0.1, -0.2])
    R = _rotation(seed + 1, 2)
    shift = np.array([offset, 2.0 * offset])
    before = wrench_matrix(p, normals, friction=mu, center=c)
    after = wrench_matrix(p @ R.T + shift, normals @ R.T, friction=mu, center=R @ c + shift)
    assert is_force_closure(before) == is_force_closure(after)
    np.testing.assert_allclose(epsilon_quality(after), epsilon_quality(before), atol=1e-10)
    return is_force_closure(before)


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(2, 4), mu=frictions, offset=st.floats(-3, 3))
def test_planar_epsilon_and_verdict_invariant_under_rigid_motion(seed, n, mu, offset):
    _check_planar_rigid_motion(seed, n, mu, offset)


def _check_frictionless_rigid_motion(seed, n, offset):
    p, normals = _contacts(seed, n, noise=1.0)
    c = np.array([0.1, -0.2, 0.3])
    R = _rotation(seed + 1, 3)
    shift = offset * np.array([1.0, -0.5, 2.0])
    before = wrench_matrix(p, normals, center=c)
    after = wrench_matrix(p @ R.T + shift, normals @ R.T, center=R @ c + shift)
    assert is_force_closure(before) == is_force_closure(after)
    np.testing.assert_allclose(epsilon_quality(after), epsilon_quality(before), atol=1e-10)
    return is_force_closure(before)


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(7, 10), offset=st.floats(-3, 3))
def test_frictionless_epsilon_and_verdict_invariant_under_rigid_motion(seed, n, offset):
    _check_frictionless_rigid_motion(seed, n, offset)


def test_epsilon_and_verdict_invariant_under_rigid_motion_of_closure_grasps():
    # three planar frictional contacts and nine frictionless ones, both closure, so the
    # epsilons compared are not zeros
    assert _check_planar_rigid_motion(0, 3, 0.5, 1.5)
    assert _check_frictionless_rigid_motion(11, 9, -2.0)


def _check_positive_exactly_when_closure(seed, n, mu, m, soft):
    p, normals = _contacts(seed, n)
    W = wrench_matrix(p, normals, friction=mu, num_edges=m, torsion=0.05 if soft else 0.0)
    if not abs(closure_margin(W)) > 1e-7:
        return None  # on the boundary, where solvers may differ: not checked
    verdicts = [is_force_closure(W, method=method) for method in METHODS]
    assert verdicts == [verdicts[0]] * len(METHODS)
    assert (epsilon_quality(W) > 0) == verdicts[0]
    signed = epsilon_quality(W, signed=True)
    # Not closure: minus the distance to the hull, 0 when the origin is on a (possibly
    # flat) hull, e.g. two hard contacts squeezing.
    assert (signed > 0) == verdicts[0] and (verdicts[0] or signed <= 0)
    return verdicts[0]


@pytest.mark.slow
@SETTINGS
@given(seed=seeds, n=st.integers(2, 5), mu=frictions, m=st.sampled_from([3, 4, 6]),
       soft=st.booleans())
def test_epsilon_positive_exactly_when_closure_and_all_methods_agree(seed, n, mu, m, soft):
    assume(_check_positive_exactly_when_closure(seed, n, mu, m, soft) is not None)


@pytest.mark.parametrize(("n", "mu", "m", "soft"), [(3, 0.6, 4, False), (2, 0.7, 6, True)])
def test_epsilon_positive_exactly_when_closure_on_a_closure_and_a_non_closure_grasp(n, mu, m,
                                                                                   soft):
    # seed 2 is closure, seed 0 is not, both off the boundary (the property's assume)
    assert [_check_positive_exactly_when_closure(seed, n, mu, m, soft)
            for seed in (2, 0)] == [True, False]


@pytest.mark.slow  # batching is checked on fixed batches in test_closure, test_quality and
# test_batching, and the exact test's in test_reference
@settings(max_examples=10, deadline=None)
@given(seed=seeds, b=st.integers(1, 12), n=st.integers(2, 4), mu=frictions)
def test_batched_equals_one_by_one(seed, b, n, mu):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(b, n, 3))
    normals = -p + 0.4 * rng.normal(size=p.shape)
    W = wrench_matrix(p, normals, friction=mu, num_edges=4)
    assert [is_force_closure(w) for w in W] == list(decide(W))
    np.testing.assert_allclose(epsilon_quality(W), [epsilon_quality(w) for w in W])
    one = [is_force_closure_exact(p[k], normals[k], friction=mu) for k in range(b)]
    assert one == list(is_force_closure_exact(p, normals, friction=mu))


# ------------------------------------------- closure is monotone in friction (issue 24)

def _monotone(verdicts):
    """True when no False follows a True (closure at mu implies closure above it)."""
    v = np.asarray(verdicts, dtype=bool)
    return not v.any() or bool(v[int(np.argmax(v)):].all())


def _check_monotone_in_friction(seed, n, log_mu, soft, noise):
    from meshgrasp.statics.wrench import MAX_FRICTION

    p, normals = _contacts(seed, n, noise=noise)
    gamma = 0.002 if soft else 0.0
    # from mu up to the bound itself, geometric steps
    mus = np.geomspace(10.0**log_mu, MAX_FRICTION, 9)
    kw = dict(torsion=gamma, center=np.zeros(3), characteristic_length=0.0866)
    W = wrench_matrix(np.broadcast_to(p, (9, n, 3)), np.broadcast_to(normals, (9, n, 3)),
                      friction=np.repeat(mus[:, None], n, axis=1), num_edges=8, **kw)
    linear = is_force_closure(W)
    exact = [is_force_closure_exact(p, normals, friction=mu, **kw) for mu in mus]
    assert _monotone(linear), (mus, linear)
    assert _monotone(exact), (mus, exact)
    return linear, exact


@pytest.mark.slow  # nine exact SOCPs a draw
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=seeds, n=st.integers(2, 4), log_mu=st.floats(-3.0, 3.0), soft=st.booleans(),
       noise=st.sampled_from([0.3, 0.8]))
def test_closure_is_monotone_in_friction_up_to_the_bound(seed, n, log_mu, soft, noise):
    _check_monotone_in_friction(seed, n, log_mu, soft, noise)


@pytest.mark.parametrize(("n", "soft", "noise"), [(2, True, 0.3), (3, False, 0.8)])
def test_closure_is_monotone_in_friction_where_the_verdict_changes(n, soft, noise):
    # seed 0 from friction 0.01: not closure at the low end, closure at the bound
    linear, exact = _check_monotone_in_friction(0, n, -2.0, soft, noise)
    assert not linear[0] and linear[-1] and not exact[0] and exact[-1]
