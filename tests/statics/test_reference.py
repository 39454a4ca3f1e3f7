"""An independent reference for the statics core, and meshgrasp checked against it.

The reference side never imports meshgrasp's closure or quality code: wrench columns are
built one contact at a time from DESIGN.md's formulas, closure is the textbook LP
(``max t`` s.t. ``W x = 0``, ``1'x = 1``, ``x >= t``) through ``scipy.optimize.linprog``
plus a rank check, and epsilon is ``min(-offset)`` over ``scipy.spatial.ConvexHull``
facets (plain ``Qt``, without the ``Qx`` pre-merging quality.py gets from scipy's 6-D
defaults; joggled ``QJ`` where qhull refuses). The reference answers "yes",
"no" or "edge" (within its safety margins); meshgrasp must never say closure where the
reference says "no", must say closure where it says "yes", and must match its epsilon to
1e-6 relative. The families are the adversarial ones of the audit: duplicate, collinear,
coplanar and one-face contacts, two hard contacts, tiny and huge objects, friction 1e-6 and
10, 3 and 64 cone edges, unnormalized normals, batches mixing degenerate members.
"""

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from meshgrasp.statics.closure import METHODS, is_force_closure
from meshgrasp.statics.closure_exact import exact_cone_margin, is_force_closure_exact
from meshgrasp.statics.quality import epsilon_quality, volume_quality
from meshgrasp.statics.wrench import tangent_basis, wrench_matrix
from meshgrasp.tolerances import EXACT_CONE_MARGIN

# Reference safety margins: "yes" needs t* > REF_YES and a rank ratio above REF_RANK;
# "no" needs t* < -REF_NO, a rank ratio below 1e-12, or K <= d.
REF_YES, REF_NO, REF_RANK = 1e-6, 1e-7, 1e-7
EPS_RTOL = 1e-6


# ------------------------------------------------------------------------ reference

def ref_basis(n):
    """Duff et al., "Building an Orthonormal Basis, Revisited" (JCGT 2017), one vector."""
    x, y, z = n
    s = 1.0 if z >= 0 else -1.0
    a = -1.0 / (s + z)
    b = x * y * a
    return np.array([1.0 + s * x * x * a, s * b, -s * x]), np.array([b, s + y * y * a, -y])


def _cross(a, b):
    """a x b of two 3-vectors, written out (np.cross costs 0.1 ms a call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def ref_wrench(points, normals, mu=0.0, m=8, gamma=0.0, c=None, rho=1.0):
    """DESIGN.md's columns, contact by contact, in the documented (contact-major) order."""
    points = np.asarray(points, float)
    normals = np.asarray(normals, float)
    k, dim = points.shape
    mu = np.broadcast_to(np.asarray(mu, float), (k,))
    c = np.zeros(dim) if c is None else np.asarray(c, float)
    frictionless = not np.any(mu > 0)
    cols = []
    for p, n, f in zip(points, normals, mu, strict=True):
        n = n / np.linalg.norm(n)
        r = p - c
        if dim == 2:  # n +/- mu t, t = n turned a quarter anticlockwise; scalar moment
            t = np.array([-n[1], n[0]])
            for d in ([n] if frictionless else [n + f * t, n - f * t]):
                cols.append([d[0], d[1], (r[0] * d[1] - r[1] * d[0]) / rho])
            continue
        if frictionless:
            ds = [n]
        else:
            t1, t2 = ref_basis(n)
            ds = [n + f * (np.cos(2 * np.pi * j / m) * t1 + np.sin(2 * np.pi * j / m) * t2)
                  for j in range(m)]
        for sign in ((1.0, -1.0) if gamma > 0 else (0.0,)):
            for d in ds:
                cols.append(np.concatenate([d, (_cross(r, d) + sign * gamma * n) / rho]))
    return np.array(cols).T


def ref_tstar(W):
    """The textbook LP optimum, variables (x (K), t), x otherwise free."""
    d, K = W.shape
    A_eq = np.zeros((d + 1, K + 1))
    A_eq[:d, :K] = W
    A_eq[d, :K] = 1.0
    res = linprog(np.r_[np.zeros(K), -1.0], A_ub=np.hstack([-np.eye(K), np.ones((K, 1))]),
                  b_ub=np.zeros(K), A_eq=A_eq, b_eq=np.r_[np.zeros(d), 1.0],
                  bounds=[(None, None)] * (K + 1), method="highs")
    return -res.fun if res.status == 0 else -np.inf


def ref_verdict(W):
    d, K = W.shape
    if K <= d:
        return "no"
    s = np.linalg.svd(W, compute_uv=False)
    ratio = s[-1] / max(s[0], 1e-300)
    if ratio < 1e-12:
        return "no"
    t = ref_tstar(W)
    if t < -REF_NO:
        return "no"
    return "yes" if (ratio > REF_RANK and t > REF_YES) else "edge"


def ref_epsilon(W):
    """min(-offset) over the facets of a triangulated hull. Where qhull refuses the exact
    one, a joggled hull (QJ): its own offsets are off by the joggle (5e-6 relative on the
    64-edge pair below), so each of its lowest facets is refitted through the columns
    within 1e-7 of it (the smallest singular vector) and scored by its support value
    max_k a . w_k, an upper bound that is exact for a true facet's normal."""
    from scipy.spatial import QhullError

    try:
        hull = ConvexHull(W.T, qhull_options="Qt")
    except QhullError:
        hull = ConvexHull(W.T, qhull_options="QJ")
    else:
        return float(-hull.equations[:, -1].max())
    best = np.inf
    for f in np.argsort(hull.equations[:, -1])[::-1][:32]:
        a = hull.equations[f, :-1]
        on = W.T[a @ W >= (a @ W).max() - 1e-7]
        n = np.linalg.svd(on - on.mean(axis=0))[2][-1]
        best = min(best, (a @ W).max(), (n @ W).max() if n @ a > 0 else (-n @ W).max())
    return float(best)


# ------------------------------------------------------------------------- families

def _sphere(rng, k, noise):
    p = rng.normal(size=(k, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p, -p + noise * rng.normal(size=p.shape)


def _box(rng, k):
    face = rng.integers(0, 6, size=k)
    axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
    p = rng.uniform(-1, 1, size=(k, 3))
    p[np.arange(k), axis] = sign
    n = np.zeros((k, 3))
    n[np.arange(k), axis] = -sign
    return p, n


def _case(p, n, mu=0.0, m=8, gamma=0.0, c=None, rho=1.0):
    return dict(points=np.asarray(p, float), normals=np.asarray(n, float), mu=mu, m=m,
                gamma=gamma, c=c, rho=rho)


def _family(name, rng, count):
    """``count`` grasps of one family (dicts of wrench_matrix arguments)."""
    out = []
    for _ in range(count):
        if name == "soft2":
            p, n = _sphere(rng, 2, 0.3)
            out.append(_case(p, n, rng.uniform(0.2, 1.0), 8, rng.uniform(0.005, 0.05)))
        elif name in ("point3", "point4", "point5"):
            k = int(name[-1])
            p, n = _sphere(rng, k, 0.5)
            out.append(_case(p, n, rng.uniform(0.2, 1.0, k), int(rng.choice([4, 8]))))
        elif name == "frictionless7+":
            p, n = (_box(rng, int(rng.integers(7, 11))) if rng.random() < 0.5
                    else _sphere(rng, int(rng.integers(7, 11)), 1.0))
            out.append(_case(p, n))
        elif name == "planar":
            k = int(rng.integers(2, 4))
            p = rng.normal(size=(k, 2))
            out.append(_case(p, -p + 0.5 * rng.normal(size=p.shape), rng.uniform(0.1, 1.0)))
        elif name == "planar_frictionless":
            p = rng.normal(size=(5, 2))
            out.append(_case(p, -p + rng.normal(size=p.shape)))
        elif name == "duplicate":
            p, n = _sphere(rng, 3, 0.4)
            j = int(rng.integers(0, 3))
            out.append(_case(np.r_[p, p[j:j + 1]], np.r_[n, n[j:j + 1]], 0.6, 6))
        elif name == "all_same_or_two_hard":
            p, n = _sphere(rng, 2, 0.0)
            if rng.random() < 0.5:
                p, n = np.repeat(p[:1], 4, 0), np.repeat(n[:1], 4, 0)
            out.append(_case(p, n, rng.uniform(0.3, 3.0), 8))
        elif name == "collinear_hard":
            e = rng.normal(size=3)
            p = rng.normal(size=3) + rng.normal(size=(4, 1)) * e
            out.append(_case(p, rng.normal(size=(4, 3)), rng.uniform(0.3, 2.0), 8))
        elif name == "collinear_soft":
            e = rng.normal(size=3)
            e /= np.linalg.norm(e)
            p = np.array([1.0, -1.0, 0.3])[:, None] * e
            n = np.r_[[-e, e] + 0.1 * rng.normal(size=(2, 3)), rng.normal(size=(1, 3))]
            out.append(_case(p, n, 0.6, 8, 0.02))
        elif name == "coplanar_inplane":
            k = int(rng.integers(3, 6))
            q = rng.normal(size=(k, 2))
            mu = rng.uniform(0.2, 1.0) if rng.random() < 0.7 else 0.0
            out.append(_case(np.c_[q, np.zeros(k)],
                             np.c_[-q + 0.4 * rng.normal(size=q.shape), np.zeros(k)], mu,
                             int(rng.choice([4, 8]))))
        elif name == "one_face":
            k = int(rng.integers(3, 8))
            p = np.c_[rng.uniform(-1, 1, (k, 2)), np.ones(k)]
            out.append(_case(p, np.tile([0, 0, -1.0], (k, 1)), rng.uniform(0.0, 1.5), 8,
                             float(rng.choice([0.0, 0.02]))))
        elif name in ("tiny", "huge"):
            scale = 1e-3 if name == "tiny" else 1e3
            k = int(rng.integers(2, 5))
            p, n = _sphere(rng, k, 0.4)
            gamma = 0.02 * scale if k == 2 else 0.0
            if rng.random() < 0.5:  # rho = 1 m: torques scale, the verdict must not
                out.append(_case(scale * p, n, 0.6, 8, gamma))
            else:
                out.append(_case(scale * p, n, 0.6, 8, gamma, scale * np.r_[0.1, 0, 0], scale))
        elif name in ("mu1e-6", "mu10"):
            k = int(rng.integers(2, 8))
            p, n = _sphere(rng, k, 0.5)
            out.append(_case(p, n, 1e-6 if name == "mu1e-6" else 10.0, 8,
                             0.02 if k == 2 else 0.0))
        elif name == "m3":
            k = int(rng.integers(2, 6))
            p, n = _sphere(rng, k, 0.4)
            out.append(_case(p, n, 0.8, 3, 0.02 if k == 2 else 0.0))
        elif name == "box9_plus_tiny_friction":
            p, n = _box(rng, 9)
            out.append(_case(p, n, 1e-6, 4))
    return out


FAMILIES = {  # name: (count, seed)
    "soft2": (30, 1), "point3": (25, 2), "point4": (25, 3), "point5": (25, 4),
    "frictionless7+": (30, 5), "planar": (30, 6), "planar_frictionless": (30, 7),
    "duplicate": (25, 8), "all_same_or_two_hard": (12, 9), "collinear_hard": (25, 10),
    "collinear_soft": (12, 11), "coplanar_inplane": (30, 12), "one_face": (20, 13),
    "tiny": (25, 14), "huge": (25, 15), "mu1e-6": (20, 16), "mu10": (15, 17),
    "m3": (25, 18), "box9_plus_tiny_friction": (15, 19),
}


def _ours(case, normal_scale=None):
    n = case["normals"] if normal_scale is None else case["normals"] * normal_scale
    return wrench_matrix(case["points"], n, friction=case["mu"], num_edges=case["m"],
                         torsion=case["gamma"], center=case["c"],
                         characteristic_length=case["rho"])


def _refw(case):
    return ref_wrench(case["points"], case["normals"], case["mu"], case["m"], case["gamma"],
                      case["c"], case["rho"])


def _exact(case):
    return is_force_closure_exact(case["points"], case["normals"], friction=case["mu"],
                                  torsion=case["gamma"], center=case["c"],
                                  characteristic_length=case["rho"])


# --------------------------------------------------------------------- conventions

def test_reference_basis_is_meshgrasps_tangent_basis_and_a_right_handed_frame():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(60, 3))
    n[:4] = [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1e-9, -1]]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t1, t2 = tangent_basis(n)
    for k in range(len(n)):
        r1, r2 = ref_basis(n[k])
        np.testing.assert_allclose([t1[k], t2[k]], [r1, r2], atol=1e-15)
        frame = np.array([r1, r2, n[k]])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_wrench_columns_follow_design_formulas_and_ignore_normal_length(name):
    count, seed = FAMILIES[name]
    rng = np.random.default_rng(100 + seed)
    for case in _family(name, rng, min(count, 3)):  # 3 draw each family's branches
        scale = 10.0 ** rng.uniform(-4, 4, size=(len(case["normals"]), 1))
        ours, ref = _ours(case, scale), _refw(case)
        assert ours.shape == ref.shape
        np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_soft_finger_column_order_is_plus_gamma_edges_then_minus_gamma_edges():
    p = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, -0.1]])
    n = np.array([[0.0, 0.0, -3.0], [0.0, 0.0, 1.0]])  # not unit on input
    m, mu, gamma = 4, 0.5, 0.01
    W = wrench_matrix(p, n, friction=mu, num_edges=m, torsion=gamma)
    assert W.shape == (6, 2 * 2 * m)
    # Column 0 is edge 0 of contact 0 with +gamma: d_0 = n + mu t1 (unit normal component).
    t1, _ = ref_basis(np.array([0.0, 0.0, -1.0]))
    d0 = np.array([0.0, 0.0, -1.0]) + mu * t1
    np.testing.assert_allclose(W[:3, 0], d0, atol=1e-15)
    np.testing.assert_allclose(W[3:, 0], np.cross(p[0], d0) + gamma * np.array([0, 0, -1.0]),
                               atol=1e-15)
    np.testing.assert_allclose(W[3:, m], np.cross(p[0], d0) - gamma * np.array([0, 0, -1.0]),
                               atol=1e-15)
    # every column pushes: unit normal component, no pure-torsion column
    unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    normal_part = np.repeat(unit, 2 * m, axis=0).T
    np.testing.assert_allclose(np.einsum("dk,dk->k", W[:3], normal_part), 1.0)


def test_planar_edges_are_n_plus_then_minus_mu_t_with_scalar_moment():
    W = wrench_matrix([[0.0, 2.0]], [[0.0, -5.0]], friction=0.25)
    n, t = np.array([0.0, -1.0]), np.array([1.0, 0.0])  # t = n turned +90 degrees
    for col, d in zip(W.T, (n + 0.25 * t, n - 0.25 * t), strict=True):
        np.testing.assert_allclose(col, [d[0], d[1], 0.0 * d[1] - 2.0 * d[0]], atol=1e-15)


# ------------------------------------------------------------- closure and epsilon

@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_closure_and_epsilon_agree_with_the_reference(name, capfd):
    count, seed = FAMILIES[name]
    cases = _family(name, np.random.default_rng(seed), count)
    seen = set()
    for case in cases:
        W = _refw(case)
        ref = ref_verdict(W)
        seen.add(ref)
        verdicts = [is_force_closure(W, method=method) for method in METHODS]
        if ref == "no":
            assert not any(verdicts), (name, ref_tstar(W))  # never a false positive
        elif ref == "yes":
            assert all(verdicts), (name, ref_tstar(W))
        eps = epsilon_quality(W)
        if verdicts[0] and ref == "yes":
            assert eps == pytest.approx(ref_epsilon(W), rel=EPS_RTOL)
        else:
            assert eps == 0.0 or verdicts[0]
        if case["points"].shape[1] == 3:
            exact = _exact(case)
            if ref == "yes":  # inscribed pyramids: linearized closure => true-cone closure
                assert exact, name
            if exact:  # the circumscribed 16-edge pyramid contains the true cone
                outer = _refw(dict(case, mu=np.asarray(case["mu"]) / np.cos(np.pi / 16),
                                   m=16))
                assert ref_verdict(outer) != "no", name
    assert "yes" in seen or "no" in seen
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@pytest.mark.slow
@pytest.mark.parametrize("name", ["collinear_hard", "coplanar_inplane", "duplicate"])
def test_nearly_degenerate_families_agree_with_the_reference(name, capfd):
    # Degenerate families moved off degeneracy by 1e-9 .. 1e-6: full rank but badly
    # conditioned (s_min / s_max down to ~1e-7). Regression: HiGHS fed W / max|W| returned
    # an x off the null space by more than the certificate allows, and method="lp" called
    # a clear closure (t* = 7e-3) not closure while "clarabel" and "rref" agreed with it.
    rng = np.random.default_rng(52)
    seen = set()
    for noise in (1e-9, 1e-6):
        for case in _family(name, rng, 14):
            case = dict(case, points=case["points"] + noise * rng.normal(size=(len(
                case["points"]), 3)), normals=case["normals"] + noise * rng.normal(
                size=(len(case["normals"]), 3)))
            W = _refw(case)
            ref = ref_verdict(W)
            seen.add(ref)
            verdicts = [is_force_closure(W, method=m) for m in METHODS]
            if ref != "edge":
                assert verdicts == [ref == "yes"] * 3, (noise, ref, verdicts)
    assert "yes" in seen and "no" in seen
    out, err = capfd.readouterr()
    assert out == "" and err == ""


EXPECTED_NEVER_CLOSURE = ["all_same_or_two_hard", "collinear_hard", "one_face"]


@pytest.mark.slow
@pytest.mark.parametrize("name", EXPECTED_NEVER_CLOSURE)
def test_degenerate_families_are_never_closure_by_any_test(name, capfd):
    count, seed = FAMILIES[name]
    for case in _family(name, np.random.default_rng(seed), count // 2):
        W = _ours(case)
        assert [is_force_closure(W, method=m) for m in METHODS] == [False] * 3
        assert epsilon_quality(W) == 0.0
        assert epsilon_quality(W, signed=True) <= 0.0
        assert np.isfinite(volume_quality(W))
        if case["points"].shape[1] == 3:
            assert not _exact(case)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@pytest.mark.slow
def test_batches_mixing_degenerate_members_equal_one_by_one(capfd):
    rng = np.random.default_rng(40)
    for k, families in ((3, ("point3", "coplanar_inplane")), (4, ("point4", "collinear_hard",
                                                                    "duplicate"))):
        cases = [c for name in families for c in _family(name, rng, 40)
                 if len(c["points"]) == k]
        p = np.stack([c["points"] for c in cases])
        n = np.stack([c["normals"] for c in cases])
        W = wrench_matrix(p, n, friction=0.6, num_edges=6)
        W[:3] = 0.0  # all-zero members
        W[3:6, :, 6:12] = W[3:6, :, :6]  # a duplicated contact
        batch = is_force_closure(W)
        assert len(W) >= 32  # the vectorised path
        assert batch.tolist() == [is_force_closure(w) for w in W]
        ref = [ref_verdict(w) for w in W]
        assert not any(b and r == "no" for b, r in zip(batch, ref, strict=True))
        assert all(b for b, r in zip(batch, ref, strict=True) if r == "yes")
        assert 0 < batch.sum() < len(batch)
        np.testing.assert_array_equal(epsilon_quality(W),
                                      [epsilon_quality(w) for w in W])
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_exact_batch_mixing_degenerate_members_equals_one_by_one():
    rng = np.random.default_rng(51)
    p, n = _sphere(rng, 3, 0.3)
    p = np.repeat(p[None], 6, axis=0)
    n = np.repeat(n[None], 6, axis=0)
    p[1, 2], n[1, 2] = p[1, 0], n[1, 0]  # duplicate contact
    p[2] = np.linspace(-1, 1, 3)[:, None] * [1.0, 2.0, 0.5]  # collinear
    p[3, :, 2], n[3, :, 2] = 0.0, 0.0  # coplanar, in-plane normals (Li: can close)
    n[4] = [0.0, 0.0, 1.0]  # one direction only
    mu = rng.uniform(0.3, 0.9, size=(6, 3))
    batch = is_force_closure_exact(p, n, friction=mu)
    assert batch.tolist() == [is_force_closure_exact(p[k], n[k], friction=mu[k])
                              for k in range(6)]
    assert not batch[1] and not batch[2] and not batch[4]


def test_scale_of_the_object_changes_nothing_when_rho_follows_it():
    rng = np.random.default_rng(41)
    for _ in range(4):
        p, n = _sphere(rng, 3, 0.3)
        c = np.array([0.05, -0.02, 0.01])
        base = wrench_matrix(p, n, friction=0.7, num_edges=6, center=c)
        verdict, eps = is_force_closure(base), epsilon_quality(base)
        for s in (1e-3, 1e3):
            W = wrench_matrix(s * p, n, friction=0.7, num_edges=6, center=s * c,
                              characteristic_length=s)
            np.testing.assert_allclose(W, base, rtol=1e-12, atol=1e-12)
            assert is_force_closure(W) == verdict
            assert epsilon_quality(W) == pytest.approx(eps, rel=1e-9, abs=1e-15)
            # rho = 1 m: torques (and so epsilon) scale, but closure is a property of the
            # grasp, not of the units torques are measured in.
            W1 = wrench_matrix(s * p, n, friction=0.7, num_edges=6, center=s * c)
            assert is_force_closure(W1) == verdict
            assert exact_cone_margin(s * p, n, friction=0.7, center=s * c) == pytest.approx(
                exact_cone_margin(p, n, friction=0.7, center=c), abs=1e-6)


def test_closure_is_invariant_under_positive_scaling_of_w():
    rng = np.random.default_rng(42)
    found = 0
    while found < 2:
        p, n = _sphere(rng, 4, 0.3)
        W = ref_wrench(p, n, 0.7, 6)
        if ref_verdict(W) != "yes":
            continue
        found += 1
        # Down to 1e-6: closure.py floors the rank tolerance at RANK_TOL absolute, so a
        # W scaled by 1e-9 or less is called rank deficient (conservative, documented).
        for s in (1e-6, 1e-3, 1e3, 1e9):
            assert all(is_force_closure(s * W, method=m) for m in METHODS)
            assert epsilon_quality(s * W) == pytest.approx(s * ref_epsilon(W), rel=EPS_RTOL)


def test_epsilon_is_the_l1_ball_radius_of_the_union_of_edge_wrenches():
    rng = np.random.default_rng(43)
    p, n = np.array([[0.0, 0, 0.05], [0.0, 0, -0.05]]), np.array([[0.0, 0, -1], [0, 0, 1]])
    W = ref_wrench(p, n, 0.5, 8, 0.004, rho=0.05)
    eps = epsilon_quality(W)
    hull = ConvexHull(W.T, qhull_options="Qt")
    a = hull.equations[np.argmax(hull.equations[:, -1]), :-1]
    # the nearest facet supports every column and at least d of them lie on it
    support = a @ W
    assert support.max() == pytest.approx(eps, rel=1e-9)
    assert np.sum(np.isclose(support, eps, rtol=1e-9)) >= 6
    # and the ball of radius eps fits: every direction's support is at least eps
    u = rng.normal(size=(20000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    assert (u @ W).max(axis=1).min() >= eps - 1e-12


# ------------------------------------------------------------------ exact (true cones)

def _tilted_soft_pair(mu, tilt, azimuth, gamma=1e-3):
    """Two soft fingers: contact 2's normal is the line; the line leaves cone 1's axis by
    ``tan = tilt * mu`` at ``azimuth`` in cone 1's tangent frame."""
    n1 = np.array([0.0, 0.0, 1.0])
    t1, t2 = ref_basis(n1)
    e = n1 + tilt * mu * (np.cos(azimuth) * t1 + np.sin(azimuth) * t2)
    e /= np.linalg.norm(e)
    return np.array([[0.0, 0, 0], e]), np.array([n1, -e]), gamma


def test_exact_test_uses_the_true_cone_not_a_pyramid():
    mu, m = 0.5, 3
    # 0.9 mu toward a pyramid facet (azimuth pi/m, where the 3-edge pyramid reaches only
    # mu cos(pi/3) = 0.5 mu): inside the true cone, outside the pyramid.
    p, n, gamma = _tilted_soft_pair(mu, 0.9, np.pi / m)
    assert is_force_closure_exact(p, n, friction=mu, torsion=gamma)
    assert not is_force_closure(ref_wrench(p, n, mu, m, gamma))
    assert is_force_closure(ref_wrench(p, n, mu, 64, gamma))  # the fine pyramid sees it
    # 0.9 mu toward an edge: inside both; 1.1 mu anywhere: outside both.
    p, n, gamma = _tilted_soft_pair(mu, 0.9, 0.0)
    assert is_force_closure_exact(p, n, friction=mu, torsion=gamma)
    assert is_force_closure(ref_wrench(p, n, mu, m, gamma))
    for azimuth in (0.0, np.pi / m, 1.0):
        p, n, gamma = _tilted_soft_pair(mu, 1.1, azimuth)
        assert not is_force_closure_exact(p, n, friction=mu, torsion=gamma)
        assert not is_force_closure(ref_wrench(p, n, mu / np.cos(np.pi / 64), 64, gamma))


def test_exact_verdict_lies_between_inscribed_and_circumscribed_pyramids():
    # pyramid(mu) inside cone(mu) inside pyramid(mu / cos(pi / m)): the linearized LP on
    # the outer pyramid is a reference upper bound for the true cone test.
    rng = np.random.default_rng(9)
    m = 8
    counts = {"in": 0, "exact": 0, "out": 0}
    for k in (3, 4) * 5:  # 4 closures by the inner pyramid, 5 exact, 5 by the outer
        p, n = _sphere(rng, k, 0.6)
        mu = rng.uniform(0.2, 1.0)
        inner = ref_verdict(ref_wrench(p, n, mu, m))
        outer = ref_verdict(ref_wrench(p, n, mu / np.cos(np.pi / m), m))
        exact = is_force_closure_exact(p, n, friction=mu)
        counts["in"] += inner == "yes"
        counts["exact"] += exact
        counts["out"] += outer == "yes"
        if inner == "yes":
            assert exact
        if outer == "no":
            assert not exact
    assert 0 < counts["in"] <= counts["exact"] <= counts["out"] < 10


def test_exact_verdict_never_gets_worse_with_more_friction_or_torsion():
    # Regression: the SOCP margin was ||f_t|| <= mu f_n - s, so s* <= mu f_n and a
    # frictionless closure grasp became "not closure" when mu = 1e-6 was added, while the
    # linearized test (rightly) still said closure.
    rng = np.random.default_rng(45)
    found = 0
    while found < 2:  # any frictionless closure grasp showed the regression
        p, n = _sphere(rng, 9, 1.0)
        if ref_verdict(ref_wrench(p, n)) != "yes":
            continue
        found += 1
        previous = -np.inf
        for mu in (0.0, 1e-8, 1e-6, 1e-4, 1e-2, 0.3):
            assert is_force_closure(ref_wrench(p, n, mu, 4))
            assert is_force_closure_exact(p, n, friction=mu)
            s = exact_cone_margin(p, n, friction=mu)
            assert s >= previous - 1e-6
            previous = s
    p, n = np.array([[0, 0, 0.05], [0, 0, -0.05]]), np.array([[0, 0, -1.0], [0, 0, 1.0]])
    for gamma in (1e-2, 1e-4, 1e-6):
        assert is_force_closure(ref_wrench(p, n, 0.5, 8, gamma))
        assert is_force_closure_exact(p, n, friction=0.5, torsion=gamma)
    assert not is_force_closure_exact(p, n, friction=0.5, torsion=0.0)


def test_exact_margin_is_certified_not_the_solvers_word():
    # The margin comes from forces projected onto null(G): recomputing it by hand from a
    # known internal force agrees. Squeeze pair on the z axis, 3 contacts not needed.
    p, n = np.array([[0, 0, 0.05], [0, 0, -0.05]]), np.array([[0, 0, -1.0], [0, 0, 1.0]])
    # optimum: f_n = 1/2 each, no tangential force or torsion, so s* = 1/2
    assert exact_cone_margin(p, n, friction=0.3, torsion=0.01) == pytest.approx(0.5, abs=1e-6)
    assert EXACT_CONE_MARGIN < 1e-6


# ------------------------------------------------------------------ near the boundary

def _boundary_set(rng, d, delta):
    """d + 1 columns whose only null direction is (1, .., 1, delta, 1): closure iff
    delta > 0, the origin exactly on a facet at delta = 0."""
    B = rng.normal(size=(d, d))
    return np.c_[B, -B[:, :d - 1].sum(axis=1) - delta * B[:, d - 1]]


@pytest.mark.slow
@pytest.mark.parametrize("d", [3, 6])
def test_no_closure_claimed_on_or_just_outside_the_boundary(d, capfd):
    rng = np.random.default_rng(46)
    for _ in range(3):
        state = rng.bit_generator.state
        for delta in (-1e-3, -1e-9, -1e-15, 0.0, 1e-4):
            rng.bit_generator.state = state  # same B for every delta
            W = _boundary_set(rng, d, delta)
            for scale in (1e-3, 1.0, 1e4):
                verdicts = [is_force_closure(scale * W, method=m) for m in METHODS]
                batch = is_force_closure(np.repeat(scale * W[None], 32, axis=0))
                expected = delta > 0
                assert verdicts == [expected] * 3 and (batch == expected).all(), delta
                if not expected:
                    assert epsilon_quality(scale * W) == 0.0
        rng.bit_generator.state = state
        rng.normal(size=(d, d))  # next B
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_nguyen_boundary_line_on_or_outside_the_cone_edge_is_not_closure():
    for mu in (1e-6, 0.1, 0.5, 10.0):
        alpha = np.arctan(mu)
        for delta in (1e-3, 1e-9, 1e-13, 0.0):
            n1 = [np.cos(alpha + delta), np.sin(alpha + delta)]
            W = ref_wrench([[-1.0, 0], [1.0, 0]], [n1, [-1.0, 0]], mu)
            assert not any(is_force_closure(W, method=m) for m in METHODS), (mu, delta)
        inside = [np.cos(0.5 * alpha), np.sin(0.5 * alpha)]
        W = ref_wrench([[-1.0, 0], [1.0, 0]], [inside, [-1.0, 0]], mu)
        assert is_force_closure(W)


@pytest.mark.slow
def test_closure_and_epsilon_match_reference_at_64_edges():
    rng = np.random.default_rng(47)
    seen = set()
    for k in (3, 4) * 3:  # verdicts: cheap
        p, n = _sphere(rng, k, 0.3)
        W = ref_wrench(p, n, 0.5, 64)
        np.testing.assert_allclose(wrench_matrix(p, n, friction=0.5, num_edges=64), W,
                                   atol=1e-12)
        ref = ref_verdict(W)
        seen.add(ref)
        if ref != "edge":
            assert [is_force_closure(W, method=m) for m in METHODS] == [ref == "yes"] * 3
    assert {"yes", "no"} <= seen
    # epsilon: one soft pair (a 256-point hull in 6-D costs ~1-2 s per qhull call).
    # Regression: qhull's defaults refused this closure hull (QH6271, dupridge) and
    # epsilon was NaN with a logged warning.
    p, n = _sphere(np.random.default_rng(50), 2, 0.1)
    W = ref_wrench(p, n, 0.5, 64, 0.02)
    assert ref_verdict(W) == "yes"
    assert epsilon_quality(W) == pytest.approx(ref_epsilon(W), rel=EPS_RTOL)


@pytest.mark.slow
def test_rref_method_agrees_on_frictionless_closures_with_tiny_friction():
    # Regression: the rref method pivoted left to right, took two nearly identical edges of
    # one mu = 1e-6 cone as basis columns, got |S| ~ 1e6 and a null vector too lopsided to
    # certify: 3 of these 12 clear closures (t* ~ 5e-3) were called not closure.
    rng = np.random.default_rng(49)
    checked = 0
    while checked < 12:
        p, n = _box(rng, 9)
        if ref_verdict(ref_wrench(p, n)) != "yes":
            continue
        checked += 1
        W = ref_wrench(p, n, 1e-6, 4)
        assert ref_verdict(W) == "yes"
        assert [is_force_closure(W, method=m) for m in METHODS] == [True] * 3


def _nearest_point(W):
    """Nearest point of conv(W) to the origin: the nearest point of the cone of lifted
    columns (w, 1) to (0, 1) is s (h, 1) with h the answer (scipy's active-set NNLS)."""
    from scipy.optimize import nnls

    d, K = W.shape
    x = nnls(np.vstack([W, np.ones((1, K))]), np.r_[np.zeros(d), 1.0])[0]
    return W @ (x / x.sum())


def test_signed_epsilon_is_minus_the_distance_to_the_hull_with_a_duality_certificate():
    # Any unit u bounds the distance from below by min_j u . w_j; u along the nearest point
    # closes the gap. Clarabel alone was up to 1e-3 relative too far on small distances.
    rng = np.random.default_rng(48)
    checked = 0
    while checked < 10:
        k = int(rng.integers(2, 6))
        p, n = _sphere(rng, k, 0.6)
        W = ref_wrench(p, n, rng.uniform(0.1, 0.8), int(rng.choice([4, 8])),
                       float(rng.choice([0.0, 0.03])))
        if ref_verdict(W) != "no" or ref_tstar(W) > -1e-6:
            continue
        checked += 1
        h = _nearest_point(W)
        lower = float(((h / np.linalg.norm(h)) @ W).min())
        signed = epsilon_quality(W, signed=True)
        assert -signed >= lower - 1e-12
        assert -signed <= lower + 1e-9 * max(1.0, lower)
