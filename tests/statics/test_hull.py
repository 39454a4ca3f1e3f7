"""Epsilon never depends on one qhull build (issues 19 and 24): every hull the statics read
goes through meshgrasp.statics.hull, whose fallbacks (a joggled hull re-evaluated on the
real columns, then the qhull-free polar method) answer where qhull refuses, returns NaN
facets or misses a column."""

import logging

import numpy as np
import pytest
import scipy.spatial
from scipy.spatial import ConvexHull, QhullError

from meshgrasp.statics import hull as _hull
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.linf import linf_epsilon
from meshgrasp.statics.quality import epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix

RealHull = ConvexHull


def _refuse_all(monkeypatch, options=None):
    """Make scipy's ConvexHull raise QhullError (for ``options`` only, if given)."""
    calls = []

    def refusing(points, qhull_options=None, **kwargs):
        calls.append(qhull_options)
        if options is None or qhull_options in options:
            raise QhullError("QH6271 qhull topology error (monkeypatched)")
        return RealHull(points, qhull_options=qhull_options, **kwargs)

    monkeypatch.setattr(scipy.spatial, "ConvexHull", refusing)
    return calls


def _ref_epsilon(W):
    return float(-RealHull(W.T).equations[:, -1].max())


def _three_fingers(mu=0.5):
    points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    return wrench_matrix(points, normals, friction=mu, num_edges=8, center=np.zeros(3),
                         characteristic_length=0.0866)


def _random_closures(seed, contacts, count, torsion=0.0, num_edges=6):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        p = rng.normal(size=(contacts, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        W = wrench_matrix(p, -p + 0.4 * rng.normal(size=p.shape), friction=0.6,
                          num_edges=num_edges, torsion=torsion, center=np.zeros(3),
                          characteristic_length=1.0)
        if is_force_closure(W):
            out.append(W)
    return out


def test_generic_epsilon_matches_the_reference_with_every_qhull_call_refused(monkeypatch):
    grasps = [_three_fingers()] + _random_closures(60, 4, 2)
    reference = [_ref_epsilon(W) for W in grasps]
    assert round(reference[0], 4) == 0.0574  # the README's three fingers
    calls = _refuse_all(monkeypatch)
    for W, ref in zip(grasps, reference, strict=True):
        assert epsilon_quality(W) == pytest.approx(ref, rel=1e-9)
    assert calls  # qhull was asked, and refused, every time
    batch = epsilon_quality(np.stack(grasps))
    np.testing.assert_allclose(batch, reference, rtol=1e-9)


def test_joggled_hull_is_reevaluated_on_the_real_columns(monkeypatch):
    W = _random_closures(61, 3, 1, torsion=0.05)[0]
    ref = _ref_epsilon(W)
    calls = _refuse_all(monkeypatch, options=(None, "Q12"))
    found = _hull.facets(W.T)
    assert found.method == "QJ" and calls[-1] == "QJ"
    # every offset is a support value of the real columns: no column outside any facet
    assert (found.normals @ W - found.offsets[:, None]).max() <= 1e-15
    assert epsilon_quality(W) == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("fault", ["nan", "misses"])
def test_a_hull_with_nan_facets_or_a_missed_column_falls_back(monkeypatch, fault):
    W = _three_fingers()
    ref = _ref_epsilon(W)

    class Broken:
        def __init__(self, points, qhull_options=None, **kwargs):
            if qhull_options in (None, "Q12"):
                hull = RealHull(points[:-3] if fault == "misses" else points)
                self.equations = hull.equations.copy()
                if fault == "nan":
                    self.equations[0, 0] = np.nan
            else:
                self.equations = RealHull(points, qhull_options=qhull_options).equations

    monkeypatch.setattr(scipy.spatial, "ConvexHull", Broken)
    assert _hull.qhull(W.T) is None
    assert _hull.facets(W.T).method == "QJ"
    assert epsilon_quality(W) == pytest.approx(ref, rel=1e-9)


def test_polar_facets_equal_qhull_facets_on_random_sets():
    rng = np.random.default_rng(62)
    for K, d in ((12, 3), (25, 4), (20, 6)):
        P = rng.normal(size=(K, d)) + 0.3
        eq = RealHull(P).equations
        found = _hull._polar_facets(P)
        assert found.method == "polar"
        assert len(found.offsets) == len(eq)  # simplicial: one vertex of the polar each
        np.testing.assert_allclose(np.sort(found.offsets), np.sort(-eq[:, -1]), atol=1e-12)


def test_flat_sets_have_no_facets_on_any_path(monkeypatch, capfd):
    flat = np.zeros((12, 6))
    flat[:, :3] = np.random.default_rng(63).normal(size=(12, 3))
    assert _hull.facets(flat) is None
    _refuse_all(monkeypatch)
    assert _hull.facets(flat) is None
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@pytest.mark.parametrize("contacts, torsion", [(2, 0.02), (4, 0.0)])
def test_linf_epsilon_matches_with_every_qhull_call_refused(monkeypatch, contacts, torsion):
    # two soft fingers: the projection path (per-contact sets from _hull when W is not
    # recognised as wrench_matrix's); four point contacts: the bracket's inner polytopes,
    # rebuilt by the polar method every round (4 cone edges: 5 rounds, 6 edges cost 6x)
    grasps = _random_closures(64 + contacts, contacts, 2 if contacts == 2 else 1,
                              torsion=torsion, num_edges=4)
    # columns reversed within each contact: not wrench_matrix's pattern, so the projection
    # path builds each contact's set from its columns
    g = grasps[0].shape[1] // contacts
    order = np.concatenate([np.arange(c * g, (c + 1) * g)[::-1] for c in range(contacts)])
    W = np.stack([Wi[:, order] for Wi in grasps])
    ref = linf_epsilon(W, contacts)
    _refuse_all(monkeypatch)
    got = linf_epsilon(W, contacts)
    np.testing.assert_allclose(got.lower, ref.lower, rtol=1e-7)
    np.testing.assert_allclose(got.upper, ref.upper, rtol=1e-7)
    assert np.all(got.lower > 0)


# the default 8 cone edges: 0.5 s in the polar method, so slow; 4 edges: 0.04 s
@pytest.mark.parametrize(("num_edges", "expected"),
                         [(4, 0.184), pytest.param(8, 0.206, marks=pytest.mark.slow)])
def test_pad_patch_epsilon_is_unchanged_with_every_qhull_call_refused(monkeypatch, num_edges,
                                                                      expected):
    import trimesh

    from meshgrasp import ParallelJawGripper, evaluate_poses, load_object
    from meshgrasp.gripper.parallel_jaw import base_poses

    box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.06)))
    gripper = ParallelJawGripper()
    poses = base_poses(np.eye(4), gripper.tcp_offset)
    ref = evaluate_poses(box, gripper, poses, num_edges=num_edges).epsilon
    assert round(float(ref[0]), 3) == expected  # 0.206: the README's box
    calls = _refuse_all(monkeypatch)
    got = evaluate_poses(box, gripper, poses, num_edges=num_edges).epsilon
    assert calls
    np.testing.assert_allclose(got, ref, rtol=1e-9)


def test_near_duplicate_contacts_give_the_two_contact_epsilon(caplog):
    # issue 24: the third contact is the first moved by 8e-14 m; qhull refuses (QH6271
    # on some builds) and epsilon was NaN for this closure grasp
    points = np.array([(-0.022541046838975766, 0.02757379796633555, 0.03509397203388083),
                       (0.00036247620809205723, -0.004486822935925702, -0.04979695804906379),
                       (-0.022541046839042587, 0.027573797966309908, 0.035093972033841334)])
    normals = np.array([(0.4508209367795153, -0.551475959326711, -0.7018794406776165),
                        (-0.007249524161841144, 0.08973645871851403, 0.9959391609812758),
                        (0.4508209367795153, -0.551475959326711, -0.7018794406776165)])
    mu = np.array([0.6990892734469872, 0.9735050207692447, 0.15552787691892983])
    kw = dict(torsion=0.002, num_edges=8, center=np.zeros(3), characteristic_length=0.0866)
    W = wrench_matrix(points, normals, friction=mu, **kw)
    assert is_force_closure(W)
    with caplog.at_level(logging.WARNING):
        eps = epsilon_quality(W)
    assert "NaN" not in caplog.text
    assert eps == pytest.approx(0.02118, abs=5e-6)
    two = epsilon_quality(wrench_matrix(points[:2], normals[:2], friction=mu[:2], **kw))
    assert eps == pytest.approx(two, rel=1e-6)


def test_narrowest_width_uses_the_checked_hull_and_survives_qhull_refusing(monkeypatch):
    # meshgrasp.mesh.sizes goes through the same helper: with qhull refusing, the width was 0
    import trimesh

    from meshgrasp.mesh.sizes import narrowest_width

    box = trimesh.creation.box(extents=(0.05, 0.04, 0.1)).vertices
    assert narrowest_width(box) == pytest.approx(0.04, abs=1e-12)
    _refuse_all(monkeypatch)
    assert narrowest_width(box) == pytest.approx(0.04, abs=1e-12)
    assert narrowest_width(np.c_[box[:, :2], np.zeros(len(box))]) == 0.0  # flat
