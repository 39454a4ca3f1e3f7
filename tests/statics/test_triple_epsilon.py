"""Three-point-contact epsilon from the wrench set's structure, checked against qhull."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from meshgrasp.evaluate import scoring as _scoring
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.contact_sets import sample_contact_sets
from meshgrasp.statics import triple_epsilon
from meshgrasp.statics.quality import closure_and_epsilon
from meshgrasp.statics.triple_epsilon import triple_closure_and_epsilon, triple_facets
from meshgrasp.statics.wrench import wrench_matrix

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"
RHO = 0.05
REL = 1e-9


def _sphere_sets(rng, count, spread=0.6):
    """Three contacts on a sphere, roughly spread around it (closure is common)."""
    base = np.array([[1.0, 0.0, 0.0], [-0.5, 0.87, 0.0], [-0.5, -0.87, 0.0]])
    u = base[None] + spread * rng.normal(size=(count, 3, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return 0.04 * u, -u


def _random_sets(rng, count):
    p = 0.05 * rng.normal(size=(count, 3, 3))
    return p, -p + 0.03 * rng.normal(size=p.shape)


def _box_sets(rng, count):
    """Three contacts on three faces of a box with different normals (planes span R^6)."""
    half = np.array([0.03, 0.02, 0.05])
    p = rng.uniform(-1, 1, (count, 3, 3)) * half
    n = np.zeros((count, 3, 3))
    for k, (axis, side) in enumerate([(0, -1.0), (0, 1.0), (1, 1.0)]):
        p[:, k, axis] = side * half[axis]
        n[:, k, axis] = -side
    return p, n


@pytest.fixture(scope="module")
def mesh_sets():
    """Three-contact sets the sampler draws on two bundled meshes, about the centre of mass."""
    out = []
    for name in ("mug", "l_bracket"):
        obj = load_object(ASSETS / f"{name}.obj")
        sets = sample_contact_sets(obj, 3, 80, friction=0.8, rng=4)
        out.append((sets.contacts - obj.center_of_mass, sets.normals,
                    obj.characteristic_length))
    return out


def _both(p, n, mu, m, rho):
    W = wrench_matrix(p, n, friction=mu, num_edges=m, characteristic_length=rho)
    ref = closure_and_epsilon(W)
    ours = triple_closure_and_epsilon(p, n, friction=mu, num_edges=m,
                                      characteristic_length=rho, return_report=True)
    return ref, ours


def _assert_same(ref, ours):
    (c0, e0), (c1, e1, _) = ref, ours
    np.testing.assert_array_equal(c1, c0)
    np.testing.assert_allclose(e1, e0, rtol=REL, atol=0.0)


def _nearest(A, B):
    return np.array([np.abs(B - a).max(axis=1).min() for a in A])


@pytest.mark.parametrize("kind", ["sphere", "box", "random"])
@pytest.mark.parametrize("m", [3, 4, 7])
def test_facets_are_qhulls_facets(kind, m):
    rng = np.random.default_rng(m)
    # two sets a case; the slow property draws 10 a kind
    p, n = {"sphere": _sphere_sets, "box": _box_sets, "random": _random_sets}[kind](rng, 2)
    mu = rng.uniform(0.1, 1.5, (2, 3))
    W = wrench_matrix(p, n, friction=mu, num_edges=m, characteristic_length=RHO)
    for Wi, (normals, offsets, errors) in zip(W, triple_facets(W, m), strict=True):
        hull = ConvexHull(Wi.T)
        ref = np.unique(np.c_[hull.equations[:, :6], -hull.equations[:, 6]].round(10), axis=0)
        ours = np.unique(np.c_[normals, offsets].round(10), axis=0)
        assert _nearest(ref, ours).max() < 1e-9
        assert _nearest(ours, ref).max() < 1e-9
        assert np.all((normals @ Wi - offsets[:, None]).max(axis=1) <= errors)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["sphere", "box", "random",
                                                             "mesh"]),
       m=st.integers(3, 10))
def test_equal_to_qhull(mesh_sets, seed, kind, m):
    rng = np.random.default_rng(seed)
    count, rho = 10, RHO
    if kind == "mesh":
        p_all, n_all, rho = mesh_sets[seed % len(mesh_sets)]
        pick = rng.choice(len(p_all), size=count)
        p, n = p_all[pick], n_all[pick]
    else:
        p, n = {"sphere": _sphere_sets, "box": _box_sets, "random": _random_sets}[kind](
            rng, count)
    mu = rng.uniform(0.1, 1.5, (count, 3))
    ref, ours = _both(p, n, mu, m, rho)
    _assert_same(ref, ours)
    report = ours[2]
    assert report.fast + report.boundary + sum(report.fallback.values()) == count


def test_sphere_sets_take_the_fast_path():
    p, n = _sphere_sets(np.random.default_rng(1), 20, spread=0.3)
    ref, ours = _both(p, n, 0.7, 8, RHO)
    _assert_same(ref, ours)
    assert ref[0].mean() > 0.5 and ours[2].fast >= 18


def test_parallel_normals_fall_back():
    # Two contacts on the bottom of a box and one on its top: every cone plane has the
    # same tangent directions, so the planes do not span R^6 (closure is still possible).
    p = np.array([[[-0.02, 0.0, -0.05], [0.02, 0.01, -0.05], [0.0, -0.01, 0.05]]])
    n = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    ref, ours = _both(p, n, 0.8, 8, RHO)
    _assert_same(ref, ours)
    assert ours[2].fallback["planes"] == 1 and ref[0][0]


def test_coincident_contacts_and_zero_friction_fall_back():
    p, n = _sphere_sets(np.random.default_rng(2), 3)
    p[0, 1] = p[0, 0]
    mu = np.full((3, 3), 0.6)
    mu[1, 2] = 0.0
    ref, ours = _both(p, n, mu, 6, RHO)
    _assert_same(ref, ours)
    report = ours[2]
    assert report.fallback["coincident"] == 1 and report.fallback["model"] == 1


def test_unbatched_call_returns_scalars():
    p, n = _sphere_sets(np.random.default_rng(3), 1, spread=0.2)
    closure, eps = triple_closure_and_epsilon(p[0], n[0], friction=0.8,
                                              characteristic_length=RHO)
    assert isinstance(closure, bool) and isinstance(eps, float)
    c0, e0 = closure_and_epsilon(wrench_matrix(p, n, friction=0.8, characteristic_length=RHO))
    assert closure == bool(c0[0]) and eps == pytest.approx(float(e0[0]), rel=REL)


@pytest.mark.parametrize("points", [np.zeros((2, 3)), np.zeros((3, 2)), np.zeros((4, 4, 3))])
def test_not_three_spatial_contacts_raises(points):
    with pytest.raises(ValueError, match="points"):
        triple_closure_and_epsilon(points, np.ones_like(points), friction=0.5)


def test_three_contact_sets_are_scored_by_the_triple_path(monkeypatch):
    obj = load_object(ASSETS / "mug.obj")
    calls = []
    real = triple_epsilon.triple_closure_and_epsilon

    def spy(*args, **kwargs):
        calls.append(len(args[0]))
        return real(*args, **kwargs)

    monkeypatch.setattr(_scoring, "triple_closure_and_epsilon", spy)
    sets = sample_contact_sets(obj, 3, 15, friction=0.6, rng=5)  # 9 of them closure
    assert calls
    W = wrench_matrix(sets.contacts, sets.normals, friction=0.6, num_edges=8,
                      center=obj.center_of_mass, characteristic_length=obj.characteristic_length)
    c0, e0 = closure_and_epsilon(W)
    np.testing.assert_array_equal(sets.force_closure, c0)
    np.testing.assert_allclose(sets.epsilon, e0, rtol=REL)
    assert c0.any()


@pytest.mark.parametrize("module", ["pair", "triple"])
def test_chunk_size_does_not_change_any_answer(monkeypatch, module):
    # One grasp per chunk against the default chunks, planes-refused rows included: the
    # chunked facet loop (_facets.classify_in_chunks) must fill every row of the batch.
    from meshgrasp.statics import pair_epsilon

    rng = np.random.default_rng(7)
    p, n = _random_sets(rng, 12)
    p[3] = [[-0.02, 0.0, -0.05], [0.02, 0.01, -0.05], [0.0, -0.01, 0.05]]  # planes refused
    n[3] = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]
    if module == "pair":
        mod, call = pair_epsilon, pair_epsilon.pair_closure_and_epsilon
        p, n, kw = p[:, :2], n[:, :2], {"torsion": 0.002}
    else:
        mod, call, kw = triple_epsilon, triple_closure_and_epsilon, {}
    whole = call(p, n, friction=0.6, num_edges=6, characteristic_length=RHO,
                 return_report=True, **kw)
    monkeypatch.setattr(mod, "_CHUNK_ENTRIES", 1)
    single = call(p, n, friction=0.6, num_edges=6, characteristic_length=RHO,
                  return_report=True, **kw)
    np.testing.assert_array_equal(single[0], whole[0])
    np.testing.assert_array_equal(single[1], whole[1])
    assert single[2] == whole[2] and whole[2].fast > 0
    assert module == "pair" or whole[2].fallback["planes"] == 1
