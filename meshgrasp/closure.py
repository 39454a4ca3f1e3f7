"""Force-closure tests on wrench matrices (linearized cones).

A grasp with wrench matrix ``W`` (``d`` rows, ``K`` columns) is force closure when the
columns positively span ``R^d`` (chapter 3, section 3.2.3): ``rank(W) = d`` and some
strictly positive ``x`` has ``W x = 0``. Every method here decides the same quantity,

    t* = max t   subject to   W x = 0,   sum(x) = 1,   x >= t,

and calls the grasp force closure when ``rank(W) = d`` and ``t* > CLOSURE_MARGIN``
(``meshgrasp.tolerances``). ``x`` is not required to be nonnegative: when ``t* > 0`` it is
positive anyway, and when the grasp is not closure ``t* <= 0`` either way, so the verdict is
the textbook one and the LP is always feasible when ``null(W)`` is not orthogonal to ``1``.

Semantics of the tolerance. A claim of closure is never taken from a solver's word: the
solver's ``x`` is projected onto ``null(W)`` (through the SVD used for the rank test) and
the grasp is closure only when the projected vector, widened by a rigorous bound on the
projection's residual, still has every weight above ``CLOSURE_MARGIN`` times its sum.
So a closure verdict is a checked certificate; grasps within about the solvers' feasibility
tolerance (1e-7) of the boundary may be called not closure by one method and (rarely)
closure by another; everywhere else the three methods agree.

Fast certificates settle most grasps of a batch before any LP, and give the identical
verdict by construction:

* closure: the all-ones vector projected onto ``null(W)`` (and a few alternating
  projections from it) is a feasible point of the LP above; when it certifies
  ``t > CLOSURE_MARGIN`` the LP optimum does too;
* not closure: a direction ``c`` with ``c . w_j >= 0`` for every column proves that no
  strictly positive null combination exists (``sum_j x_j c . w_j = 0`` would force every
  ``c . w_j = 0``, i.e. ``rank(W) < d``). Candidates: Gilbert's minimum-norm-point
  iterates over conv(W), starting from the column mean.

Only the grasps neither certificate settles go to the solver. Batches of at least
``_LARGE_BATCH`` grasps run the certificates vectorised (more iterations); smaller ones go
grasp by grasp with plain 2-D numpy (fewer iterations), since numpy's per-call overhead
dominates there. Either way the final verdict is the certified one above. The theorems of
:mod:`meshgrasp.theorems` are NOT used here: they take contact geometry, not ``W``.
"""

from __future__ import annotations

import threading

import numpy as np

from meshgrasp._checks import as_float_array
from meshgrasp.tolerances import CLOSURE_MARGIN, RANK_TOL, RREF_PIVOT_TOL, VERTEX_SUPPORT_TOL

__all__ = ["is_force_closure", "closure_margin", "reduced_row_echelon", "balancing_support",
           "METHODS"]

#: Accepted values of ``method``.
METHODS = ("lp", "clarabel", "rref")

# Iterations of the cheap certificates (an LP costs ~0.2 ms per grasp). Batches of at
# least _LARGE_BATCH grasps run them vectorised; smaller ones grasp by grasp.
_PROJECTION_STEPS = 30  # alternating projections tried for a closure certificate
_GILBERT_STEPS = 40  # minimum-norm-point iterations for a separating direction
_SINGLE_PROJECTION_STEPS = 5
_SINGLE_GILBERT_STEPS = 8
_LARGE_BATCH = 32


# ----------------------------------------------------------------------------- input

def as_wrench_batch(W: object, name: str = "W") -> tuple[np.ndarray, bool]:
    """Validate a wrench matrix or batch; return ``(b, d, K)`` and whether it was batched."""
    arr = as_float_array(name, W, ndim=(2, 3))
    if arr.shape[-2] < 1:
        raise ValueError(f"{name} must have at least one row, got shape {arr.shape}")
    if arr.ndim == 2:
        return arr[None], False
    return arr, True


# ------------------------------------------------------------------ linear algebra

class _Spectrum:
    """Thin SVD of a batch, the rank verdict, and the null-space projector it gives."""

    def __init__(self, W: np.ndarray):
        b, d, K = W.shape
        self.W = W
        self.full = np.zeros(b, dtype=bool)
        self.Vt = np.zeros((b, min(d, K), K))
        self.smin = np.zeros(b)
        if K <= d:  # K columns can never positively span R^d
            return
        _, s, Vt = np.linalg.svd(W, full_matrices=False)
        self.Vt = Vt
        self.smin = s[:, -1]
        self.full = s[:, -1] > RANK_TOL * np.maximum(1.0, s[:, 0])

    def take(self, idx: np.ndarray) -> _Spectrum:
        out = object.__new__(_Spectrum)
        out.W, out.full = self.W[idx], self.full[idx]
        out.Vt, out.smin = self.Vt[idx], self.smin[idx]
        return out

    def project(self, x: np.ndarray) -> np.ndarray:
        """Orthogonal projection of ``x (b, K)`` onto ``null(W)`` (full-rank rows only)."""
        coef = np.einsum("bdk,bk->bd", self.Vt, x)
        return x - np.einsum("bdk,bd->bk", self.Vt, coef)

    def certified_margin(self, x: np.ndarray) -> np.ndarray:
        """A proven lower bound on ``t*`` from a candidate ``x (b, K)``.

        ``x`` is projected onto ``null(W)``; the projection's round-off residual ``r``
        moves the true null vector by at most ``|r| / s_min``, which is charged against
        the smallest weight and the sum.
        """
        K = x.shape[-1]
        xp = self.project(x)
        resid = np.linalg.norm(np.einsum("bdk,bk->bd", self.W, xp), axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            slack = resid / self.smin
            total = xp.sum(axis=-1) + np.sqrt(K) * slack
            t = (xp.min(axis=-1) - slack) / total
        return np.where(self.full & (total > 0) & np.isfinite(t), t, -np.inf)


def _closure_certificate(spec: _Spectrum) -> np.ndarray:
    """True where a cheap feasible point proves closure (identical to the LP verdict)."""
    b, _, K = spec.W.shape
    proven = np.zeros(b, dtype=bool)
    live = np.flatnonzero(spec.full)
    sub = spec.take(live)
    x = np.ones((live.size, K))
    for _ in range(_PROJECTION_STEPS):
        if live.size == 0:
            break
        xp = sub.project(x)
        ok = sub.certified_margin(xp) > CLOSURE_MARGIN
        proven[live[ok]] = True
        keep = ~ok
        live, xp, sub = live[keep], xp[keep], sub.take(keep)
        # Alternating projections between null(W) and {x >= a small positive floor}:
        # lift the weights that went negative and project again.
        floor = 0.3 * np.abs(xp).mean(axis=-1, keepdims=True)
        x = np.maximum(xp, floor)
    return proven


def _separation_certificate(W: np.ndarray) -> np.ndarray:
    """True where a direction ``c`` with ``c . w_j >= 0`` for all ``j`` proves non-closure.

    ``c`` runs through Gilbert's minimum-norm-point iterations (Frank–Wolfe with exact line
    search over conv(W), starting from the column mean): when the origin is outside the
    hull, ``c`` approaches the nearest hull point, which separates it.
    """
    b = W.shape[0]
    proven = np.zeros(b, dtype=bool)
    c = W.mean(axis=-1)
    live = np.arange(b)
    Wl = W
    for step in range(_GILBERT_STEPS + 1):
        proj = np.einsum("bd,bdk->bk", c, Wl)
        j = proj.argmin(axis=-1)
        rows = np.arange(len(j))
        ok = proj[rows, j] >= 0.0
        proven[live[ok]] = True
        if step == _GILBERT_STEPS or ok.all():
            break
        keep = ~ok
        live, Wl, c, j = live[keep], Wl[keep], c[keep], j[keep]
        w = Wl[np.arange(len(j)), :, j]
        delta = w - c
        dd = np.einsum("bd,bd->b", delta, delta)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.clip(-np.einsum("bd,bd->b", c, delta) / dd, 0.0, 1.0)
        lam = np.where(dd > 0, lam, 0.0)
        c = c + lam[:, None] * delta
    return proven


# ----------------------------------------------------------------------- solvers

_local = threading.local()


def _highs():
    """One silent HiGHS instance per thread, reused for every LP."""
    h = getattr(_local, "highs", None)
    if h is None:
        # highspy.Highs() enables callbacks, which prints the HiGHS banner before any
        # option can be set; the core class is silent once output_flag is off.
        from highspy._core import _Highs

        h = _Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")  # tiny dense LPs: presolve costs more than it saves
        h.setOptionValue("solver", "simplex")
        h.setOptionValue("simplex_strategy", 1)  # serial dual simplex
        h.setOptionValue("threads", 1)
        _local.highs = h
    return h


_structure_cache: dict[tuple, tuple] = {}


def _lp_structure(d: int, K: int) -> tuple:
    """Constant arrays of the t-LP in variables (s (K) >= 0, t free), x = s + t."""
    key = ("t", d, K)
    if key not in _structure_cache:
        nc, nr = K + 1, d + 1
        cost = np.zeros(nc)
        cost[K] = 1.0
        lo = np.zeros(nc)
        lo[K] = -np.inf
        up = np.full(nc, np.inf)
        rhs = np.zeros(nr)
        rhs[d] = 1.0
        start = np.arange(0, nr * nc + 1, nr, dtype=np.int32)
        index = np.tile(np.arange(nr, dtype=np.int32), nc)
        integrality = np.zeros(nc, dtype=np.int32)
        _structure_cache[key] = (nc, nr, cost, lo, up, rhs, start, index, integrality)
    return _structure_cache[key]


def _t_lp_matrix(W: np.ndarray) -> np.ndarray:
    """Dense ``(d + 1, K + 1)`` constraint matrix: ``[W, W 1; 1, K] (s, t) = (0, 1)``."""
    d, K = W.shape
    A = np.empty((d + 1, K + 1))
    A[:d, :K] = W
    A[:d, K] = W.sum(axis=1)
    A[d, :K] = 1.0
    A[d, K] = K
    return A


def _solve_highs_t(W: np.ndarray) -> np.ndarray | None:
    """``x`` maximizing ``t`` (HiGHS), or ``None`` when the LP has no optimum."""
    d, K = W.shape
    nc, nr, cost, lo, up, rhs, start, index, integ = _lp_structure(d, K)
    A = _t_lp_matrix(W)
    h = _highs()
    h.passModel(nc, nr, nr * nc, 1, -1, 0.0, cost, lo, up, rhs, rhs, start, index,
                A.T.ravel(), integ)
    h.run()
    if h.getModelStatus().name != "kOptimal":
        return None
    sol = np.asarray(h.getSolution().col_value)
    return sol[:K] + sol[K]


def _solve_clarabel_t(W: np.ndarray) -> np.ndarray | None:
    """The same LP through Clarabel's interior-point method."""
    import clarabel
    from scipy import sparse

    d, K = W.shape
    A = _t_lp_matrix(W)
    # Columns of [A; -I 0]: s_j has d + 2 entries (A column, then -1 in its nonneg row).
    data = np.empty((d + 2) * K + d + 1)
    rows = np.empty_like(data, dtype=np.int64)
    body = np.concatenate([A[:, :K], -np.ones((1, K))], axis=0)  # (d + 2, K)
    data[: (d + 2) * K] = body.T.ravel()
    base = np.tile(np.arange(d + 2), (K, 1))
    base[:, d + 1] = d + 1 + np.arange(K)
    rows[: (d + 2) * K] = base.ravel()
    data[(d + 2) * K:] = A[:, K]
    rows[(d + 2) * K:] = np.arange(d + 1)
    indptr = np.concatenate([np.arange(0, (d + 2) * K + 1, d + 2), [data.size]])
    Am = sparse.csc_matrix((data, rows, indptr), shape=(d + 1 + K, K + 1))
    P = sparse.csc_matrix((K + 1, K + 1))
    q = np.zeros(K + 1)
    q[K] = -1.0
    b = np.zeros(d + 1 + K)
    b[d] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(P, q, Am, b,
                                    [clarabel.ZeroConeT(d + 1), clarabel.NonnegativeConeT(K)],
                                    settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    z = np.asarray(sol.x)
    return z[:K] + z[K]


def reduced_row_echelon(A: np.ndarray, *, tol: float = RREF_PIVOT_TOL,
                        column_pivoting: bool = False) -> tuple[np.ndarray, list[int]]:
    """Gauss–Jordan reduced row echelon form with partial (row) or complete pivoting.

    Default (the textbook form): columns are scanned left to right; a column whose largest
    remaining entry is below ``tol * max(1, max|A|)`` gets no pivot (it joins ``S``).
    With ``column_pivoting``, each step takes the largest remaining entry of any column
    not yet pivoted, so nearly parallel columns (the edges of a cone with tiny friction)
    are not chosen as a basis, which made ``S`` blow up to ~1e6. Either way, permuting the
    pivot columns to the front gives the chapter's ``[I S]`` (eq. 3.23).

    Parameters
    ----------
    A : (m, n) float64
    tol : float
        Relative pivot threshold.
    column_pivoting : bool
        Choose the pivot column by magnitude instead of left to right.

    Returns
    -------
    R : (m, n) float64
        The reduced row echelon form (zero rows last); row ``i`` has a 1 in column
        ``pivots[i]``.
    pivots : list of int
        Pivot column of each nonzero row, in order (increasing unless
        ``column_pivoting``).
    """
    R = np.array(A, dtype=np.float64, copy=True)
    m, n = R.shape
    thresh = tol * max(1.0, float(np.abs(R).max(initial=0.0)))
    pivots: list[int] = []
    row = 0
    for step in range(n):
        if row == m:
            break
        if column_pivoting:
            sub = np.abs(R[row:])
            sub[:, pivots] = -1.0
            flat = int(np.argmax(sub))
            p, col = row + flat // n, flat % n
            if abs(R[p, col]) <= thresh:
                break
        else:
            col = step
            p = row + int(np.argmax(np.abs(R[row:, col])))
            if abs(R[p, col]) <= thresh:
                R[row:, col] = 0.0
                continue
        if p != row:
            R[[row, p]] = R[[p, row]]
        R[row] /= R[row, col]
        others = np.arange(m) != row
        R[others] -= np.outer(R[others, col], R[row])
        R[others, col] = 0.0
        pivots.append(col)
        row += 1
    return R, pivots


def _solve_rref(W: np.ndarray) -> np.ndarray | None:
    """The chapter's test: ``W -> [I S]``, then the LP of eq. 3.27.

    ``min mu`` subject to ``S w <= mu 1``, ``w >= 0``, ``mu >= mu_min = -1``; closure when
    ``mu* < 0``. The optimal ``w`` is then nudged strictly positive and mapped back to a
    null vector ``x`` of ``W`` (``x_B = -S w``, ``x_N = w``) for the common certificate.
    """
    d, K = W.shape
    R, piv = reduced_row_echelon(W, column_pivoting=True)
    if len(piv) < d:
        return None
    free = [j for j in range(K) if j not in set(piv)]
    S = R[:d, free]
    q = len(free)
    nc, nr = q + 1, d
    cost = np.zeros(nc)
    cost[q] = 1.0
    lo = np.zeros(nc)
    lo[q] = -1.0
    up = np.full(nc, np.inf)
    A = np.concatenate([S, -np.ones((d, 1))], axis=1)  # S w - mu <= 0
    h = _highs()
    h.passModel(nc, nr, nr * nc, 1, 1, 0.0, cost, lo, up, np.full(nr, -np.inf),
                np.zeros(nr), np.arange(0, nr * nc + 1, nr, dtype=np.int32),
                np.tile(np.arange(nr, dtype=np.int32), nc), A.T.ravel(),
                np.zeros(nc, dtype=np.int32))
    h.run()
    if h.getModelStatus().name != "kOptimal":
        return None
    sol = np.asarray(h.getSolution().col_value)
    w, mu = sol[:q], sol[q]
    if not mu < 0:
        return None
    # Sw <= mu < 0; adding eps keeps S(w + eps) <= mu / 2 and makes every weight > 0.
    eps = -mu / (2.0 * (np.abs(S).sum(axis=1).max() + 1.0))
    w = w + eps
    x = np.empty(K)
    x[piv] = -S @ w
    x[free] = w
    return x


_SOLVERS = {"lp": _solve_highs_t, "clarabel": _solve_clarabel_t, "rref": _solve_rref}


def _solve(method: str, Vt: np.ndarray) -> np.ndarray | None:
    """Run a solver on the orthonormal rows ``Vt (d, K)`` of ``W``'s thin SVD.

    ``Vt = S^-1 U^T W`` is row-equivalent to a full-rank ``W``: the same null space, the
    same LP and the same reduced row echelon form, but with every singular value 1. The
    solvers' tolerances are absolute, so on ``W`` itself they failed both ways: Clarabel
    gave up on a closure grasp with ``W`` scaled by 1e9, and HiGHS on ``W / max|W|`` (a
    near-collinear grasp, s_min / s_max ~ 2e-7) returned an ``x`` off the null space by
    more than the certificate tolerates. The certificate is still checked against ``W``.
    """
    return _SOLVERS[method](Vt)


# ------------------------------------------------------------------------- public

def _certified_one(W: np.ndarray, Vt: np.ndarray, smin: float, x: np.ndarray) -> float:
    """Single-matrix version of :meth:`_Spectrum.certified_margin`."""
    xp = x - Vt.T @ (Vt @ x)
    slack = float(np.linalg.norm(W @ xp)) / smin
    total = float(xp.sum()) + np.sqrt(xp.size) * slack
    if not total > 0:
        return -np.inf
    return (float(xp.min()) - slack) / total


def _decide_one(W: np.ndarray, method: str, certificates: bool) -> bool:
    """One grasp, with plain 2-D numpy: the batched machinery's overhead dominates here.

    Same rank test, certificates and final check as the batched path.
    """
    d, K = W.shape
    if K <= d:
        return False
    _, s, Vt = np.linalg.svd(W, full_matrices=False)
    smin = float(s[-1])
    if not smin > RANK_TOL * max(1.0, float(s[0])):
        return False
    if certificates:
        x = np.ones(K)
        for _ in range(_SINGLE_PROJECTION_STEPS):
            xp = x - Vt.T @ (Vt @ x)
            if _certified_one(W, Vt, smin, xp) > CLOSURE_MARGIN:
                return True
            x = np.maximum(xp, 0.3 * np.abs(xp).mean())
        c = W.mean(axis=1)
        for _ in range(_SINGLE_GILBERT_STEPS):
            proj = c @ W
            j = int(proj.argmin())
            if proj[j] >= 0.0:
                return False
            delta = W[:, j] - c
            dd = float(delta @ delta)
            if not dd > 0:
                break
            c = c + min(1.0, max(0.0, -float(c @ delta) / dd)) * delta
    sol = _solve(method, Vt)
    if sol is None or not np.all(np.isfinite(sol)):
        return False
    return _certified_one(W, Vt, smin, sol) > CLOSURE_MARGIN


def decide(Wb: np.ndarray, method: str = "lp", *, certificates: bool = True) -> np.ndarray:
    """Force-closure verdicts for a validated batch ``(b, d, K)`` (no input checks).

    Used by :mod:`meshgrasp.quality`; users call :func:`is_force_closure`. Small batches
    go grasp by grasp (:func:`_decide_one`), large ones through the vectorised
    certificates; the verdicts are the same.
    """
    b = Wb.shape[0]
    if b < _LARGE_BATCH:
        return np.array([_decide_one(W, method, certificates) for W in Wb], dtype=bool)
    spec = _Spectrum(Wb)
    verdict = np.zeros(b, dtype=bool)
    todo = np.flatnonzero(spec.full)
    if todo.size == 0:
        return verdict
    if certificates:
        sub = spec.take(todo)
        yes = _closure_certificate(sub)
        verdict[todo[yes]] = True
        rest = ~yes
        no = _separation_certificate(sub.W[rest])
        todo = todo[rest][~no]
    if todo.size == 0:
        return verdict
    xs = np.zeros((todo.size, Wb.shape[2]))
    found = np.zeros(todo.size, dtype=bool)
    for k, i in enumerate(todo):
        x = _solve(method, spec.Vt[i])
        if x is not None and np.all(np.isfinite(x)):
            xs[k], found[k] = x, True
    t = spec.take(todo).certified_margin(xs)
    verdict[todo] = found & (t > CLOSURE_MARGIN)
    return verdict


def is_force_closure(W, *, method: str = "lp"):
    """Decide force closure of a grasp from its wrench matrix.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        Wrench matrix (columns are contact wrench generators, e.g. from
        :func:`meshgrasp.wrench_matrix`); ``d`` is 6 spatial, 3 planar (any ``d >= 1``
        works).
    method : {"lp", "clarabel", "rref"}
        ``"lp"``: HiGHS (simplex) on the LP in the module docstring; ``"clarabel"``: the
        same LP by Clarabel's interior-point method; ``"rref"``: the chapter's test, the
        reduced row echelon form ``[I S]`` then the LP of eq. 3.27. All three share the
        rank test, the cheap certificates and the final check (module docstring).

    Returns
    -------
    bool or (b,) bool
        True where the columns positively span ``R^d``. Degenerate sets (rank < d,
        ``K <= d``, duplicate or collinear contacts) are False, silently.

    Raises
    ------
    ValueError
        ``W`` not 2- or 3-dimensional or not finite; unknown ``method``.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    Wb, batched = as_wrench_batch(W)
    verdict = decide(Wb, method)
    return verdict if batched else bool(verdict[0])


def closure_margin(W) -> float | np.ndarray:
    """The LP optimum ``t*`` (module docstring): > 0 inside, <= 0 outside closure.

    A measure of how far the grasp is from the closure boundary in the LP's own scale
    (weights normalized to sum to one); ``-inf`` when ``rank(W) < d`` or the LP has no
    optimum. Always solves the LP (HiGHS), no certificates.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64

    Returns
    -------
    float or (b,) float64
    """
    Wb, batched = as_wrench_batch(W)
    spec = _Spectrum(Wb)
    out = np.full(Wb.shape[0], -np.inf)
    for i in np.flatnonzero(spec.full):
        x = _solve("lp", spec.Vt[i])  # same LP, well conditioned (see _solve)
        if x is not None:
            out[i] = x.min() / x.sum()
    return out if batched else float(out[0])


def balancing_support(W: np.ndarray, rng: np.random.Generator, *, max_size: int,
                      tries: int = 8) -> np.ndarray | None:
    """Columns of ``W`` that balance with strictly positive weights and span ``R^d``.

    A vertex of the balance polytope ``{x >= 0 : W x = 0, sum(x) = 1}`` has at most
    ``d + 1`` nonzero weights (Caratheodory): those columns balance with positive weights,
    so when they also have rank ``d`` they are force closure on their own. A random cost
    picks a random vertex (dual simplex returns vertices); up to ``tries`` vertices are
    drawn until one has rank ``d`` and at most ``max_size`` columns.

    Parameters
    ----------
    W : (d, K) float64
        Wrench matrix (validated by the caller).
    rng : numpy.random.Generator
        Source of the random costs.
    max_size : int
        Largest support accepted.
    tries : int
        Vertices drawn at most.

    Returns
    -------
    (s,) int or None
        Column indices of the support, or None when the polytope is empty (no subset
        balances) or no drawn vertex qualified.
    """
    from scipy.optimize import linprog

    d, K = W.shape
    a_eq = np.vstack([W, np.ones((1, K))])
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    for _ in range(tries):
        res = linprog(rng.random(K), A_eq=a_eq, b_eq=b_eq, bounds=(0, None),
                      method="highs-ds")
        if res.status != 0:
            return None
        support = np.flatnonzero(res.x > VERTEX_SUPPORT_TOL * res.x.max())
        if len(support) <= max_size and np.linalg.matrix_rank(W[:, support]) == d:
            return support
    return None
