"""wrench_resistance: the frictionless squeeze, proportionality, SOCP >= LP, validation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.statics.resistance import default_directions, wrench_resistance

RADIUS = 0.03
MASS, G = 0.5, 9.81
SQUEEZE = np.array([[RADIUS, 0, 0], [-RADIUS, 0, 0]])  # two fingers on a sphere, axis x
INWARD = -SQUEEZE / RADIUS


@pytest.mark.parametrize("method", ["lp", "socp"])
def test_frictionless_squeeze_holds_nothing_across_the_axis(method):
    # a frictionless finger pushes along its normal only, and both normals lie on the x
    # axis: no force along y or z can be balanced
    for d in ([0, 0, 1], [0, 1, 0], [1, 0, 1]):
        got = wrench_resistance(SQUEEZE, INWARD, friction=0.0, max_force=10.0, mass=MASS,
                                directions=[d], method=method)
        assert got == 0.0
    assert wrench_resistance(SQUEEZE, INWARD, friction=0.0, max_force=10.0, mass=MASS,
                             method=method) == 0.0  # the default set has such directions


@pytest.mark.parametrize("method", ["lp", "socp"])
def test_frictionless_squeeze_along_the_axis_is_carried_by_the_lower_finger(method):
    # weight along -x: the finger at -x pushes +x with f = alpha m g <= max_force, the
    # other pushes 0, so alpha = max_force / (m g) exactly, for either sign
    got = wrench_resistance(SQUEEZE, INWARD, friction=0.0, max_force=10.0, mass=MASS,
                            directions=[[1, 0, 0], [-1, 0, 0]], method=method)
    assert got == pytest.approx(10.0 / (MASS * G), rel=1e-6)


@pytest.mark.parametrize("method", ["lp", "socp"])
def test_friction_lets_the_squeeze_hold_its_weight_across_the_axis(method):
    # weight along z: each finger's friction is at most mu f_n <= mu max_force, so
    # alpha m g = 2 mu max_force; on the pyramid (8 edges, one along +-z) the same
    got = wrench_resistance(SQUEEZE, INWARD, friction=0.5, max_force=10.0, mass=MASS,
                            directions=[[0, 0, -1]], method=method)
    assert got == pytest.approx(2 * 0.5 * 10.0 / (MASS * G), rel=1e-6)


def test_grows_in_proportion_to_max_force_and_falls_with_mass():
    rng = np.random.default_rng(2)
    p = rng.normal(size=(3, 3))
    p = RADIUS * p / np.linalg.norm(p, axis=1, keepdims=True)
    base = wrench_resistance(p, -p, friction=0.6, max_force=5.0, mass=MASS, torsion=0.005)
    assert base > 0
    doubled = wrench_resistance(p, -p, friction=0.6, max_force=10.0, mass=MASS, torsion=0.005)
    heavier = wrench_resistance(p, -p, friction=0.6, max_force=5.0, mass=2 * MASS,
                                torsion=0.005)
    assert doubled == pytest.approx(2 * base, rel=1e-9)
    assert heavier == pytest.approx(base / 2, rel=1e-9)


def _check_socp_not_below_lp(seed, contacts, torsion):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(contacts, 3))
    p = RADIUS * p / np.linalg.norm(p, axis=1, keepdims=True)
    normals = -p / RADIUS + 0.3 * rng.normal(size=p.shape)
    kw = dict(friction=rng.uniform(0.2, 1.0, contacts), max_force=10.0, mass=MASS,
              torsion=torsion)
    lp = wrench_resistance(p, normals, **kw, method="lp")
    socp = wrench_resistance(p, normals, **kw, method="socp")
    assert socp >= lp * (1 - 1e-6) - 1e-9
    return lp


@pytest.mark.slow  # an LP and an SOCP a draw
@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), contacts=st.integers(2, 4),
       torsion=st.sampled_from([0.0, 0.004]))
def test_socp_is_never_below_the_lp(seed, contacts, torsion):
    _check_socp_not_below_lp(seed, contacts, torsion)


@pytest.mark.parametrize(("seed", "contacts", "torsion"), [(2, 2, 0.004), (0, 4, 0.0)])
def test_socp_is_never_below_the_lp_on_grasps_that_resist(seed, contacts, torsion):
    assert _check_socp_not_below_lp(seed, contacts, torsion) > 0


def test_batched_equals_one_by_one_and_task_wrenches():
    rng = np.random.default_rng(5)
    p = rng.normal(size=(4, 2, 3))
    p = RADIUS * p / np.linalg.norm(p, axis=-1, keepdims=True)
    got = wrench_resistance(p, -p, friction=0.5, max_force=10.0, mass=MASS, torsion=0.004)
    for k in range(4):
        one = wrench_resistance(p[k], -p[k], friction=0.5, max_force=10.0, mass=MASS,
                                torsion=0.004)
        assert got[k] == pytest.approx(one, rel=1e-9)
    # a weight given as task wrenches is the same problem
    tasks = np.zeros((26, 6))
    tasks[:, :3] = MASS * G * default_directions()
    again = wrench_resistance(p, -p, friction=0.5, max_force=10.0, wrenches=tasks,
                              torsion=0.004)
    np.testing.assert_allclose(again, got, rtol=1e-9)


def test_default_directions_are_26_unit_vectors_axes_first():
    d = default_directions()
    assert d.shape == (26, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.all(np.abs(d[:6]).max(axis=1) == 1.0)


def test_bad_input_names_the_parameter():
    kw = dict(friction=0.5, max_force=10.0, mass=MASS)
    with pytest.raises(ValueError, match="max_force"):
        wrench_resistance(SQUEEZE, INWARD, **{**kw, "max_force": 0.0})
    with pytest.raises(ValueError, match="mass"):
        wrench_resistance(SQUEEZE, INWARD, friction=0.5, max_force=10.0)
    with pytest.raises(ValueError, match="directions"):
        wrench_resistance(SQUEEZE, INWARD, **kw, directions=[[0, 0, 0]])
    with pytest.raises(ValueError, match="not both"):
        wrench_resistance(SQUEEZE, INWARD, **kw, directions=[[0, 0, 1]],
                          wrenches=np.ones((1, 6)))
    with pytest.raises(ValueError, match="method"):
        wrench_resistance(SQUEEZE, INWARD, **kw, method="qp")
    with pytest.raises(ValueError, match="friction"):
        wrench_resistance(SQUEEZE, INWARD, **{**kw, "friction": -1.0})


def _per_direction_reference(p, normals, friction, torsion, fmax, tasks):
    """min over tasks of one scipy linprog per task: max alpha, W y + alpha w_k = 0."""
    from scipy.optimize import linprog

    from meshgrasp.statics.wrench import wrench_matrix

    W = wrench_matrix(p, normals, friction=friction, num_edges=8, torsion=torsion,
                      characteristic_length=1.0)
    d, K = W.shape
    n = len(p)
    sums = np.zeros((n, K + 1))
    sums[np.repeat(np.arange(n), K // n), np.arange(K)] = 1.0
    best = np.inf
    for w in tasks:
        c = np.zeros(K + 1)
        c[-1] = -1.0
        res = linprog(c, A_ub=sums, b_ub=np.full(n, fmax), A_eq=np.c_[W, w],
                      b_eq=np.zeros(d), bounds=[(0, None)] * (K + 1), method="highs")
        assert res.status == 0
        best = min(best, -res.fun)
    return best


def _check_shared_alpha(seed, contacts, torsion, antipodal):
    """The shared-alpha LP's value against one scipy LP per direction, for one draw."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(contacts, 3))
    p = RADIUS * p / np.linalg.norm(p, axis=1, keepdims=True)
    if antipodal:  # the sampler's case: two nearly opposite fingers
        p[1] = -p[0] + 0.002 * rng.normal(size=3)
    normals = -p / RADIUS + 0.2 * rng.normal(size=p.shape)
    mu = rng.uniform(0.1, 1.0, contacts)
    dirs = rng.normal(size=(int(rng.integers(1, 30)), 3))
    got = wrench_resistance(p, normals, friction=mu, max_force=10.0, mass=MASS,
                            torsion=torsion, directions=dirs)
    tasks = np.zeros((len(dirs), 6))
    tasks[:, :3] = MASS * G * dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    ref = _per_direction_reference(p, normals, mu, torsion, 10.0, tasks)
    assert got == pytest.approx(ref, rel=1e-6, abs=1e-9)
    return got


@pytest.mark.slow  # one scipy LP per direction, up to 29 a draw: 0.7 s for the 15 draws
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), contacts=st.integers(2, 4),
       torsion=st.sampled_from([0.0, 0.004]), antipodal=st.booleans())
def test_shared_alpha_lp_equals_the_minimum_of_per_direction_lps(seed, contacts, torsion,
                                                                   antipodal):
    _check_shared_alpha(seed, contacts, torsion, antipodal)


@pytest.mark.parametrize(("seed", "contacts", "torsion", "antipodal"),
                         [(100, 2, 0.004, True), (102, 3, 0.0, False)])
def test_shared_alpha_lp_equals_the_per_direction_lps_on_grasps_that_resist(
        seed, contacts, torsion, antipodal):
    # the quick run's draws: two soft fingers nearly opposite (4 directions) and three
    # point contacts (20 directions), both resisting (most random draws score 0)
    assert _check_shared_alpha(seed, contacts, torsion, antipodal) > 0
