"""Force closure with the true (second-order) Coulomb cones, no linearization.

A grasp is force closure exactly when its grasp map ``G`` is onto the wrench space and an
internal force lies in the interior of the product of the contact cones (Murray, Li and
Sastry, "A Mathematical Introduction to Robotic Manipulation", 1994, prop. 5.2). Here
that is one second-order-cone program per grasp, solved by Clarabel:

    maximize s  over contact forces (f_n, f_t1, f_t2, tau) per contact
    subject to  G f = 0,   sum_i f_n,i = 1,
                ||(f_t1, f_t2)|| <= mu_i (f_n,i - s)        (mu_i > 0; else f_t = 0)
                |tau_i| <= gamma (f_n,i - s)                 (gamma > 0; else tau = 0)
                f_n,i >= s,

i.e. ``s`` is the normal force that could be taken off every contact with its force still
in its cone (``f_i - s n_i`` in cone ``i``), relative to the total normal force. The grasp
is force closure when ``rank(G) = 6`` and ``s* > EXACT_CONE_MARGIN``
(``meshgrasp.tolerances``). A frictionless contact's cone is its normal ray (strict
interior: ``f_n > 0``). The margin is measured along the normal, not across the cone, so it
does not shrink with ``mu`` or ``gamma``: the verdict never gets worse as friction grows
(an earlier ``mu f_n - s`` form called a frictionless closure grasp not closure once
``mu = 1e-6`` was added).

Neither ``s*`` nor the verdict depends on the torque reference point or on the
characteristic length, so neither is used: ``G`` is built about the contacts' centroid
with their own spread as the length (lever arms within [-1, 1]), and the balance
``G f = 0`` is imposed through the orthonormal rows of ``G``'s SVD (the same null
space), so the solver's absolute tolerances never meet a nearly singular ``G``. Before
that, contacts within 1e-7 of a common line got verdicts that changed with
``characteristic_length`` and contradicted the linearized test. The torsion, in internal
lengths, is capped at ``MAX_TORSION_RATIO`` (contacts nearer each other than
``gamma / MAX_TORSION_RATIO``, duplicates): a sub-cone, so a proof with it stands.

The solver's word is not taken: its forces are projected onto ``null(G)`` and the margin
is recomputed from the projected forces, less a bound on the distance to an exact null
vector (the residual and its rounding error over a lower bound on ``s_min``), so a
positive margin is a proof even for tiny ``mu`` or ``gamma``.

Linearized closure implies exact closure. The pyramids of :func:`meshgrasp.wrench_matrix`
are inscribed in these cones: an LP optimum ``t*`` with ``g`` columns per contact gives
``s* >= g t*`` (every ``f_i - g t* n_i`` lies in its pyramid), and ``m``-edge pyramids
lie inside ``M``-edge ones when ``m`` divides ``M``. So where the SOCP's own certificate
does not clear ``EXACT_CONE_MARGIN`` (and the solver does not clearly refute closure), a
certified LP optimum on the ``M``-edge pyramids, ``M`` in ``FALLBACK_EDGES``, is tried
as a second proof, ``s* >= g_M t*_M``: whatever the characteristic length, a linearized
closure verdict for any ``num_edges`` dividing one of them is then an exact one too (and
for other ``num_edges`` wherever the SOCP is accurate, i.e. off the boundary by ~1e-9).

Planar contacts ``(n, 2)`` are answered by the linearized test: a planar cone has exactly
the two edges ``n +/- mu t``, so there the linearization is exact.
"""

from __future__ import annotations

import numpy as np

from meshgrasp._checks import as_float_array
from meshgrasp.statics._certify import certified_lp_margin
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.wrench import (
    MAX_TORSION_RATIO,
    tangent_basis,
    validate_contacts,
    wrench_matrix,
)
from meshgrasp.tolerances import EXACT_CONE_MARGIN, EXACT_REFUTED_MARGIN, RANK_TOL
from meshgrasp.typed import ArrayLike, BoolOrArray, FloatOrArray

__all__ = ["is_force_closure_exact", "exact_cone_margin", "FALLBACK_EDGES"]

#: Edge counts of the inscribed pyramids tried as a second proof of closure: together
#: they contain the pyramids of every ``num_edges`` dividing one of them (3, 4, 5, 6, 8,
#: 10, 12, 16, 20, 24, 32, 40, 48, 64).
FALLBACK_EDGES = (48, 40, 64)

_EPS = float(np.finfo(np.float64).eps)
_TINY = float(np.finfo(np.float64).tiny)
# Clarabel's tolerances, tighter than its defaults (1e-8): the problem is well scaled
# (unit lever arms, orthonormal balance rows), and the certificate keeps what it reaches.
_SOLVER_TOL = 1e-10


def _internal_frame(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Lever arms about the centroid in units of their largest component, and that length
    (metres; 1 where all contacts coincide)."""
    r = pts - pts.mean(axis=0)
    length = float(np.abs(r).max())
    if not length > 0:
        return r, 1.0
    return r / length, length


def _grasp_map(r: np.ndarray, n: np.ndarray, mu: np.ndarray, gamma: float) -> np.ndarray:
    """(6, 4 k) grasp map in scaled variables, for unit-scale lever arms ``r``.

    Contact ``i`` owns columns ``4i .. 4i+3``: its normal force ``f_n``, then ``u_1, u_2``
    and ``v`` with tangential force ``mu_i u`` and torsion ``gamma v`` (``gamma`` in
    units of the internal length), so every cone reads ``||u||, |v| <= f_n - s`` and a
    certificate's error is never divided by a small ``mu`` or ``gamma``.
    """
    t1, t2 = tangent_basis(n)
    basis = np.stack([n, mu[:, None] * t1, mu[:, None] * t2], axis=1)  # (k, 3 dirs, 3)
    G = np.zeros((len(n), 4, 6))
    G[:, :3, :3] = basis
    G[:, :3, 3:] = np.cross(r[:, None, :], basis)
    G[:, 3, 3:] = gamma * n
    return G.reshape(-1, 6).T


def _socp_margin(r: np.ndarray, n: np.ndarray, mu: np.ndarray, gamma: float
                 ) -> tuple[float, float]:
    """Certified ``s*`` of the SOCP for one grasp in the internal frame, and the solver's
    own (unchecked) objective; ``(-inf, -inf)`` when rank-deficient, ``(-inf, nan)`` when
    the solver gave no answer. ``gamma`` is in units of the internal length."""
    import clarabel
    from scipy import sparse

    k = len(n)
    active = np.ones((k, 4), dtype=bool)
    active[mu <= 0, 1:3] = False
    active[:, 3] = gamma > 0
    Ga = _grasp_map(r, n, mu, gamma)[:, active.ravel()]
    if Ga.shape[1] < 6:
        return -np.inf, -np.inf
    _, sv, Vt = np.linalg.svd(Ga, full_matrices=False)
    if not sv[-1] > RANK_TOL * sv[0]:
        return -np.inf, -np.inf

    # Variables: the active components (contact-major), then s. Constraint rows, in
    # Clarabel's form A z + slack = b, slack in the cones.
    na = Ga.shape[1]
    col = np.full((k, 4), -1)
    col[active] = np.arange(na)
    fn, S = col[:, 0], na
    A: list[np.ndarray] = [np.c_[Vt, np.zeros(6)]]  # balance, through G's orthonormal rows
    norm_row = np.zeros(na + 1)
    norm_row[fn] = 1.0
    A.append(norm_row[None])  # sum f_n = 1
    b = [np.zeros(6), np.ones(1)]
    cones = [clarabel.ZeroConeT(7)]

    def rows(entries: list[list[tuple[int, float]]]) -> None:
        block = np.zeros((len(entries), na + 1))
        for i, row in enumerate(entries):
            for j, v in row:
                block[i, j] += v
        A.append(block)
        b.append(np.zeros(len(entries)))

    # Nonnegative: f_n - s >= 0 and f_n - s +/- v >= 0.
    nonneg = [[(int(fn[i]), -1.0), (S, 1.0)] for i in range(k)]
    if gamma > 0:
        for i in range(k):
            v = int(col[i, 3])
            nonneg += [[(int(fn[i]), -1.0), (v, -1.0), (S, 1.0)],
                       [(int(fn[i]), -1.0), (v, 1.0), (S, 1.0)]]
    rows(nonneg)
    cones.append(clarabel.NonnegativeConeT(len(nonneg)))
    # Second-order cones: (f_n - s, u_1, u_2).
    for i in np.flatnonzero(mu > 0).tolist():
        rows([[(int(fn[i]), -1.0), (S, 1.0)], [(int(col[i, 1]), -1.0)],
              [(int(col[i, 2]), -1.0)]])
        cones.append(clarabel.SecondOrderConeT(3))

    q = np.zeros(na + 1)
    q[S] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = _SOLVER_TOL
    solver = clarabel.DefaultSolver(sparse.csc_matrix((na + 1, na + 1)), q,
                                    sparse.csc_matrix(np.vstack(A)), np.concatenate(b),
                                    cones, settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return -np.inf, float("nan")
    x = np.asarray(sol.x)
    if not np.all(np.isfinite(x)):
        return -np.inf, float("nan")
    f = np.zeros((k, 4))
    f[active] = x[:S]
    return _certified_margin(f, active, Ga, sv, Vt), float(x[S])


def _certified_margin(f: np.ndarray, active: np.ndarray, Ga: np.ndarray, sv: np.ndarray,
                      Vt: np.ndarray) -> float:
    """A proven lower bound on ``s*`` from the solver's scaled forces ``f (k, 4)``.

    The active components are projected onto ``null(Ga)`` and scaled to unit size; they
    are then within ``delta`` (2-norm) of an exact null vector, ``delta`` the residual
    plus its rounding error bound over a lower bound on ``s_min`` (as in
    :meth:`meshgrasp.statics._spectrum._Spectrum.certifies`). So each contact keeps
    ``f_n - max(||u||, |v|) - 2 delta`` of margin, and the total normal force is at most
    ``sum f_n + sqrt(k) delta``.
    """
    d, na = Ga.shape
    fa = f[active]
    fa = fa - Vt.T @ (Vt @ fa)
    top = float(np.abs(fa).max())
    if not 0 < top < np.inf:
        return -np.inf
    fa = fa / top
    res = Ga @ fa
    row_err = (na + 2) * _EPS * float(np.linalg.norm(np.abs(Ga).sum(axis=1)))
    smin = float(sv[-1]) - 8.0 * (d + na) * _EPS * float(sv[0])
    if not smin > 0:
        return -np.inf
    delta = ((float(np.sqrt(res @ res)) + np.sqrt(d * _TINY) + row_err + na * _TINY)
             * (1.0 + 8.0 * _EPS) / smin)
    g = np.zeros_like(f)
    g[active] = fa
    fn = g[:, 0]
    reach = np.maximum(np.sqrt(g[:, 1] ** 2 + g[:, 2] ** 2), np.abs(g[:, 3]))
    coned = active[:, 1:].any(axis=1)  # a frictionless hard contact's cone is its ray
    lo = float(np.min(fn - np.where(coned, reach + delta, 0.0) - delta))
    total = float(fn.sum()) + np.sqrt(fn.size) * delta
    if not total > 0:
        return -np.inf
    if not lo > 0:
        return lo / total  # not a proof; how far the solver's forces are from one
    return lo * (1.0 - 8.0 * _EPS) / (total * (1.0 + (fn.size + 4) * _EPS))


def _pyramid_margin(r: np.ndarray, n: np.ndarray, mu: np.ndarray, gamma: float) -> float:
    """The second proof: ``max_M g_M t*_M`` over the inscribed ``M``-edge pyramids
    (certified LP optima, module docstring), a lower bound on ``s*``; ``-inf`` if none."""
    best = -np.inf
    for edges in FALLBACK_EDGES:
        W = wrench_matrix(r, n, friction=mu, num_edges=edges, torsion=gamma)
        t = certified_lp_margin(W)
        if t > 0:
            best = max(best, t * (W.shape[1] // len(n)))
            if best > EXACT_CONE_MARGIN:
                break
    return best


def _margin_one(pts: np.ndarray, nrm: np.ndarray, mu: np.ndarray, gamma: float) -> float:
    r, length = _internal_frame(pts)
    # The torsion in internal lengths, at most MAX_TORSION_RATIO: contacts nearer each
    # other than gamma / MAX_TORSION_RATIO (duplicates) took it past wrench_matrix's
    # bound in the pyramid proof, and a subnormal spread overflowed it. A smaller torsion
    # bound is a sub-cone, so a margin proven with it is still a lower bound on s*.
    g = min(gamma / length, MAX_TORSION_RATIO)
    s, solver_s = _socp_margin(r, nrm, mu, g)
    if s > EXACT_CONE_MARGIN or solver_s == -np.inf or solver_s < -EXACT_REFUTED_MARGIN:
        return s
    return max(s, _pyramid_margin(r, nrm, mu, g))


def exact_cone_margin(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                      torsion: float = 0.0, center: ArrayLike | None = None,
                      characteristic_length: ArrayLike = 1.0) -> FloatOrArray:
    """A certified lower bound on the SOCP optimum ``s*`` (module docstring).

    Parameters
    ----------
    points, normals, friction, torsion, center, characteristic_length
        As :func:`is_force_closure_exact`, spatial only: ``points`` (n, 3) or (b, n, 3)
        float64, metres. ``center`` and ``characteristic_length`` are validated; the
        result does not depend on them.

    Returns
    -------
    float or (b,) float64
        Dimensionless (a fraction of the total normal force): > ``EXACT_CONE_MARGIN``
        proves closure; ``-inf`` when ``rank(G) < 6`` or nothing could be certified.

    Raises
    ------
    ValueError
        As :func:`is_force_closure_exact`, or planar (n, 2) contacts.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import exact_cone_margin
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> margin = exact_cone_margin(points, normals, friction=0.5, center=np.zeros(3),
    ...                            characteristic_length=0.0866)
    >>> round(margin, 3)  # > 0: closure with the true cones
    0.25
    """
    pts, nrm, mu, _, gamma, _, _ = validate_contacts(
        points, normals, friction, 8, torsion, center, characteristic_length)
    if pts.shape[-1] != 3:
        raise ValueError("points must be spatial (n, 3) for exact_cone_margin")
    batched = pts.ndim == 3
    if not batched:
        pts, nrm, mu = pts[None], nrm[None], mu[None]
    out = np.array([_margin_one(pts[i], nrm[i], mu[i], gamma) for i in range(len(pts))])
    return out if batched else float(out[0])


def is_force_closure_exact(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                           torsion: float = 0.0, center: ArrayLike | None = None,
                           characteristic_length: ArrayLike = 1.0) -> BoolOrArray:
    """Force closure with the true Coulomb (and soft-finger) cones.

    Parameters
    ----------
    points : (n, 3) or (b, n, 3) float64, metres
        Contact points ((n, 2) planar contacts are accepted: module docstring).
    normals : same shape as ``points``
        Inward contact normals; normalized here.
    friction : float or (n,) or (b, n) float64
        Coulomb coefficient ``mu >= 0`` per contact (``|f_t| <= mu f_n``).
    torsion : float, metres
        Soft-finger coefficient ``gamma >= 0`` (``|tau_n| <= gamma f_n``).
    center : (3,) or (b, 3) float64, metres, optional
        Torque reference point (``None``: the origin). Validated; the verdict does not
        depend on it (it is not used).
    characteristic_length : float or (b,) float64, metres
        Torque scale. Validated; the verdict does not depend on it (it is not used).

    Returns
    -------
    bool or (b,) bool
        True where closure is proven (module docstring). Linearized closure
        (:func:`meshgrasp.is_force_closure` on :func:`meshgrasp.wrench_matrix` of the
        same contacts) implies it.

    Raises
    ------
    ValueError
        As :func:`meshgrasp.wrench_matrix`, naming the parameter.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import is_force_closure_exact
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> is_force_closure_exact(points, normals, friction=0.5, center=np.zeros(3),
    ...                        characteristic_length=0.0866)
    True
    """
    pts = as_float_array("points", points)  # ragged input: our message, naming points
    if pts.ndim >= 1 and pts.shape[-1] == 2:
        W = wrench_matrix(points, normals, friction=friction, torsion=torsion, center=center,
                          characteristic_length=characteristic_length)
        return is_force_closure(W)
    s = exact_cone_margin(points, normals, friction=friction, torsion=torsion, center=center,
                          characteristic_length=characteristic_length)
    verdict = np.asarray(s) > EXACT_CONE_MARGIN
    return verdict if verdict.ndim else bool(verdict)
