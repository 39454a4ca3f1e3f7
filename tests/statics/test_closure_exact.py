"""is_force_closure_exact against the linearized test (issue 8, statics).

The linearized pyramids are inscribed in the true cones, so linearized closure implies
exact closure, whatever the characteristic length; and the exact verdict, like s*, does
not depend on the characteristic length or on the torque reference point at all.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshgrasp.statics.closure import closure_margin, is_force_closure
from meshgrasp.statics.closure_exact import (
    FALLBACK_EDGES,
    exact_cone_margin,
    is_force_closure_exact,
)
from meshgrasp.statics.wrench import wrench_matrix

LENGTHS = (1e-3, 0.01, 0.05, 1.0, 100.0)


def _near_line(rng, k=5, offset=1e-7, rho=0.05):
    """``k`` contacts within ``offset * rho`` of the x axis, normals across it."""
    p = np.c_[rng.uniform(-0.05, 0.05, k), np.zeros((k, 2))]
    p += offset * rho * rng.normal(size=(k, 3))
    angle = rng.uniform(0, 2 * np.pi, k)
    n = np.c_[0.3 * rng.normal(size=k), np.cos(angle), np.sin(angle)]
    return p, n


def _near_line_closures(count, seed=5, rho=0.05):
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        p, n = _near_line(rng, rho=rho)
        if is_force_closure(wrench_matrix(p, n, friction=0.8, characteristic_length=rho)):
            found.append((p, n))
    return found


def test_five_contacts_near_a_line_close_exactly_when_they_close_linearized():
    # Issue 8: the linearized test said closure (margins 2e-3..4e-3, confirmed in exact
    # arithmetic) while is_force_closure_exact said not, and its verdict changed with
    # characteristic_length. The example sets here include such ones (old code: False
    # for the second set at rho = 0.05 and for most at rho = 1).
    for p, n in _near_line_closures(6):
        W = wrench_matrix(p, n, friction=0.8, characteristic_length=0.05)
        t = closure_margin(W)
        assert t > 1e-4
        for rho in LENGTHS:
            assert is_force_closure_exact(p, n, friction=0.8, characteristic_length=rho)
        # s* >= (columns per contact) t*: the pyramid's certificate is an exact one
        assert exact_cone_margin(p, n, friction=0.8) >= 8 * t * (1 - 1e-6)


def test_exact_margin_does_not_depend_on_length_or_center():
    rng = np.random.default_rng(8)
    for _ in range(4):
        p, n = _near_line(rng)
        base = exact_cone_margin(p, n, friction=0.6, torsion=1e-3)
        for rho in LENGTHS:
            for c in ([0.0, 0.0, 0.0], [0.3, -2.0, 5.0]):
                assert exact_cone_margin(p, n, friction=0.6, torsion=1e-3, center=c,
                                         characteristic_length=rho) == base


def _random_contacts(rng, kind, k):
    if kind == "near_line":
        return _near_line(rng, k, offset=10.0 ** rng.uniform(-9, -5))
    if kind == "flat":  # a plate pinched from both sides, contacts in one plane
        p = np.c_[rng.uniform(-0.05, 0.05, (k, 2)), np.zeros(k)]
        n = np.c_[0.2 * rng.normal(size=(k, 2)), np.where(np.arange(k) % 2, 1.0, -1.0)]
        return p, n
    if kind == "duplicate":
        p = 0.05 * rng.normal(size=(k, 3))
        n = -p + 0.03 * rng.normal(size=p.shape)
        p[k // 2:], n[k // 2:] = p[0], n[0]
        return p, n
    p = rng.normal(size=(k, 3))
    p = 0.05 * p / np.linalg.norm(p, axis=1, keepdims=True)
    return p, -p + 0.03 * rng.normal(size=p.shape)


def _check_linearized_implies_exact(seed, k, kind, mu, m, gamma, rho):
    p, n = _random_contacts(np.random.default_rng(seed), kind, k)
    W = wrench_matrix(p, n, friction=mu, num_edges=m, torsion=gamma,
                      characteristic_length=rho)
    closure = is_force_closure(W)
    if closure:
        assert is_force_closure_exact(p, n, friction=mu, torsion=gamma,
                                      characteristic_length=rho)
    return closure


@pytest.mark.slow  # 40 draws, an LP and an SOCP each
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(2, 5),
       kind=st.sampled_from(["random", "near_line", "flat", "duplicate"]),
       mu=st.floats(0.0, 1.2), m=st.sampled_from([3, 4, 6, 8, 16]),
       gamma=st.sampled_from([0.0, 1e-4, 5e-3]), rho=st.sampled_from(LENGTHS))
def test_linearized_closure_implies_exact_closure(seed, k, kind, mu, m, gamma, rho):
    _check_linearized_implies_exact(seed, k, kind, mu, m, gamma, rho)


@pytest.mark.parametrize(("seed", "k", "kind", "m", "gamma", "mu"), [
    (2, 3, "random", 4, 0.0, 0.8), (0, 5, "near_line", 8, 1e-4, 0.8),
    (1, 4, "flat", 6, 5e-3, 0.8), (5, 4, "duplicate", 8, 5e-3, 1.0)])
def test_linearized_closure_implies_exact_closure_on_a_closure_grasp_of_each_kind(
        seed, k, kind, m, gamma, mu):
    assert _check_linearized_implies_exact(seed, k, kind, mu, m, gamma, 0.05)


def test_fallback_edges_contain_the_common_pyramids():
    # m-edge pyramids lie inside M-edge ones when m divides M (same tangent basis)
    for m in (3, 4, 5, 6, 8, 12, 16, 32, 64):
        assert any(M % m == 0 for M in FALLBACK_EDGES)


@pytest.mark.parametrize("mu", [1e-8, 1e-4])
def test_exact_closure_with_tiny_friction_needs_no_division_by_it(mu):
    # Frictionless contacts all round a ball close; tiny friction must not lose margin
    # (the certificate reads the cones in units of mu, so its error is not divided by mu).
    rng = np.random.default_rng(3)
    n = rng.normal(size=(12, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = -0.05 * n + rng.normal(scale=0.01, size=n.shape)
    assert is_force_closure(wrench_matrix(p, n, characteristic_length=0.05))
    s0 = exact_cone_margin(p, n, friction=0.0)
    assert s0 > 1e-3
    assert exact_cone_margin(p, n, friction=mu) >= s0 - 1e-9


def test_an_uncertified_socp_falls_back_to_the_inscribed_pyramids(monkeypatch):
    # Where the SOCP's forces prove nothing (here: forced), a certified LP optimum on the
    # inscribed pyramids is the proof; a grasp that is not closure gets none.
    import meshgrasp.statics.closure_exact as exact

    monkeypatch.setattr(exact, "_socp_margin", lambda *args: (-np.inf, 0.0))
    (p, n), = _near_line_closures(1)
    assert is_force_closure_exact(p, n, friction=0.8)
    assert exact_cone_margin(p, n, friction=0.8) > 0
    one_sided = np.tile([0.0, 0.0, 1.0], (4, 1))
    assert not is_force_closure_exact(np.random.default_rng(0).normal(size=(4, 3)),
                                      one_sided, friction=0.8)
    # a solver optimum clearly below zero refutes closure without the second proof
    monkeypatch.setattr(exact, "_socp_margin", lambda *args: (-np.inf, -1.0))
    assert not is_force_closure_exact(p, n, friction=0.8)


@pytest.mark.parametrize("gap", [1e-9, 1e-320])
def test_soft_contacts_nearer_than_the_torsion_over_the_bound_are_an_answer(gap):
    # The internal frame divides the torsion by the contacts' spread: two soft contacts
    # a nanometre apart put 0.01 m of torsion at 1e7 internal lengths, past wrench_matrix's
    # bound for the pyramid proof (a ValueError about a torsion nobody passed), and a
    # subnormal spread overflowed it (an SVD of inf and NaN). A duplicated contact is not
    # closure; a pinch across that gap is, linearized, and so exactly too.
    common = dict(friction=0.5, torsion=0.01, characteristic_length=0.05)
    points = np.array([[0.0, 0, 0], [gap, 0, 0]])
    same = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    assert is_force_closure_exact(points, same, **common) is False
    pinch = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    exact = is_force_closure_exact(points, pinch, **common)  # an answer, not an error
    assert exact or not is_force_closure(wrench_matrix(points, pinch, **common))
