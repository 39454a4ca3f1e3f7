"""Two-soft-finger epsilon from the wrench set's structure, checked against qhull."""

from __future__ import annotations

import logging
import pathlib

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from meshgrasp.evaluate import scoring as _scoring
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling import antipodal as sampling
from meshgrasp.sampling.antipodal import sample_antipodal_grasps
from meshgrasp.statics import _facets as facet_epsilon
from meshgrasp.statics import pair_epsilon
from meshgrasp.statics._certify import decide
from meshgrasp.statics.pair_epsilon import pair_closure_and_epsilon, pair_facets
from meshgrasp.statics.quality import closure_and_epsilon
from meshgrasp.statics.wrench import wrench_matrix

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"
BOX_HALF = np.array([0.03, 0.02, 0.05])
RHO = 0.06
REL = 1e-9  # the agreement the issue asks for


# ------------------------------------------------------------------------- pairs

def _box_pairs(rng, count, exact):
    """Jaw-like pairs on a box: opposite faces, exactly antiparallel normals if exact."""
    axis = rng.integers(0, 3, count)
    p1 = rng.uniform(-1, 1, (count, 3)) * BOX_HALF
    p1[np.arange(count), axis] = -BOX_HALF[axis]
    p2 = p1 + 0.3 * rng.normal(size=(count, 3)) * BOX_HALF
    p2 = np.clip(p2, -BOX_HALF, BOX_HALF)
    p2[np.arange(count), axis] = BOX_HALF[axis]
    n1 = np.zeros((count, 3))
    n1[np.arange(count), axis] = 1.0
    n2 = -n1
    if not exact:
        n2 = n2 + 1e-3 * rng.normal(size=n2.shape)
    return np.stack([p1, p2], 1), np.stack([n1, n2], 1)


def _sphere_pairs(rng, count):
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = -u + 0.4 * rng.normal(size=u.shape)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return 0.04 * np.stack([u, v], 1), -np.stack([u, v], 1)


def _random_pairs(rng, count):
    p = 0.05 * rng.normal(size=(count, 2, 3))
    return p, -p + 0.03 * rng.normal(size=p.shape)


@pytest.fixture(scope="module")
def mesh_pairs():
    """Antipodal pairs the sampler finds on two bundled meshes (contacts, normals, rho)."""
    out = []
    for name in ("mug", "torus"):
        obj = load_object(ASSETS / f"{name}.obj")
        g = sample_antipodal_grasps(obj, ParallelJawGripper(), 60, rng=3)
        _, first = np.unique(g.contacts.reshape(len(g), -1), axis=0, return_index=True)
        out.append((g.contacts[first] - obj.center_of_mass, g.normals[first],
                    obj.characteristic_length))
    return out


def _both(p, n, mu, m, gamma, rho):
    W = wrench_matrix(p, n, friction=mu, num_edges=m, torsion=gamma,
                      characteristic_length=rho)
    ref = closure_and_epsilon(W)
    ours = pair_closure_and_epsilon(p, n, friction=mu, num_edges=m, torsion=gamma,
                                    characteristic_length=rho, return_report=True)
    return ref, ours


def _assert_same(ref, ours):
    (c0, e0), (c1, e1, _) = ref, ours
    np.testing.assert_array_equal(c1, c0)
    np.testing.assert_allclose(e1, e0, rtol=REL, atol=0.0)


# ------------------------------------------------------------------------ facets

def _nearest(A, B):
    """For each row of ``A``, the max-norm distance to the nearest row of ``B``."""
    return np.array([np.abs(B - a).max(axis=1).min() for a in A])


@pytest.mark.parametrize("kind", ["box", "box-tilted", "sphere", "random"])
@pytest.mark.parametrize("m", [3, 4, 8, pytest.param(13, marks=pytest.mark.slow)])
def test_facets_are_qhulls_facets(kind, m):
    rng = np.random.default_rng(m)
    count = 2  # two pairs a case; the slow property below draws 12 a kind
    if kind.startswith("box"):
        p, n = _box_pairs(rng, count, exact=kind == "box")
    elif kind == "sphere":
        p, n = _sphere_pairs(rng, count)
    else:
        p, n = _random_pairs(rng, count)
    mu = rng.uniform(0.1, 1.5, (count, 2))
    W = wrench_matrix(p, n, friction=mu, num_edges=m, torsion=0.004, characteristic_length=RHO)
    for Wi, (normals, offsets, errors) in zip(W, pair_facets(W, m), strict=True):
        hull = ConvexHull(Wi.T)
        # qhull's simplicial facets repeat each facet's hyperplane; so do our face pairs
        ref = np.unique(np.c_[hull.equations[:, :6], -hull.equations[:, 6]].round(10), axis=0)
        ours = np.unique(np.c_[normals, offsets].round(10), axis=0)
        assert _nearest(ref, ours).max() < 1e-9  # the same set of hyperplanes
        assert _nearest(ours, ref).max() < 1e-9
        # every column on the inner side of every facet, to its error bound
        assert np.all((normals @ Wi - offsets[:, None]).max(axis=1) <= errors)


# ------------------------------------------------------------------ vs the hull

kinds = st.sampled_from(["box", "box-tilted", "sphere", "random", "mesh"])


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=kinds, m=st.integers(4, 16),
       gamma=st.floats(1e-4, 2e-2))
def test_equal_to_qhull_on_random_and_antipodal_pairs(mesh_pairs, seed, kind, m, gamma):
    rng = np.random.default_rng(seed)
    count, rho = 12, RHO
    if kind.startswith("box"):
        p, n = _box_pairs(rng, count, exact=kind == "box")
    elif kind == "sphere":
        p, n = _sphere_pairs(rng, count)
    elif kind == "random":
        p, n = _random_pairs(rng, count)
    else:
        p_all, n_all, rho = mesh_pairs[seed % len(mesh_pairs)]
        pick = rng.choice(len(p_all), size=count)
        p, n = p_all[pick], n_all[pick]
    mu = rng.uniform(0.1, 1.5, (count, 2))
    ref, ours = _both(p, n, mu, m, gamma, rho)
    _assert_same(ref, ours)
    report = ours[2]
    assert report.fast + report.boundary + sum(report.fallback.values()) == count


def test_mesh_pairs_take_the_fast_path_and_agree(mesh_pairs):
    for p, n, rho in mesh_pairs:
        p, n = p[:8], n[:8]  # of 18 (mug) and 16 (torus) distinct pairs
        ref, ours = _both(p, n, 0.5, 8, 0.0017, rho)
        _assert_same(ref, ours)
        assert ref[0].mean() > 0.5  # mostly closure: a test of epsilon values, not zeros
        assert ours[2].fast >= 0.95 * len(p)


def test_unbatched_call_returns_scalars():
    p, n = _sphere_pairs(np.random.default_rng(0), 1)
    closure, eps = pair_closure_and_epsilon(p[0], n[0], friction=0.8, torsion=0.005,
                                            characteristic_length=RHO)
    W = wrench_matrix(p[0], n[0], friction=0.8, torsion=0.005, characteristic_length=RHO)
    assert isinstance(closure, bool) and isinstance(eps, float)
    c0, e0 = closure_and_epsilon(W[None])
    assert closure == bool(c0[0]) and eps == pytest.approx(float(e0[0]), rel=REL)


def test_center_and_per_grasp_length_are_used():
    rng = np.random.default_rng(5)
    p, n = _sphere_pairs(rng, 20)
    center = 0.01 * rng.normal(size=(20, 3))
    rho = rng.uniform(0.03, 0.08, 20)
    W = wrench_matrix(p, n, friction=0.6, num_edges=6, torsion=0.003, center=center,
                      characteristic_length=rho)
    c0, e0 = closure_and_epsilon(W)
    c1, e1 = pair_closure_and_epsilon(p, n, friction=0.6, num_edges=6, torsion=0.003,
                                      center=center, characteristic_length=rho)
    np.testing.assert_array_equal(c1, c0)
    np.testing.assert_allclose(e1, e0, rtol=REL)
    assert c0.any() and not c0.all()


# --------------------------------------------------------------- degenerate input

def _report(p, n, **kw):
    kw = {"friction": 0.5, "num_edges": 8, "torsion": 0.004, "characteristic_length": RHO,
          **kw}
    out = pair_closure_and_epsilon(p, n, return_report=True, **kw)
    W = wrench_matrix(p, n, **kw)
    _assert_same(closure_and_epsilon(W), out)
    return out[2]


def test_coincident_contacts_fall_back_and_are_logged(caplog):
    p = np.array([[[0.01, 0.0, 0.0], [0.01, 0.0, 0.0]], [[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]]])
    n = np.array([[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    with caplog.at_level(logging.DEBUG, logger="meshgrasp.statics._facets"):
        report = _report(p, n)
    assert report.fallback["coincident"] == 1 and report.fast == 1
    assert "coincident" in caplog.text


def test_zero_torsion_falls_back():
    p, n = _sphere_pairs(np.random.default_rng(1), 6)
    report = _report(p, n, torsion=0.0)
    assert report.fallback["model"] == 6 and report.fast == 0


def test_a_frictionless_contact_falls_back():
    p, n = _sphere_pairs(np.random.default_rng(2), 5)
    mu = np.full((5, 2), 0.7)
    mu[::2, 1] = 0.0
    report = _report(p, n, friction=mu)
    assert report.fallback["model"] == 3 and report.fast == 2


def test_parallel_normals_with_zero_friction_fall_back():
    p = np.array([[0.0, 0.0, 0.0], [0.04, 0.0, 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    report = _report(p[None], n[None], friction=0.0)
    assert report.fallback["model"] == 1


def test_exactly_antiparallel_normals_stay_on_the_fast_path():
    # m^2 side-side candidates span only 4-D here (parallel torsion axes): dropped, not
    # a reason to fall back.
    p, n = _box_pairs(np.random.default_rng(4), 10, exact=True)
    report = _report(p, n, friction=0.4, num_edges=12)
    assert report.fast == 10


def _tilted_pair(angle):
    """Two contacts 4 cm apart whose normals are tilted off the line by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    p = np.array([[-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]])
    n = np.array([[c, s, 0.0], [-c, s, 0.0]])
    return p, n


def test_grasps_at_the_closure_boundary_take_the_lp_verdict():
    # Bisect the tilt at which closure is lost: there epsilon is ~0 and the facets alone
    # cannot imply the LP's verdict.
    kw = {"friction": 0.3, "num_edges": 8, "torsion": 0.002, "characteristic_length": RHO}
    lo, hi = 0.0, 1.2
    for _ in range(40):  # hi - lo = 1.2 / 2**40 = 1.1e-12, well inside the 1e-9 probe
        mid = 0.5 * (lo + hi)
        if pair_closure_and_epsilon(*_tilted_pair(mid), **kw)[0]:
            lo = mid
        else:
            hi = mid
    for angle in (lo, hi, lo - 1e-9):
        p, n = _tilted_pair(angle)
        closure, eps, report = pair_closure_and_epsilon(p[None], n[None], return_report=True,
                                                        **kw)
        W = wrench_matrix(p, n, **kw)
        assert closure[0] == decide(W[None])[0]
        assert report.boundary == 1 and eps[0] < 1e-6
    _, eps_inside, report = pair_closure_and_epsilon(*_tilted_pair(0.5 * lo), **kw,
                                                     return_report=True)
    assert report.fast == 1 and eps_inside > 1e-3


def test_untrusted_candidates_send_grasps_to_qhull(monkeypatch):
    # With no candidate trusted, every grasp must come from the general path, unchanged.
    monkeypatch.setattr(facet_epsilon, "FACET_RELIABLE_TOL", 0.0)
    p, n = _sphere_pairs(np.random.default_rng(6), 4)
    report = _report(p, n)
    assert report.fallback["no_facet"] == 4


def test_flat_sets():
    # Contacts on the z axis. Pushing the same way (+z), every column has f_z = 1: an
    # affine hyperplane off the origin, which proves non-closure by itself. Normals across
    # the line (x, y): no column has a torque about it, a hyperplane through the origin,
    # left to the general path.
    p = np.array([[[0.0, 0.0, -0.02], [0.0, 0.0, 0.02]]] * 2)
    n = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    report = _report(p, n)
    assert report.fast == 1 and report.fallback["flat"] == 1


@pytest.mark.parametrize("points", [np.zeros((3, 3)), np.zeros((2, 2)), np.zeros((4, 3, 3))])
def test_not_two_spatial_contacts_raises(points):
    with pytest.raises(ValueError, match="points"):
        pair_closure_and_epsilon(points, np.ones_like(points), friction=0.5, torsion=0.0 if
                                 points.shape[-1] == 2 else 0.01)


# -------------------------------------------------------------------- the hook

def test_antipodal_scoring_uses_the_pair_path(monkeypatch):
    obj = load_object(trimesh.creation.box(extents=2 * BOX_HALF))
    calls = []
    real = pair_epsilon.pair_closure_and_epsilon

    def spy(*args, **kwargs):
        calls.append(len(args[0]))
        return real(*args, **kwargs)

    monkeypatch.setattr(_scoring, "pair_closure_and_epsilon", spy)
    grasps = sample_antipodal_grasps(obj, ParallelJawGripper(), 10, rng=0)
    assert calls and sum(calls) >= 1
    W = wrench_matrix(grasps.contacts, grasps.normals, friction=0.5, num_edges=8,
                      torsion=sampling.default_torsion(ParallelJawGripper(), 0.5),
                      center=obj.center_of_mass, characteristic_length=obj.characteristic_length)
    c0, e0 = closure_and_epsilon(W)
    np.testing.assert_array_equal(grasps.force_closure, c0)
    np.testing.assert_allclose(grasps.epsilon, e0, rtol=REL)
