"""Nguyen's, Li et al.'s and the two-soft-finger theorems against the LP and exact tests."""

import numpy as np
import pytest

from meshgrasp.statics._certify import decide
from meshgrasp.statics.closure_exact import exact_cone_margin
from meshgrasp.statics.theorems import (
    inside_pyramid,
    li_closure,
    nguyen_closure,
    two_soft_finger_closure,
)
from meshgrasp.statics.wrench import cone_edges, wrench_matrix
from meshgrasp.tolerances import EXACT_CONE_MARGIN


def test_nguyen_agrees_with_planar_lp_on_thousands_of_random_grasps():
    rng = np.random.default_rng(30)
    b = 2000
    p = rng.normal(size=(b, 2, 2))
    # Half of the normals point roughly along the line between the contacts (squeeze or
    # spread), half anywhere, so both verdicts and both orientations occur often.
    e = p[:, 1] - p[:, 0]
    sign = np.where(rng.random(b) < 0.5, 1.0, -1.0)[:, None]
    aimed = np.stack([sign * e, -sign * e], axis=1) + 0.6 * rng.normal(size=(b, 2, 2))
    n = np.where((rng.random(b) < 0.5)[:, None, None], aimed, rng.normal(size=(b, 2, 2)))
    mu = rng.uniform(0.05, 1.5, size=(b, 2))
    theorem = nguyen_closure(p, n, friction=mu)
    lp = decide(wrench_matrix(p, n, friction=mu))
    assert 0.2 < theorem.mean() < 0.8
    np.testing.assert_array_equal(theorem, lp)


def test_nguyen_either_way_round_and_degenerate_cases():
    p = [[-1.0, 0.0], [1.0, 0.0]]
    assert nguyen_closure(p, [[1, 0], [-1, 0]], friction=0.3)  # squeeze
    assert nguyen_closure(p, [[-1, 0], [1, 0]], friction=0.3)  # spread (inside a ring)
    assert not nguyen_closure(p, [[1, 0], [0, 1]], friction=0.3)  # line outside cone 2
    assert not nguyen_closure(p, [[1, 0], [-1, 0]], friction=0.0)  # frictionless
    assert not nguyen_closure([[0, 0], [0, 0]], [[1, 0], [-1, 0]], friction=0.5)
    # Just inside / just outside a cone of half-angle atan(0.5).
    tilt = np.arctan(0.5)
    for delta, expected in ((-1e-3, True), (1e-3, False)):
        n2 = [-np.cos(tilt + delta), np.sin(tilt + delta)]
        assert nguyen_closure(p, [[1, 0], n2], friction=0.5) is expected


def _three_contacts(rng, b):
    p = rng.normal(size=(b, 3, 3))
    n = -p + 0.5 * rng.normal(size=(b, 3, 3))
    return p, n, rng.uniform(0.1, 1.2, size=(b, 3))


@pytest.mark.slow
def test_li_agrees_with_exact_cone_test_away_from_the_boundary():
    rng = np.random.default_rng(31)
    p, n, mu = _three_contacts(rng, 1200)
    theorem = li_closure(p, n, friction=mu)
    s = exact_cone_margin(p, n, friction=mu)
    # s* = 0 is common for non-closure (a contact carrying no force); only a tiny positive
    # s* is ambiguous between the solver's accuracy and the margin.
    clear = ~((s > 1e-9) & (s < 1e-5))
    assert clear.mean() > 0.98 and 0.1 < theorem.mean() < 0.6
    np.testing.assert_array_equal(theorem[clear], (s > EXACT_CONE_MARGIN)[clear])


@pytest.mark.slow
def test_li_against_lp_at_high_num_edges():
    rng = np.random.default_rng(32)
    p, n, mu = _three_contacts(rng, 1000)
    theorem = li_closure(p, n, friction=mu)
    lp = decide(wrench_matrix(p, n, friction=mu, num_edges=64))
    s = exact_cone_margin(p, n, friction=mu)
    assert not np.any(lp & ~theorem)  # inscribed pyramids: the LP never claims more
    clear = theorem & (s > 1e-2)  # well inside closure: the 64-edge pyramid sees it too
    assert clear.sum() > 100 and lp[clear].all()


def test_li_rejects_collinear_contacts_and_cones_missing_the_plane():
    p = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert not li_closure(p, [[0, 1, 0], [0, -1, 0], [0, 1, 0]], friction=1.0)
    # Contacts in the plane z = 0 with normals along z and mu = 0.5: each cone meets the
    # plane only at its apex, so no closure however the contacts are placed.
    p = np.array([[1.0, 0, 0], [-0.5, 0.8, 0], [-0.5, -0.8, 0]])
    assert not li_closure(p, [[0, 0, 1], [0, 0, -1], [0, 0, 1]], friction=0.5)
    inward = -p
    assert li_closure(p, inward, friction=0.5)


def _two_soft(rng, b):
    p = rng.normal(size=(b, 2, 3))
    n = -p + 0.4 * rng.normal(size=(b, 2, 3))
    return p, n, rng.uniform(0.1, 1.0, size=(b, 2))


@pytest.mark.slow
@pytest.mark.parametrize("gamma", [0.02, 0.4])
def test_two_soft_finger_decided_verdicts_match_exact_and_lp(gamma):
    rng = np.random.default_rng(33)
    p, n, mu = _two_soft(rng, 600)
    closure, decided = two_soft_finger_closure(p, n, friction=mu, torsion=gamma)
    s = exact_cone_margin(p, n, friction=mu, torsion=gamma)
    clear = decided & ~((s > 1e-9) & (s < 1e-5))
    np.testing.assert_array_equal(closure[clear], (s > EXACT_CONE_MARGIN)[clear])
    lin_closure, lin_decided = two_soft_finger_closure(p, n, friction=mu, torsion=gamma,
                                                       num_edges=8)
    lp = decide(wrench_matrix(p, n, friction=mu, torsion=gamma, num_edges=8))
    np.testing.assert_array_equal(lin_closure[lin_decided], lp[lin_decided])
    if gamma < 0.1:  # small torsion: the line test decides almost every grasp
        assert decided.mean() > 0.95 and lin_decided.mean() > 0.95


def test_two_soft_finger_line_test_is_not_necessary_for_large_torsion():
    # Torsion can balance a squeeze pair tilted off the line: closure with the line
    # outside a cone. The theorem leaves such grasps undecided rather than calling them
    # not closure.
    rng = np.random.default_rng(6)
    p, n, mu = _two_soft(rng, 100)  # 2 such grasps among these 100
    gamma = 0.5
    closure, decided = two_soft_finger_closure(p, n, friction=mu, torsion=gamma)
    exact = exact_cone_margin(p, n, friction=mu, torsion=gamma) > EXACT_CONE_MARGIN
    off_line_closure = exact & ~closure
    assert off_line_closure.any()
    assert not decided[off_line_closure].any()


def test_two_hard_contacts_are_never_closure():
    closure, decided = two_soft_finger_closure([[0, 0, 0], [1, 0, 0]], [[1, 0, 0], [-1, 0, 0]],
                                               friction=0.5, torsion=0.0)
    assert (closure, decided) == (False, True)


def test_inside_pyramid_matches_edge_hull():
    rng = np.random.default_rng(35)
    n = np.array([0.0, 0.0, 1.0])
    m, mu = 5, 0.7
    edges = cone_edges(n[None], np.array([mu]), m)[0]
    v = n + rng.uniform(-0.8, 0.8, size=(2000, 3)) * [1, 1, 0]
    inside = inside_pyramid(v, np.broadcast_to(n, v.shape), np.full(len(v), mu), m)
    # A point of the section plane is inside the polygon iff it is left of every edge.
    a, b = edges[:, :2], np.roll(edges[:, :2], -1, axis=0)
    cross = ((b - a)[None, :, 0] * (v[:, None, 1] - a[None, :, 1])
             - (b - a)[None, :, 1] * (v[:, None, 0] - a[None, :, 0]))
    np.testing.assert_array_equal(inside, np.all(cross > 0, axis=1))


@pytest.mark.parametrize(("func", "kwargs", "name"), [
    (nguyen_closure, dict(points=np.zeros((3, 2)), normals=np.ones((3, 2)), friction=0.5),
     "points"),
    (nguyen_closure, dict(points=np.zeros((2, 2)), normals=np.ones((2, 2)), friction=-1.0),
     "friction"),
    (li_closure, dict(points=np.zeros((3, 3)), normals=np.zeros((3, 3)), friction=0.5),
     "normals"),
    (li_closure, dict(points=np.zeros((3, 3)), normals=np.ones((3, 3)), friction=[1, 2]),
     "friction"),
    (two_soft_finger_closure, dict(points=np.zeros((2, 3)), normals=np.ones((2, 3)),
                                   friction=0.5, torsion=-0.1), "torsion"),
    (two_soft_finger_closure, dict(points=np.zeros((2, 3)), normals=np.ones((2, 3)),
                                   friction=0.5, torsion=0.1, num_edges=2), "num_edges"),
])
def test_bad_input_raises_naming_the_parameter(func, kwargs, name):
    with pytest.raises(ValueError, match=name):
        func(**kwargs)
