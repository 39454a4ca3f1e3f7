"""Wrench resistance with bounded finger forces: how many times its weight a grasp holds.

Given contacts (metres) and a limit ``max_force`` (newtons) on each contact's normal
force, :func:`wrench_resistance` returns the largest ``alpha`` such that, for EVERY given
direction ``d_k`` (unit, in the object frame), the grasp can balance the weight
``alpha * mass * gravity * d_k`` acting at the reference point (the centre of mass):

    alpha_k = max alpha   subject to   G f + alpha * w_k = 0,
                                       f_i in contact i's cone,  f_n,i <= max_force,

and ``alpha = min_k alpha_k`` (0 when some direction cannot be resisted at all). ``G`` is
the grasp map in SI units (forces in N, torques in N m about ``center``; no characteristic
length). With ``wrenches=`` the task wrenches ``w_k`` (N, N m) replace the weights and
``alpha`` is the multiple of the task wrench set resisted. This is a bounded-force
version of the task-wrench checks of BODex (Chen et al., ICRA 2025) and DexGraspBench,
which solve a QP per external wrench; here the answer is a number, not a pass/fail.

Two cone models:

* ``method="lp"``: the linearized pyramids of :mod:`meshgrasp.statics.wrench` (inscribed; edge
  ``d_j`` has unit normal component, so contact ``i``'s normal force is the sum of its
  edge weights). For two spatial contacts the bounded grasp wrench set is written as
  inequalities once per grasp by projection (:mod:`meshgrasp.statics._minkowski`, exact,
  no solver) and each direction's ``alpha_k`` is where the ray ``-t w_k`` leaves it; other
  grasps get one HiGHS LP each, holding every direction with a shared ``alpha``;
* ``method="socp"``: the true cones, ``||f_t|| <= mu f_n`` and ``|tau| <= gamma f_n``
  (the soft-finger model of :mod:`meshgrasp.statics.closure_exact`), one Clarabel SOCP per grasp
  holding every direction.

The pyramid lies inside the cone, so the SOCP value is never below the LP value (a test
checks it). Both problems are homogeneous in the forces: ``alpha`` is proportional to
``max_force`` and inversely proportional to ``mass * gravity``.

The weight acts at ``center``: contacts at (or about) the centre of mass need no torque to
hold it, so their ``alpha`` is set by the force limit and the cones alone and can be large
(two frictional fingers pinching at the centre of mass hold many times the weight), as
statics says; contacts far from it must also balance the weight's torque and hold less.

A frictionless contact pushes along its normal only; two frictionless fingers squeezing a
sphere resist a weight along the squeeze axis (the lower finger carries it, up to
``max_force``) but no weight with a component across it: ``alpha = 0`` as soon as the
direction set has such a direction (the default set does).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive
from meshgrasp.statics import _minkowski
from meshgrasp.statics._lp import _highs
from meshgrasp.statics.wrench import tangent_basis, validate_contacts, wrench_matrix
from meshgrasp.tolerances import RESISTANCE_ZERO_TOL
from meshgrasp.typed import ArrayLike

__all__ = ["wrench_resistance", "default_directions", "METHODS"]

#: Accepted values of ``method``.
METHODS = ("lp", "socp")


def default_directions() -> np.ndarray:
    """The 26 directions of the weight tried by default: a cube's faces, edges, corners.

    Returns
    -------
    (26, 3) float64
        Unit vectors ``(i, j, k) / |(i, j, k)|`` for ``i, j, k in {-1, 0, 1}``, not all 0:
        the six axis directions first, then the twelve edge and eight corner directions.
    """
    grid = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                     if (i, j, k) != (0, 0, 0)], dtype=np.float64)
    grid = grid[np.argsort(np.abs(grid).sum(axis=1), kind="stable")]
    return grid / np.linalg.norm(grid, axis=1, keepdims=True)


def _task_wrenches(directions: Any, wrenches: Any, mass: float | None, gravity: float
                   ) -> np.ndarray:
    if wrenches is not None:
        if directions is not None:
            raise ValueError("give directions (weights) or wrenches (task wrenches), not both")
        w = as_float_array("wrenches", wrenches, ndim=(2,), last=(6,))
        if w.shape[0] < 1 or np.any(np.linalg.norm(w, axis=1) == 0):
            raise ValueError("wrenches must hold at least one nonzero (6,) wrench (N, N m)")
        return w
    if mass is None:
        raise ValueError("mass (kg) is required unless wrenches are given")
    m = check_positive("mass", mass, unit="kg")
    g = check_positive("gravity", gravity, unit="m/s^2")
    d = default_directions() if directions is None else as_float_array(
        "directions", directions, ndim=(2,), last=(3,))
    norms = np.linalg.norm(d, axis=1)
    if d.shape[0] < 1 or np.any(norms == 0):
        raise ValueError("directions must hold at least one nonzero (3,) direction")
    w = np.zeros((d.shape[0], 6))
    w[:, :3] = m * g * d / norms[:, None]
    return w


def _lp_one(W: np.ndarray, contacts: int, tasks: np.ndarray, fmax: float) -> float:
    """The LP optimum over all tasks at once; columns of ``W`` are SI generators.

    One LP with a shared ``t``: ``max t  s.t.  W y_k + t w_k = 0,  sum_{j in i} y_kj <=
    fmax,  y_k >= 0`` for every task ``k``. Each task's feasible set holds ``t = 0`` and
    shrinks the forces in proportion below its own optimum ``alpha_k``, so the optimum is
    ``min_k alpha_k`` (0 when a task is outside the wrench cone). One HiGHS solve per grasp
    instead of one per task: about half the time of the per-task dual simplex with basis
    reuse, whose bases rarely carried over between the 26 default directions.
    """
    d, K = W.shape
    g = K // contacts
    m = len(tasks)
    nc, nr = m * K + 1, m * (d + contacts)
    # column-major: y_kj holds W[:, j] in task k's equilibrium rows and a 1 in its contact's
    # normal-force row; t holds the tasks in every equilibrium row
    j = np.arange(K)
    eq_rows = np.arange(m)[:, None, None] * d + np.arange(d)[None, None, :]  # (m, 1, d)
    cap_rows = m * d + np.arange(m)[:, None] * contacts + (j // g)[None, :]  # (m, K)
    index = np.concatenate([np.broadcast_to(eq_rows, (m, K, d)), cap_rows[..., None]],
                           axis=-1).reshape(-1)
    value = np.broadcast_to(np.concatenate([W.T, np.ones((K, 1))], axis=1),
                            (m, K, d + 1)).reshape(-1)
    index = np.concatenate([index, np.arange(m * d)]).astype(np.int32)
    value = np.concatenate([value, tasks.reshape(-1)])
    start = np.r_[np.arange(0, m * K * (d + 1) + 1, d + 1), m * K * (d + 1) + m * d]
    cost = np.zeros(nc)
    cost[-1] = -1.0
    lo_row = np.r_[np.zeros(m * d), np.full(m * contacts, -np.inf)]
    up_row = np.r_[np.zeros(m * d), np.full(m * contacts, fmax)]
    h = _highs()
    h.passModel(nc, nr, len(value), 1, 1, 0.0, cost, np.zeros(nc), np.full(nc, np.inf),
                lo_row, up_row, start.astype(np.int32), index, value,
                np.zeros(nc, dtype=np.int32))
    h.run()
    if h.getModelStatus().name != "kOptimal":  # a solver failure: never overstate
        return 0.0
    return max(0.0, float(np.asarray(h.getSolution().col_value)[-1]))


def _lp_projection(points: np.ndarray, normals: np.ndarray, mu: np.ndarray, edges: int,
                   gamma: float, center: np.ndarray, tasks: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Two contacts: ``min_k alpha_k`` per grasp at unit ``max_force``, and where it holds.

    The pyramids (normal force at most 1) times the torsion interval, mapped by the grasp
    map, are projected to inequalities of the grasp wrench set; ``alpha_k`` is the exit of
    the ray ``-t w_k``. Exact where the grasp map has full rank (``full``).
    """
    C, d = _minkowski.pyramid_rows(mu, edges, gamma)
    C, d = _minkowski.block_rows(C, d)
    G = _minkowski.contact_maps(points, normals, center)
    A, rhs, live, full = _minkowski.project(G, C, d)
    return _minkowski.first_exit(A, rhs, live, -tasks), full


def _socp_one(points: np.ndarray, normals: np.ndarray, mu: np.ndarray, gamma: float,
              center: np.ndarray, tasks: np.ndarray, fmax: float) -> float:
    """One Clarabel SOCP holding every task: maximise alpha resisted by all of them."""
    import clarabel
    from scipy import sparse

    n = len(points)
    t1, t2 = tangent_basis(normals)
    basis = np.stack([normals, t1, t2], axis=1)  # (n, 3, 3): rows n, t1, t2
    r = points - center
    # grasp map columns of contact i: (f_n, f_t1, f_t2, tau) -> wrench
    G: np.ndarray = np.zeros((n, 4, 6))
    G[:, :3, :3] = basis
    G[:, :3, 3:] = np.cross(r[:, None, :], basis)
    G[:, 3, 3:] = normals
    G = G.reshape(4 * n, 6).T  # (6, 4n)
    m = len(tasks)
    nv = 4 * n * m + 1  # forces per task, then alpha
    a_col = nv - 1
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    b: list[Any] = []
    cones: list[Any] = []
    row = 0

    def put(rr: Any, cc: Any, vv: Any) -> None:
        rows.append(np.asarray(rr, dtype=np.int64).ravel())
        cols.append(np.asarray(cc, dtype=np.int64).ravel())
        vals.append(np.asarray(vv, dtype=np.float64).ravel())

    # equilibrium: G f_k + alpha w_k = 0 (zero cone: A x + s = 0, s = 0)
    gi, gj = np.nonzero(G)
    for k in range(m):
        put(row + gi, 4 * n * k + gj, G[gi, gj])
        put(row + np.arange(6), np.full(6, a_col), tasks[k])
        row += 6
    b.append(np.zeros(6 * m))
    zero_rows = 6 * m
    # frictionless contacts and no torsion: pin those variables (zero cone)
    pinned = [(k, i, c) for k in range(m) for i in range(n) for c in (1, 2) if mu[i] <= 0]
    pinned += [(k, i, 3) for k in range(m) for i in range(n) if gamma <= 0]
    for k, i, c in pinned:
        put(row, 4 * n * k + 4 * i + c, 1.0)
        row += 1
    b.append(np.zeros(len(pinned)))
    cones.append(clarabel.ZeroConeT(zero_rows + len(pinned)))
    # nonnegative: f_n <= fmax, f_n >= 0, gamma f_n +/- tau >= 0
    nonneg = 0
    for k in range(m):
        for i in range(n):
            base = 4 * n * k + 4 * i
            put(row, base, 1.0)  # fmax - f_n >= 0
            put(row + 1, base, -1.0)  # f_n >= 0
            b.append([fmax, 0.0])
            row += 2
            nonneg += 2
            if gamma > 0:
                put([row, row, row + 1, row + 1], [base, base + 3, base, base + 3],
                    [-gamma, -1.0, -gamma, 1.0])
                b.append([0.0, 0.0])
                row += 2
                nonneg += 2
    put(row, a_col, -1.0)  # alpha >= 0
    b.append([0.0])
    row += 1
    nonneg += 1
    cones.append(clarabel.NonnegativeConeT(nonneg))
    # second-order cones: ||(f_t1, f_t2)|| <= mu f_n
    for k in range(m):
        for i in range(n):
            if mu[i] <= 0:
                continue
            base = 4 * n * k + 4 * i
            put([row, row + 1, row + 2], [base, base + 1, base + 2], [-mu[i], -1.0, -1.0])
            b.append(np.zeros(3))
            row += 3
            cones.append(clarabel.SecondOrderConeT(3))
    A = sparse.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(row, nv))
    q = np.zeros(nv)
    q[a_col] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sparse.csc_matrix((nv, nv)), q, A,
                                    np.concatenate([np.ravel(x) for x in b]), cones, settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return 0.0
    return max(0.0, float(np.asarray(sol.x)[a_col]))


def wrench_resistance(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                      max_force: float, mass: float | None = None, torsion: float = 0.0,
                      gravity: float = 9.81, directions: ArrayLike | None = None,
                      wrenches: ArrayLike | None = None, center: ArrayLike | None = None,
                      num_edges: int = 8, method: str = "lp") -> Any:
    """Largest multiple of the weight (or task wrenches) resisted with bounded finger forces.

    See the module docstring for the problem and the two cone models.

    Parameters
    ----------
    points : (n, 3) or (b, n, 3) float64, metres
        Contact points (object frame).
    normals : same shape as ``points``
        Contact normals pointing INTO the object; normalized here.
    friction : float or (n,) or (b, n) float64
        Coulomb coefficient per contact, >= 0.
    max_force : float, newtons
        Limit on each contact's normal force, > 0.
    mass : float, kg
        The object's mass (required unless ``wrenches`` is given).
    torsion : float, metres
        Soft-finger torsional coefficient ``gamma`` (``|tau_n| <= gamma f_n``).
    gravity : float, m/s^2
    directions : (k, 3) float64, optional
        Directions of the weight in the object frame (normalized here); default
        :func:`default_directions` (26).
    wrenches : (k, 6) float64, optional
        Task wrenches ``(force N, torque N m about center)`` instead of weights.
    center : (3,) or (b, 3) float64, metres, optional
        Where the weight acts (the centre of mass) and torques are taken; default origin.
    num_edges : int
        Pyramid edges for ``method="lp"``.
    method : {"lp", "socp"}

    Returns
    -------
    float or (b,) float64
        ``alpha >= 0``, dimensionless (multiples of ``mass * gravity``, or of the task
        wrenches). 0 when some direction cannot be resisted.

    Raises
    ------
    ValueError
        Naming the parameter: as :func:`meshgrasp.wrench_matrix`, and ``max_force``,
        ``mass``, ``gravity`` not > 0, mis-shaped ``directions``/``wrenches``, both given,
        unknown ``method``.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    fmax = check_positive("max_force", max_force, unit="N")
    tasks = _task_wrenches(directions, wrenches, mass, gravity)
    m = check_int("num_edges", num_edges, minimum=3)
    pts, nrm, mu, m, gamma, c, _ = validate_contacts(points, normals, friction, m, torsion,
                                                     center, 1.0)
    if pts.shape[-1] != 3:
        raise ValueError(f"points must be spatial (n, 3) or (b, n, 3), got {pts.shape}")
    batched = pts.ndim == 3
    if not batched:
        pts, nrm, mu = pts[None], nrm[None], mu[None]
    b, n, _ = pts.shape
    cb = np.broadcast_to(c, (b, 3))
    out = np.zeros(b)
    if method == "lp":
        rest = np.arange(b)
        if n == 2:
            projected, full = _lp_projection(pts, nrm, mu, m, gamma, cb, tasks)
            full &= np.isfinite(projected)  # unbounded cannot happen: the LP decides then
            out[full] = fmax * projected[full]
            rest = np.flatnonzero(~full)
        if rest.size:
            W = wrench_matrix(pts[rest], nrm[rest], friction=mu[rest], num_edges=m,
                              torsion=gamma, center=cb[rest], characteristic_length=1.0)
            for j, i in enumerate(rest.tolist()):
                out[i] = _lp_one(W[j], n, tasks, fmax)
    else:
        for i in range(b):
            out[i] = _socp_one(pts[i], nrm[i], mu[i], gamma, cb[i], tasks, fmax)
    # Clarabel's alpha approaches 0 only to its tolerance (1e-13 where the LP has exact 0)
    scale = fmax / float(np.linalg.norm(tasks, axis=1).min())
    out[out < RESISTANCE_ZERO_TOL * scale] = 0.0
    return out if batched else float(out[0])
