"""Extreme and malformed statics input: a right answer or a ValueError naming the
parameter (issue 8, statics validation)."""

import numpy as np
import pytest

from meshgrasp.statics.closure import METHODS, closure_margin, is_force_closure
from meshgrasp.statics.closure_exact import exact_cone_margin, is_force_closure_exact
from meshgrasp.statics.quality import (
    closure_and_epsilon,
    epsilon_quality,
    hull_distance,
    volume_quality,
)
from meshgrasp.statics.theorems import li_closure, nguyen_closure
from meshgrasp.statics.wrench import wrench_matrix


def _closure_grasp():
    rng = np.random.default_rng(42)
    while True:
        p = rng.normal(size=(4, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        n = -p + 0.3 * rng.normal(size=p.shape)
        W = wrench_matrix(0.05 * p, n, friction=0.7, num_edges=6, characteristic_length=0.05)
        if closure_margin(W) > 1e-3:
            return 0.05 * p, n, W


# ------------------------------------------------------------------- wrench inputs

@pytest.mark.parametrize("length", [1e160, 1e300, 1.0, 1e-150, 1e-300])
def test_normals_of_any_length_give_the_unit_normal_wrench(length):
    # Normals longer than ~1e154 overflowed |n| to inf, hence a zero normal and a wrong W
    # (only a RuntimeWarning); the direction is all that matters.
    p, n, W = _closure_grasp()
    n_unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    got = wrench_matrix(p, n_unit * length, friction=0.7, num_edges=6,
                        characteristic_length=0.05)
    np.testing.assert_allclose(got, W, rtol=1e-13, atol=1e-15)
    assert is_force_closure_exact(p, n_unit * length, friction=0.7)


@pytest.mark.parametrize("normal", [[0.0, 0.0, 0.0], [0.0, 5e-324, 0.0]])
def test_a_zero_or_subnormal_normal_is_rejected(normal):
    with pytest.raises(ValueError, match="normals"):
        wrench_matrix([[0.0, 0, 0]], [normal], friction=0.5)


@pytest.mark.parametrize("rho", [1e-310, 5e-324])
def test_a_subnormal_characteristic_length_is_rejected(rho):
    # rho = 1e-310 gave inf in W.
    with pytest.raises(ValueError, match="characteristic_length"):
        wrench_matrix([[0.01, 0, 0]], [[0, 0, 1.0]], friction=0.5, characteristic_length=rho)


def test_torques_that_overflow_name_the_characteristic_length():
    with pytest.raises(ValueError, match="characteristic_length"):
        wrench_matrix([[1e10, 0, 0]], [[0, 0, 1.0]], friction=0.5, characteristic_length=1e-300)


def test_a_tiny_normal_length_scale_still_works():
    p, n, W = _closure_grasp()
    got = wrench_matrix(p * 1e-200, n, friction=0.7, num_edges=6,
                        characteristic_length=0.05 * 1e-200)
    np.testing.assert_allclose(got, W, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", ["points", "normals", "friction", "center",
                                  "characteristic_length"])
def test_complex_input_is_rejected_naming_the_parameter(name):
    # complex values were silently truncated to their real parts
    kwargs = dict(points=np.zeros((2, 3)), normals=np.ones((2, 3)), friction=0.5,
                  center=np.zeros(3), characteristic_length=1.0)
    kwargs[name] = np.asarray(kwargs[name]) + 1j
    with pytest.raises(ValueError, match=f"{name} must be real"):
        wrench_matrix(**kwargs)


def test_complex_wrench_matrix_is_rejected():
    W = _closure_grasp()[2]
    for func in (is_force_closure, epsilon_quality, volume_quality, closure_margin):
        with pytest.raises(ValueError, match="W must be real"):
            func(W + 0j)
    with pytest.raises(ValueError, match="points must be real"):
        nguyen_closure(np.zeros((2, 2)) + 1j, np.ones((2, 2)), friction=0.5)


# --------------------------------------------------------------- wrench matrices

def test_empty_wrench_set_scores_minus_infinity_signed():
    # epsilon_quality(np.zeros((6, 0)), signed=True) raised ZeroDivisionError; the
    # distance from the origin to an empty hull is infinite.
    assert epsilon_quality(np.zeros((6, 0))) == 0.0
    assert epsilon_quality(np.zeros((6, 0)), signed=True) == -np.inf
    assert hull_distance(np.zeros((6, 0))) == np.inf
    assert not is_force_closure(np.zeros((6, 0)))
    np.testing.assert_array_equal(epsilon_quality(np.zeros((3, 6, 0)), signed=True),
                                  [-np.inf] * 3)


def test_one_row_wrench_matrix_has_an_interval_hull():
    # A one-row W gave NaN (qhull has no 1-D hulls): conv is the interval [min, max].
    W = np.array([[2.0, -0.5, 1.0]])
    assert is_force_closure(W)
    assert epsilon_quality(W) == 0.5
    assert volume_quality(W) == 2.5
    off = np.array([[2.0, 0.5, 1.0]])
    assert not is_force_closure(off)
    assert epsilon_quality(off) == 0.0
    assert epsilon_quality(off, signed=True) == -0.5
    assert hull_distance(np.array([[-3.0, -1.0]])) == 1.0
    np.testing.assert_array_equal(closure_and_epsilon(np.stack([W, off]))[1], [0.5, 0.0])


@pytest.mark.parametrize("signed", ["yes", 1, 0, None, np.array([True])])
def test_signed_must_be_a_bool(signed):
    with pytest.raises(ValueError, match="signed"):
        epsilon_quality(_closure_grasp()[2], signed=signed)


def test_numpy_bool_is_a_bool():
    W = _closure_grasp()[2]
    assert epsilon_quality(W, signed=np.True_) == epsilon_quality(W)


@pytest.mark.parametrize("scale", [1e-300, 1e-100, 1e-9, 1e9, 1e100, 1e300])
def test_scaled_wrench_matrix_scales_epsilon_and_keeps_the_verdict(scale):
    # W * 1e-9 read as rank-deficient (absolute rank tolerance); W * 1e100 gave NaN.
    W = _closure_grasp()[2]
    eps = epsilon_quality(W)
    for method in METHODS:
        assert is_force_closure(scale * W, method=method)
    assert closure_margin(scale * W) == pytest.approx(closure_margin(W), rel=1e-9)
    assert epsilon_quality(scale * W) == pytest.approx(scale * eps, rel=1e-9)
    off = W.copy()
    off[0] += 3.0  # every force pushes along +x: not closure, the origin well outside
    dist = hull_distance(off)
    assert dist > 0.1
    assert hull_distance(scale * off) == pytest.approx(scale * dist, rel=1e-9)
    assert epsilon_quality(scale * off, signed=True) == pytest.approx(-scale * dist, rel=1e-9)


@pytest.mark.parametrize("scale", [1e-100, 1e-9, 1e9, 1e40])
def test_scaled_volume_scales_by_the_power_d(scale):
    W = _closure_grasp()[2]
    assert volume_quality(scale * W) == pytest.approx(scale**6 * volume_quality(W), rel=1e-9)


def test_exact_and_theorem_verdicts_survive_extreme_object_scales():
    p, n, _ = _closure_grasp()
    base = exact_cone_margin(p, n, friction=0.7)
    for scale in (1e-12, 1e12):
        assert exact_cone_margin(scale * p, n, friction=0.7) == pytest.approx(base, abs=1e-9)
    # a 2 mm pinch scaled down to 2e-15 m was "coincident contacts" (absolute tolerance)
    pair, squeeze = np.array([[-1e-3, 0.0], [1e-3, 0.0]]), np.array([[1.0, 0.1], [-1.0, 0.0]])
    for scale in (1e-12, 1.0, 1e12):
        assert nguyen_closure(scale * pair, squeeze, friction=0.3)
    tri = 1e-3 * np.array([[1.0, 0.0, 0.0], [-0.5, 0.8, 0.0], [-0.5, -0.8, 0.0]])
    inward = -tri / np.linalg.norm(tri, axis=1, keepdims=True)
    for scale in (1e-12, 1.0, 1e12):
        assert li_closure(scale * tri, inward, friction=0.5)


@pytest.mark.slow
@pytest.mark.parametrize("scale", [1e-300, 1e-9, 1e100, 1e200, 1e300])
def test_a_scaled_batch_scales_every_score(scale):
    # W * 1e100 gave NaN epsilon for some grasps and NaN volume for most; from 1e200 on,
    # overflow warnings, a LAPACK error printed and LinAlgError in the signed epsilon.
    rng = np.random.default_rng(0)
    p = rng.normal(size=(60, 4, 3))
    W = wrench_matrix(p, -p + 0.5 * rng.normal(size=p.shape), friction=0.6, num_edges=4)
    eps, signed, vol = (epsilon_quality(W), epsilon_quality(W, signed=True),
                        volume_quality(W))
    assert 0 < (eps > 0).sum() < 60
    np.testing.assert_allclose(epsilon_quality(scale * W), scale * eps, rtol=1e-9)
    np.testing.assert_allclose(epsilon_quality(scale * W, signed=True), scale * signed,
                               rtol=1e-9)
    with np.errstate(over="ignore", under="ignore"):
        expected = vol * np.float64(scale) ** 6
    np.testing.assert_allclose(volume_quality(scale * W), expected, rtol=1e-9)


# ------------------------------------------------ empty and ragged batches (issue 24)

def _empty_calls():
    from meshgrasp.statics import (
        closure_and_epsilon,
        linf_epsilon,
        linf_epsilon_direct,
        pair_closure_and_epsilon,
        triple_closure_and_epsilon,
        two_soft_finger_closure,
        volume_quality,
        wrench_resistance,
    )

    def contacts(n, d=3):
        return np.zeros((0, n, d)), np.zeros((0, n, d))

    W = np.zeros((0, 6, 16))
    return {
        "is_force_closure": lambda: is_force_closure(W),
        "closure_margin": lambda: closure_margin(W),
        "epsilon_quality": lambda: epsilon_quality(W),
        "epsilon_quality_signed": lambda: epsilon_quality(W, signed=True),
        "closure_and_epsilon": lambda: closure_and_epsilon(W)[1],
        "volume_quality": lambda: volume_quality(W),
        "linf_epsilon": lambda: linf_epsilon(W, 2).lower,
        "linf_epsilon_direct": lambda: linf_epsilon_direct(W, 2),
        "is_force_closure_exact": lambda: is_force_closure_exact(*contacts(3), friction=0.5),
        "exact_cone_margin": lambda: exact_cone_margin(*contacts(3), friction=0.5),
        "pair_closure_and_epsilon": lambda: pair_closure_and_epsilon(
            *contacts(2), friction=0.5, torsion=0.01)[1],
        "triple_closure_and_epsilon": lambda: triple_closure_and_epsilon(
            *contacts(3), friction=0.5)[1],
        "two_soft_finger_closure": lambda: two_soft_finger_closure(
            *contacts(2), friction=0.5, torsion=0.01)[0],
        "nguyen_closure": lambda: nguyen_closure(*contacts(2, 2), friction=0.5),
        "li_closure": lambda: li_closure(*contacts(3), friction=0.5),
        "wrench_resistance": lambda: wrench_resistance(*contacts(2), friction=0.5,
                                                       max_force=1.0, mass=1.0),
    }


@pytest.mark.parametrize("name", sorted(_empty_calls()))
def test_empty_batches_give_empty_results(name):
    out = np.asarray(_empty_calls()[name]())
    assert out.shape == (0,)


def test_wrench_matrix_of_an_empty_batch_has_the_columns_of_a_full_one():
    # the columns follow num_edges, friction and torsion, as for any batch
    for kw, K in ((dict(friction=0.5), 3 * 8), (dict(friction=0.5, torsion=0.01), 3 * 16),
                  (dict(), 3)):
        W = wrench_matrix(np.zeros((0, 3, 3)), np.zeros((0, 3, 3)), **kw)
        assert W.shape == (0, 6, K)
        full = wrench_matrix(np.ones((1, 3, 3)), np.ones((1, 3, 3)), **kw)
        assert full.shape[1:] == W.shape[1:]


@pytest.mark.parametrize("call, name", [
    (lambda rag: wrench_matrix(rag, rag, friction=0.5), "points"),
    (lambda rag: wrench_matrix(np.zeros((2, 3)), np.eye(3)[:2], friction=[[0.5], [0.5, 0.2]]),
     "friction"),
    (lambda rag: is_force_closure_exact(rag, rag, friction=0.5), "points"),
    (lambda rag: is_force_closure([[1.0, 2.0], [3.0]]), "W"),
    (lambda rag: epsilon_quality([[1.0, 2.0], [3.0]]), "W"),
])
def test_ragged_input_is_refused_by_name(call, name):
    rag = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]]]
    with pytest.raises(ValueError, match=rf"^{name} must be a rectangular array") as info:
        call(rag)
    assert "inhomogeneous" not in str(info.value)


# ----------------------------------------------- friction and torsion bounds (issue 24)

def test_readme_grasps_stay_closure_up_to_the_friction_bound():
    from meshgrasp.statics.wrench import MAX_FRICTION

    three = (np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]]),
             np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]]), 0.0)
    soft = (np.array([[0.0, 0.03, 0], [0.0, -0.03, 0]]),
            np.array([[0.0, -1.0, 0], [0.0, 1.0, 0]]), 0.002)
    kw = dict(center=np.zeros(3), characteristic_length=0.0866)
    for points, normals, gamma in (three, soft):
        for mu in (0.5, 10.0, MAX_FRICTION):
            W = wrench_matrix(points, normals, friction=mu, torsion=gamma, **kw)
            assert is_force_closure(W)
            assert is_force_closure_exact(points, normals, friction=mu, torsion=gamma, **kw)
            assert epsilon_quality(W) > 0


@pytest.mark.parametrize("mu", [1.0001e3, 1e10, 1e300])
def test_friction_above_the_bound_is_refused_by_name(mu):
    points, normals = np.zeros((2, 3)), np.array([[1.0, 0, 0], [-1, 0, 0]])
    with pytest.raises(ValueError, match=r"^friction must be at most 1000"):
        wrench_matrix(points, normals, friction=mu, characteristic_length=0.0866)
    with pytest.raises(ValueError, match=r"^friction must be at most 1000"):
        is_force_closure_exact(points, normals, friction=[0.5, mu])


@pytest.mark.parametrize("gamma", [86_601.0, 1e10, 1e300])
def test_torsion_above_the_bound_is_refused_by_name(gamma):
    points, normals = np.zeros((2, 3)), np.array([[1.0, 0, 0], [-1, 0, 0]])
    with pytest.raises(ValueError, match=r"^torsion must be at most 1,000,000 x "
                                         r"characteristic_length .*86600 m here"):
        wrench_matrix(points, normals, friction=0.5, torsion=gamma,
                      characteristic_length=0.0866)
    wrench_matrix(points, normals, friction=0.5, torsion=86_599.0, characteristic_length=0.0866)


def test_two_soft_fingers_stay_closure_up_to_the_torsion_bound():
    """The README's two soft fingers (+-0.03 m) keep closure, exact and linearized, from
    the pad torsion to MAX_TORSION_RATIO x the characteristic length."""
    from meshgrasp.statics.wrench import MAX_FRICTION, MAX_TORSION_RATIO

    points = np.array([[0.0, 0.03, 0], [0.0, -0.03, 0]])
    normals = np.array([[0.0, -1.0, 0], [0.0, 1.0, 0]])
    kw = dict(center=np.zeros(3), characteristic_length=0.0866)
    for gamma in (0.002, 1.0, 1e3, 0.9999 * MAX_TORSION_RATIO * 0.0866):
        for mu in (0.5, MAX_FRICTION):
            W = wrench_matrix(points, normals, friction=mu, torsion=gamma, **kw)
            assert is_force_closure(W)
            assert is_force_closure_exact(points, normals, friction=mu, torsion=gamma, **kw)
            assert epsilon_quality(W) > 0


def test_the_pad_torsion_on_a_micrometre_object_is_accepted():
    """A mesh in the wrong units, micrometres across, still samples with the gripper's
    default torsion (the mesh fuzz found it refused at a bound of 1e3)."""
    wrench_matrix(np.array([[0.0, 7e-7, 0], [0.0, -7e-7, 0]]),
                  np.array([[0.0, -1.0, 0], [0.0, 1.0, 0]]), friction=0.5, torsion=0.00175,
                  characteristic_length=1.417e-6)


def test_a_friction_of_the_wrong_shape_names_each_shape_it_takes_once():
    """One grasp takes one shape, (n,): the message said '(3,) or (3,)' (audit A8)."""
    points, normals = np.zeros((3, 3)), np.tile([0.0, 0, 1], (3, 1))
    with pytest.raises(ValueError, match=r"have shape \(3,\), got shape \(2,\)$"):
        wrench_matrix(points, normals, friction=[0.5, 0.5])
    with pytest.raises(ValueError, match=r"have shape \(3,\) or \(2, 3\), got shape \(2,\)$"):
        wrench_matrix(np.stack([points] * 2), np.stack([normals] * 2), friction=[0.5, 0.5])
