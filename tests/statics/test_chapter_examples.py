"""The worked examples of chapter 3 (grasp statics), built as the chapter builds them."""

import numpy as np
import pytest
from scipy.optimize import linprog

from meshgrasp.statics._certify import decide
from meshgrasp.statics.closure import METHODS, is_force_closure, reduced_row_echelon
from meshgrasp.statics.wrench import wrench_matrix


def _rectangle(l1, l2, l3, l4, w=3.0, h=2.0):
    """Fig. 3.4: four frictionless contacts on a rectangle, eq. 3.7's forces."""
    points = [[l1, h], [w, l2], [l3, -h], [-w, l4]]
    normals = [[0, -1], [-1, 0], [0, 1], [1, 0]]
    return wrench_matrix(points, normals)


def test_rectangle_builds_eq_3_10():
    l1, l2, l3, l4 = 0.5, 0.7, 1.1, 0.2
    expected = np.array([[0, -1, 0, 1], [-1, 0, 1, 0], [-l1, l2, l3, -l4]])
    np.testing.assert_allclose(_rectangle(l1, l2, l3, l4), expected, atol=1e-15)


@pytest.mark.parametrize(("offsets", "closure"), [
    ((1.0, 1.0, 1.0, 1.0), False),  # l3 - l1 = l2 - l4 = 0: positive null x, but rank 2
    ((1.0, 1.0, 2.0, 2.0), True),   # l3 - l1 = 1, l2 - l4 = -1: opposite signs
    ((1.0, 2.0, 2.0, 1.0), False),  # all positive, yet NOT closure (see below)
    ((2.0, 1.0, 1.0, 2.0), False),
    ((1.0, 1.0, 1.0, 2.0), False),  # one difference zero, the other not
])
def test_rectangle_closure_follows_the_null_space_not_the_text(offsets, closure):
    # The chapter says "if the offsets l1..l4 are all positive ... the origin does indeed
    # lie in [the tetrahedron's] interior". The matrix disagrees: W x = 0 forces x4 = x2,
    # x3 = x1 and x1 (l3 - l1) + x2 (l2 - l4) = 0, so a strictly positive x exists only
    # when (l3 - l1) and (l2 - l4) have opposite signs or are both zero; and when both are
    # zero the moment row is (row 2 - row 1), rank 2: every contact line passes through
    # (l1, l4) and no moment about it is resisted. So closure iff the signs are opposite.
    # l = (1, 2, 2, 1) is positive and not closure: one sense of pure moment is unresisted.
    W = _rectangle(*offsets)
    for method in METHODS:
        assert is_force_closure(W, method=method) is closure


def test_rectangle_rule_on_random_offsets():
    rng = np.random.default_rng(20)
    ls = rng.uniform(0.1, 2.0, size=(300, 4))
    W = np.stack([_rectangle(*offsets) for offsets in ls])
    a, b = ls[:, 2] - ls[:, 0], ls[:, 1] - ls[:, 3]
    np.testing.assert_array_equal(is_force_closure(W), a * b < 0)


def test_rectangle_with_zero_offsets_is_eq_3_13_and_not_closure():
    W = _rectangle(0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(W, [[0, -1, 0, 1], [-1, 0, 1, 0], [0, 0, 0, 0]], atol=1e-15)
    assert np.linalg.matrix_rank(W) == 2
    assert not any(is_force_closure(W, method=m) for m in METHODS)


def test_l_shape_eq_3_20_reduces_to_eq_3_22_and_closes():
    L = 2.5
    # Fig. 3.7: two contacts at the inner corner (forces -x and -y), one pushing +x at
    # height L, one pushing +y at distance L.
    W = wrench_matrix([[0, 0], [0, 0], [-1.0, L], [L, -1.0]],
                      [[-1, 0], [0, -1], [1, 0], [0, 1]])
    np.testing.assert_allclose(W, [[-1, 0, 1, 0], [0, -1, 0, 1], [0, 0, -L, L]], atol=1e-15)
    R, pivots = reduced_row_echelon(W)
    np.testing.assert_allclose(R, [[1, 0, 0, -1], [0, 1, 0, -1], [0, 0, 1, -1]], atol=1e-15)
    assert pivots == [0, 1, 2]
    assert all(is_force_closure(W, method=m) for m in METHODS)


def test_planar_two_contact_grasp_eq_3_36():
    for mu in (0.1, 0.5, 1.0):
        W = wrench_matrix([[-1.0, 0], [1.0, 0]], [[1, 0], [-1, 0]], friction=mu)
        assert all(is_force_closure(W, method=m) for m in METHODS)
    frictionless = wrench_matrix([[-1.0, 0], [1.0, 0]], [[1, 0], [-1, 0]])
    assert not is_force_closure(frictionless)


def test_planar_frictionless_needs_four_contacts():
    rng = np.random.default_rng(21)
    p = rng.normal(size=(2000, 3, 2))
    W = wrench_matrix(p, rng.normal(size=(2000, 3, 2)))
    assert not decide(W).any()  # three never close
    assert is_force_closure(_rectangle(1, 1, 2, 2))  # four can


def _box_contacts(rng, b, n):
    """Frictionless contacts on the faces of the cube [-1, 1]^3, inward normals."""
    face = rng.integers(0, 6, size=(b, n))
    axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
    p = rng.uniform(-1, 1, size=(b, n, 3))
    np.put_along_axis(p, axis[..., None], sign[..., None], axis=-1)
    normals = np.zeros((b, n, 3))
    np.put_along_axis(normals, axis[..., None], -sign[..., None], axis=-1)
    return p, normals


def test_seven_frictionless_contacts_close_a_box_and_six_never_do():
    rng = np.random.default_rng(22)
    p, n = _box_contacts(rng, 600, 7)  # 2 of them close (13 in 3,000)
    verdict = decide(wrench_matrix(p, n))
    assert verdict.any()
    k = int(np.flatnonzero(verdict)[0])
    W = wrench_matrix(p[k], n[k])
    assert all(is_force_closure(W, method=m) for m in METHODS)
    for drop in range(7):  # seven is minimal: every six of them fail
        assert not is_force_closure(np.delete(W, drop, axis=1))
    p6, n6 = _box_contacts(rng, 3000, 6)
    assert not decide(wrench_matrix(p6, n6)).any()
    p6 = rng.normal(size=(1000, 6, 3))
    assert not decide(wrench_matrix(p6, rng.normal(size=p6.shape))).any()


def _form_closure(W):
    """Section 3.2.5: only v = 0 satisfies a_i . v >= 0 for every column a_i.

    Independent of the closure module: for each coordinate k, maximize +/- v_k over
    {A^T v >= 0, |v|_inf <= 1} with scipy's linprog; form closure iff every optimum is 0.
    """
    d, K = W.shape
    for k in range(d):
        for sign in (1.0, -1.0):
            c = np.zeros(d)
            c[k] = -sign
            res = linprog(c, A_ub=-W.T, b_ub=np.zeros(K), bounds=[(-1, 1)] * d,
                          method="highs")
            if -res.fun > 1e-9:
                return False
    return True


@pytest.mark.slow
def test_form_closure_equals_force_closure_for_frictionless_contacts():
    rng = np.random.default_rng(23)
    planar = wrench_matrix(rng.normal(size=(120, 5, 2)), rng.normal(size=(120, 5, 2)))
    p, n = _box_contacts(rng, 60, 9)
    spatial = wrench_matrix(p, n)
    for W in (planar, spatial):
        force = decide(W)
        form = np.array([_form_closure(w) for w in W])
        assert 0 < force.sum() < len(force)  # both answers occur
        np.testing.assert_array_equal(force, form)
