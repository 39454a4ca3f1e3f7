"""A grasp's verdict and epsilon do not depend on the batch it is in (issue 8, statics).

Batches of ``_LARGE_BATCH`` grasps or more run the closure certificates vectorised, smaller
ones lazily; both must give every grasp the verdict it gets alone, for every method, on
random and near-degenerate members alike.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshgrasp.statics._certify import _LARGE_BATCH, decide
from meshgrasp.statics.closure import METHODS, is_force_closure
from meshgrasp.statics.quality import closure_and_epsilon, epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix

KINDS = ("random", "flat_one_sided", "flat_two_sided", "one_sided", "duplicate",
         "collinear", "near_collinear", "two_hard_like", "boundary")


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _member(rng, kind, n):
    """Points and inward normals ``(n, 3)`` of one grasp of the given kind."""
    if kind == "random":
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        nrm = -p + 0.5 * rng.normal(size=p.shape)
    elif kind == "flat_one_sided":  # issue 8's example: a plane, every normal along -z
        p = np.c_[rng.uniform(-0.05, 0.05, (n, 2)), np.zeros(n)]
        nrm = np.tile([0.0, 0.0, -1.0], (n, 1))
    elif kind == "flat_two_sided":  # a plate pinched from both sides
        p = np.c_[rng.uniform(-0.05, 0.05, (n, 2)), np.zeros(n)]
        nrm = np.c_[np.zeros((n, 2)), np.where(np.arange(n) % 2 == 0, 1.0, -1.0)]
    elif kind == "one_sided":  # every normal within 70 degrees of one axis
        p = rng.normal(size=(n, 3))
        nrm = np.array([0.0, 0.0, 1.0]) + 0.35 * rng.normal(size=(n, 3))
    elif kind == "duplicate":  # two contacts repeated
        p = rng.normal(size=(n, 3))
        p[n // 2:] = p[0]
        nrm = -p + 0.3 * rng.normal(size=p.shape)
        nrm[n // 2:] = nrm[0]
    elif kind == "collinear":  # on a line, normals across it
        p = np.outer(rng.uniform(-1, 1, n), [1.0, 0.0, 0.0])
        nrm = np.c_[np.zeros(n), rng.normal(size=(n, 2))]
    elif kind == "near_collinear":
        p = np.outer(rng.uniform(-1, 1, n), [1.0, 0.0, 0.0]) + 1e-7 * rng.normal(size=(n, 3))
        nrm = np.c_[0.1 * rng.normal(size=n), rng.normal(size=(n, 2))]
    elif kind == "two_hard_like":  # antipodal pair, the other contacts barely touching
        p = rng.normal(size=(n, 3)) * 1e-3
        p[0], p[1] = [0, 0, 0.05], [0, 0, -0.05]
        nrm = rng.normal(size=(n, 3))
        nrm[0], nrm[1] = [0, 0, -1.0], [0, 0, 1.0]
    else:  # "boundary": a squeeze whose pair of cones just touch
        p = rng.normal(size=(n, 3))
        p[:2] = [[0.0, 0, 0.05], [0.0, 0, -0.05]]
        nrm = -p
    R = _rotation(rng)
    return p @ R.T + rng.normal(size=3), nrm @ R.T


def _batch(seed, b, n, m, soft):
    rng = np.random.default_rng(seed)
    kinds = rng.choice(KINDS, size=b)
    p, nrm = zip(*(_member(rng, k, n) for k in kinds), strict=True)
    mu = rng.uniform(0.05, 1.0, size=(b, n))
    W = wrench_matrix(np.array(p), np.array(nrm), friction=mu, num_edges=m,
                      torsion=0.01 if soft else 0.0, characteristic_length=0.1)
    # Scale some members by powers other than 2: the verdict must not care.
    return W * 10.0 ** rng.integers(-3, 4, size=b)[:, None, None]


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), b=st.integers(1, 200), n=st.integers(3, 5),
       m=st.sampled_from([3, 4, 8]), soft=st.booleans(), method=st.sampled_from(METHODS))
def test_batched_verdict_equals_one_by_one_for_every_method(seed, b, n, m, soft, method):
    W = _batch(seed, b, n, m, soft)
    batch = decide(W, method)
    single = np.array([is_force_closure(w, method=method) for w in W])
    np.testing.assert_array_equal(batch, single)
    # the same grasps in a batch on the other side of _LARGE_BATCH
    k = b // 2 if b > _LARGE_BATCH else b
    other = np.concatenate([W[:k]] * (1 + _LARGE_BATCH // max(k, 1)))
    np.testing.assert_array_equal(decide(other, method)[:k], single[:k])


def _check_batched_epsilon(seed, b, n):
    W = _batch(seed, b, n, 4, False)
    closure, eps = closure_and_epsilon(W)
    np.testing.assert_array_equal(closure, [is_force_closure(w) for w in W])
    np.testing.assert_array_equal(eps, [epsilon_quality(w) for w in W])
    np.testing.assert_array_equal(epsilon_quality(W), eps)
    assert not np.isnan(eps).any()
    return closure


@pytest.mark.slow  # every grasp also alone: 2 ms each, up to 120 a draw
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), b=st.integers(1, 120), n=st.integers(3, 4))
def test_batched_epsilon_equals_one_by_one(seed, b, n):
    _check_batched_epsilon(seed, b, n)


@pytest.mark.parametrize(("seed", "b"), [(1, 40), (2, 20)])
def test_batched_epsilon_equals_one_by_one_in_a_large_and_a_small_batch(seed, b):
    # four contacts of every kind, 40 (vectorised certificates) and 20 (lazy) a batch,
    # closure and not
    closure = _check_batched_epsilon(seed, b, 4)
    assert closure.any() and not closure.all()


@pytest.mark.parametrize("b", [1, 2, 31, 32, 33, 64, 200])
def test_issue_example_is_not_closure_in_any_batch(b):
    # Issue 8: one call said False, 32 copies said True (and epsilon NaN with a qhull
    # warning) for three contacts on a plane all pushing along -z.
    p = np.array([[0.05, -0.05, 0.0], [-0.01, -0.02, 0.0], [-0.01, 0.04, 0.0]])
    n = np.tile([0.0, 0.0, -1.0], (3, 1))
    W = wrench_matrix(p, n, friction=0.8, num_edges=8, center=[0.0, 0.0, -0.02],
                      characteristic_length=0.1)
    Wb = np.repeat(W[None], b, axis=0)
    for method in METHODS:
        assert not decide(Wb, method).any()
    closure, eps = closure_and_epsilon(Wb)
    assert not closure.any() and np.all(eps == 0.0)
    assert np.all(epsilon_quality(Wb, signed=True) < 0)


def test_contact_sets_on_a_flat_one_sided_quad_are_never_closure():
    # Issue 8: sample_contact_sets passed the batched false closure through: on a flat
    # one-sided 2 m quad, 32 of 400 four-contact sets came back closure with NaN epsilon.
    # Every contact pushes along the same normal, so none can be closure.
    import warnings

    import trimesh

    from meshgrasp.mesh.objects import load_object
    from meshgrasp.sampling.contact_sets import sample_contact_sets

    quad = trimesh.Trimesh(vertices=[[-1.0, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                           faces=[[0, 1, 2], [0, 2, 3]], process=False)
    with warnings.catch_warnings():  # trimesh's own warnings about a volume-less mesh
        warnings.simplefilter("ignore", RuntimeWarning)
        obj = load_object(quad)
    sets = sample_contact_sets(obj, 4, 400, friction=0.8, rng=0)
    assert not sets.force_closure.any()
    assert not np.isnan(sets.epsilon).any() and np.all(sets.epsilon == 0.0)


def _issue_spectrum():
    from meshgrasp.statics._certify import _Spectrum

    p = np.array([[0.05, -0.05, 0.0], [-0.01, -0.02, 0.0], [-0.01, 0.04, 0.0]])
    W = wrench_matrix(p, np.tile([0.0, 0.0, -1.0], (3, 1)), friction=0.8, num_edges=8,
                      center=[0.0, 0.0, -0.02], characteristic_length=0.1)
    return _Spectrum(W[None])


def test_certificate_never_accepts_round_off_as_a_null_vector():
    # The all-ones vector is orthogonal to null(W) here: its projection is pure round-off,
    # positive or not, at any magnitude down to subnormals (where the residual used to
    # underflow to zero and "prove" closure).
    spec = _issue_spectrum()
    K = spec.W.shape[2]
    ones = np.ones((1, K))
    junk = spec.project(ones)
    assert np.abs(junk).max() < 1e-13
    for scale in (1.0, 1e-150, 1e-300, 1e-310, 5e-324):
        assert not spec.certifies(ones * scale)[0]
        assert not spec.certifies(np.abs(junk) * scale / np.abs(junk).max())[0]


def test_refutation_needs_a_proof_not_a_zero_direction():
    from meshgrasp.statics._certify import _refutes, _Spectrum

    # closure grasp: columns +-e1, +-e2 of R^2 plus one more
    spec = _Spectrum(np.array([[[1.0, -1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, -1.0, 1.0]]]))
    assert not _refutes(np.zeros((1, 2)), spec)[0]
    assert not _refutes(np.array([[1e-300, 0.0]]), spec)[0]
    assert not _refutes(np.array([[1.0, 1.0]]), spec)[0]
    # the issue's set is refuted by -e_z (every force has z = -1)
    flat = _issue_spectrum()
    assert _refutes(-np.eye(6)[2:3], flat)[0]


def test_projection_candidates_are_bitwise_the_same_in_any_batch():
    from meshgrasp.statics._certify import _closure_certificate, _Spectrum

    W = _batch(7, 50, 4, 4, False)
    whole = _Spectrum(W)
    live = np.flatnonzero(whole.full)
    proven, state = _closure_certificate(whole.take(live), 30)
    for i in (0, 7, len(live) - 1):
        one_proven, one_state = _closure_certificate(_Spectrum(W[live[i]:live[i] + 1]), 30)
        assert one_proven[0] == proven[i]
        if not proven[i]:
            assert np.array_equal(one_state[0], state[i])
