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
``mu = 1e-6`` was added). Because the linearized pyramids are inscribed in these cones, a
linearized LP optimum ``t*`` gives ``s* >= t*``: linearized closure implies this one
whenever ``t* > EXACT_CONE_MARGIN``.

The solver's word is not taken: its forces are projected onto ``null(G)`` and the margin
is recomputed from the projected forces, less a bound on the projection's round-off, so
``s > EXACT_CONE_MARGIN`` is a checked certificate even for tiny ``mu`` or ``gamma``.

Planar contacts ``(n, 2)`` are answered by the linearized test: a planar cone has exactly
the two edges ``n +/- mu t``, so there the linearization is exact.
"""

from __future__ import annotations

import numpy as np

from meshgrasp.tolerances import EXACT_CONE_MARGIN, RANK_TOL
from meshgrasp.wrench import tangent_basis, validate_contacts

__all__ = ["is_force_closure_exact", "exact_cone_margin"]


def _grasp_map(r: np.ndarray, n: np.ndarray, rho: float) -> np.ndarray:
    """(6, 4 n) grasp map; contact ``i`` owns columns ``4i .. 4i+3`` = (n, t1, t2, torsion)."""
    t1, t2 = tangent_basis(n)
    basis = np.stack([n, t1, t2], axis=1)  # (n, 3 dirs, 3)
    G = np.zeros((len(n), 4, 6))
    G[:, :3, :3] = basis
    G[:, :3, 3:] = np.cross(r[:, None, :], basis) / rho
    G[:, 3, 3:] = n / rho
    return G.reshape(-1, 6).T


def _solve_one(r: np.ndarray, n: np.ndarray, mu: np.ndarray, gamma: float,
               rho: float) -> float:
    """``s*`` of the SOCP for one grasp; ``-inf`` when rank-deficient or not solved."""
    import clarabel
    from scipy import sparse

    k = len(n)
    G = _grasp_map(r, n, rho)
    active = np.ones((k, 4), dtype=bool)
    active[mu <= 0, 1:3] = False
    active[:, 3] = gamma > 0
    Ga = G[:, active.ravel()]
    if Ga.shape[1] < 6:
        return -np.inf
    _, sv, Vt = np.linalg.svd(Ga, full_matrices=False)
    if sv[-1] <= RANK_TOL * max(1.0, sv[0]):
        return -np.inf

    nv = 4 * k + 1  # forces, then s
    S = 4 * k
    fn = 4 * np.arange(k)
    rows: list[np.ndarray] = []
    rhs: list[float] = []
    cones = []

    def row(entries: dict[int, float], b: float = 0.0) -> None:
        a = np.zeros(nv)
        for j, v in entries.items():
            a[j] += v
        rows.append(a)
        rhs.append(b)

    # Zero cone: balance, normalization, inactive components.
    for i in range(6):
        a = np.zeros(nv)
        a[:S] = G[i]
        rows.append(a)
        rhs.append(0.0)
    row({int(j): 1.0 for j in fn}, 1.0)
    inactive = np.flatnonzero(~active.ravel())
    for j in inactive:
        row({int(j): 1.0})
    cones.append(clarabel.ZeroConeT(7 + inactive.size))
    # Nonnegative cone: f_n - s >= 0, and the torsion bounds.
    count = 0
    for i in range(k):
        row({int(fn[i]): -1.0, S: 1.0})
        count += 1
        if gamma > 0:
            row({int(fn[i]): -gamma, int(fn[i]) + 3: 1.0, S: gamma})
            row({int(fn[i]): -gamma, int(fn[i]) + 3: -1.0, S: gamma})
            count += 2
    cones.append(clarabel.NonnegativeConeT(count))
    # Second-order cones: (mu (f_n - s), f_t1, f_t2).
    for j in np.flatnonzero(mu > 0):
        row({int(fn[j]): -float(mu[j]), S: float(mu[j])})
        row({int(fn[j]) + 1: -1.0})
        row({int(fn[j]) + 2: -1.0})
        cones.append(clarabel.SecondOrderConeT(3))

    A = sparse.csc_matrix(np.array(rows))
    q = np.zeros(nv)
    q[S] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sparse.csc_matrix((nv, nv)), q, A, np.array(rhs), cones,
                                    settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return -np.inf
    x = np.asarray(sol.x)
    if not np.all(np.isfinite(x)):
        return -np.inf
    return _certified_margin(x[:S].reshape(k, 4), active, Ga, sv, Vt, mu, gamma)


def _certified_margin(f: np.ndarray, active: np.ndarray, Ga: np.ndarray, sv: np.ndarray,
                      Vt: np.ndarray, mu: np.ndarray, gamma: float) -> float:
    """A proven lower bound on ``s*`` from the solver's forces ``f (k, 4)``.

    The active components are projected onto ``null(Ga)``; the projection's residual
    ``r`` moves them by at most ``|r| / s_min`` from an exact null vector, which is
    charged against every contact's margin (divided by ``mu`` or ``gamma`` where the
    margin is read through them) and against the total normal force.
    """
    fa = f[active]
    fa = fa - Vt.T @ (Vt @ fa)
    slack = float(np.linalg.norm(Ga @ fa)) / float(sv[-1])
    g = np.zeros_like(f)
    g[active] = fa
    fn = g[:, 0]
    margins = [fn - slack]
    rough = mu > 0
    if rough.any():
        ft = np.linalg.norm(g[rough, 1:3], axis=1)
        margins.append(np.full_like(fn, np.inf))
        margins[-1][rough] = fn[rough] - (ft + slack) / mu[rough] - slack
    if gamma > 0:
        margins.append(fn - (np.abs(g[:, 3]) + slack) / gamma - slack)
    total = float(fn.sum()) + fn.size * slack
    if not total > 0:
        return -np.inf
    return float(np.min(margins)) / total


def exact_cone_margin(points, normals, *, friction, torsion=0.0, center=None,
                      characteristic_length=1.0):
    """The certified SOCP optimum ``s*`` (module docstring); ``-inf`` when ``rank(G) < 6``.

    Parameters
    ----------
    points, normals, friction, torsion, center, characteristic_length
        As :func:`is_force_closure_exact`, spatial only: ``points`` (n, 3) or (b, n, 3)
        float64, metres.

    Returns
    -------
    float or (b,) float64
        ``s*``, dimensionless (a fraction of the total normal force): > 0 inside closure.

    Raises
    ------
    ValueError
        As :func:`is_force_closure_exact`, or planar (n, 2) contacts.
    """
    pts, nrm, mu, _, gamma, c, rho = validate_contacts(
        points, normals, friction, 8, torsion, center, characteristic_length)
    if pts.shape[-1] != 3:
        raise ValueError("points must be spatial (n, 3) for exact_cone_margin")
    batched = pts.ndim == 3
    if not batched:
        pts, nrm, mu = pts[None], nrm[None], mu[None]
    b = pts.shape[0]
    c = np.broadcast_to(c, (b, 3))
    rho = np.broadcast_to(rho, (b,))
    out = np.array([_solve_one(pts[i] - c[i], nrm[i], mu[i], gamma, float(rho[i]))
                    for i in range(b)])
    return out if batched else float(out[0])


def is_force_closure_exact(points, normals, *, friction, torsion=0.0, center=None,
                           characteristic_length=1.0):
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
        Torque reference point (``None``: the origin). The verdict does not depend on it.
    characteristic_length : float or (b,) float64, metres
        Torque scale; the verdict does not depend on it.

    Returns
    -------
    bool or (b,) bool

    Raises
    ------
    ValueError
        As :func:`meshgrasp.wrench_matrix`, naming the parameter.
    """
    pts = np.asarray(points)
    if pts.ndim >= 1 and pts.shape[-1] == 2:
        from meshgrasp.closure import is_force_closure
        from meshgrasp.wrench import wrench_matrix

        W = wrench_matrix(points, normals, friction=friction, torsion=torsion, center=center,
                          characteristic_length=characteristic_length)
        return is_force_closure(W)
    s = exact_cone_margin(points, normals, friction=friction, torsion=torsion, center=center,
                          characteristic_length=characteristic_length)
    verdict = np.asarray(s) > EXACT_CONE_MARGIN
    return verdict if verdict.ndim else bool(verdict)
