"""Force-closure tests on wrench matrices (linearized cones).

A grasp with wrench matrix ``W`` (``d`` rows, ``K`` columns) is force closure when the
columns positively span ``R^d`` (chapter 3, section 3.2.3): ``rank(W) = d`` and some
strictly positive ``x`` has ``W x = 0``. Every method here decides the same quantity,

    t* = max t   subject to   W x = 0,   sum(x) = 1,   x >= t,

and calls the grasp force closure when ``rank(W) = d`` and ``t* > CLOSURE_MARGIN``
(``meshgrasp.tolerances``). ``x`` is not required to be nonnegative: when ``t* > 0`` it is
positive anyway, and when the grasp is not closure ``t* <= 0`` either way, so the verdict is
the textbook one and the LP is always feasible when ``null(W)`` is not orthogonal to ``1``.

Semantics of the tolerance. A claim of closure is never taken from a solver's word, nor
from any floating-point number as if it were exact: a candidate ``x`` proves closure only
when ``(min x - delta) / (sum x + sqrt(K) delta) > CLOSURE_MARGIN``, where ``delta``
bounds the distance from ``x`` to an exact null vector of ``W`` (its residual ``|W x|``
plus that product's rounding error, over a lower bound on ``W``'s smallest singular
value). So a closure verdict is a checked certificate; grasps within about the solvers'
feasibility tolerance (1e-7) of the boundary may be called not closure by one method and
(rarely) closure by another; everywhere else the three methods agree. The rank test is
relative (``s_min > RANK_TOL s_max``), and ``W`` is rescaled by a power of two where its
magnitude would under- or overflow, so ``c W`` gets the verdict of ``W`` for any
``c > 0``.

The verdict of a full-rank grasp is: closure exactly when one of a fixed list of
candidates certifies, the all-ones vector projected onto ``null(W)`` and
``_PROJECTION_STEPS - 1`` alternating projections from it, then the solver's optimum.
Each candidate is computed from its own grasp with batch-independent arithmetic (stacked
``matmul``, row-wise reductions), and candidates are skipped only where a rigorous
refutation shows that none can certify: a direction ``c`` with ``c . w_j`` bounded below
(weak duality gives ``t* <= CLOSURE_MARGIN / 2``, checked with its rounding error), from
Gilbert's minimum-norm-point iterates over conv(W) or from the t-LP's duals. So a grasp
gets the same verdict alone and in a batch of any size, whichever candidates were
actually computed. Batches of at least ``_LARGE_BATCH`` grasps try all projections and
refutations vectorised before any LP; smaller ones go to the LP sooner, since numpy's
per-call overhead dominates there (see :func:`decide`). The theorems of
:mod:`meshgrasp.statics.theorems` are NOT used here: they take contact geometry, not ``W``.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from meshgrasp._checks import as_float_array
from meshgrasp.tolerances import CLOSURE_MARGIN, RANK_TOL, RREF_PIVOT_TOL, VERTEX_SUPPORT_TOL

__all__ = ["is_force_closure", "closure_margin", "reduced_row_echelon", "balancing_support",
           "METHODS"]

#: Accepted values of ``method``.
METHODS = ("lp", "clarabel", "rref")

# Iterations of the cheap certificates (an LP costs ~0.2 ms per grasp). The projections
# are closure candidates: with the solver's optimum they define the verdict (module
# docstring), so their number is the same for every batch size. Refutations only save
# work, so their number may differ.
_PROJECTION_STEPS = 30  # alternating projections: the closure candidates (decide)
_GILBERT_STEPS = 40  # minimum-norm-point iterations refuting closure (large batches)
_LAZY_PROJECTION_STEPS = 5  # batches under _LARGE_BATCH grasps: projections before the LP
_LAZY_GILBERT_STEPS = 8  # ... and Gilbert iterations (plain 2-D numpy, grasp by grasp)
_LARGE_BATCH = 32

_EPS = float(np.finfo(np.float64).eps)
_TINY = float(np.finfo(np.float64).tiny)
# The computed singular values of W are those of W + E with ||E|| <= p eps s_max, p a
# small multiple of the matrix size (LAPACK's backward stability; Weyl's inequality then
# bounds the error of s_min). This is p / (d + K), generous.
_SVD_SLACK = 8.0


def _dot_error(n: int) -> float:
    """Relative error bound of an ``n``-term float64 dot product (Higham's ``gamma_n``)."""
    return (n + 2) * _EPS / (1.0 - (n + 2) * _EPS)


# ----------------------------------------------------------------------------- input

def as_wrench_batch(W: object, name: str = "W") -> tuple[np.ndarray, bool]:
    """Validate a wrench matrix or batch; return ``(b, d, K)`` and whether it was batched."""
    arr = as_float_array(name, W, ndim=(2, 3))
    if arr.shape[-2] < 1:
        raise ValueError(f"{name} must have at least one row, got shape {arr.shape}")
    if arr.ndim == 2:
        return arr[None], False
    return arr, True


def unit_scale(Wb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Wb (b, d, K)`` scaled per grasp by a power of two to ``max|W|`` in [0.5, 1).

    Every verdict is invariant under positive scaling of ``W`` and epsilon scales with it;
    a power of two scales exactly, so ``W`` and ``2^k W`` get the same verdict bit for bit,
    and ``W`` of any magnitude (1e-300 to 1e300) stays away from underflow and overflow.

    Returns
    -------
    scaled : (b, d, K) float64
    exponent : (b,) int
        ``Wb = ldexp(scaled, exponent)``.
    """
    top = np.abs(Wb).max(axis=(1, 2), initial=0.0)
    _, exponent = np.frexp(top)  # top = f 2^e with f in [0.5, 1); 0 gives e = 0
    return np.ldexp(Wb, -exponent[:, None, None]), exponent


# ------------------------------------------------------------------ linear algebra
#
# Products are stacked ``np.matmul`` (the same kernel on every slice) and reductions run
# along each grasp's own row, so a grasp's numbers do not depend on the batch it is in
# or on its size (tests check this bit for bit).


def _dot(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A (b, m, n) @ x (b, n) -> (b, m)`` per grasp."""
    return np.matmul(A, x[..., None])[..., 0]

class _Spectrum:
    """Thin SVD of a (unit-scaled) batch, the rank verdict, and what the certificates use.

    Attributes (``b`` grasps, ``r = min(d, K)``): ``W (b, d, K)``; ``full (b,)``
    the rank verdict; ``U (b, d, r)``, ``s (b, r)``, ``Vt (b, r, K)``;
    ``inv_smin (b,)``, ``1 / s_min`` rounded up from a lower bound on ``s_min``.
    """

    __slots__ = ("W", "full", "U", "s", "Vt", "inv_smin", "delta_floor", "_WT", "_col_abs")

    def __init__(self, W: np.ndarray):
        b, d, K = W.shape
        r = min(d, K)
        self.W = W
        self._WT = self._col_abs = None
        if K <= d:  # K columns can never positively span R^d
            self.full = np.zeros(b, dtype=bool)
            self.U, self.s = np.zeros((b, d, r)), np.zeros((b, r))
            self.Vt = np.zeros((b, r, K))
            self.inv_smin = self.delta_floor = np.zeros(b)
            return
        # The rank tolerance is relative to W's own scale (s_max), so the verdict does not
        # change when W is scaled. smin is a lower bound on the float W's true s_min.
        slack = _SVD_SLACK * (d + K) * _EPS
        if b == 1:  # the same gufunc loop on one matrix, without the stacked-call overhead
            U, s, Vt = np.linalg.svd(W[0], full_matrices=False)
            self.U, self.s, self.Vt = U[None], s[None], Vt[None]
            top, low = float(s[0]), float(s[-1])
            smin = low - slack * top
            full = low > RANK_TOL * top and smin > 0
            self.full = np.array([full])
            self.inv_smin = np.array([(1.0 + 8.0 * _EPS) / smin if full else 1.0])
            frob = math.sqrt(float(s @ s))
        else:
            self.U, self.s, self.Vt = np.linalg.svd(W, full_matrices=False)
            s = self.s
            smin = s[:, -1] - slack * s[:, 0]
            self.full = (s[:, -1] > RANK_TOL * s[:, 0]) & (smin > 0)
            self.inv_smin = (1.0 + 8.0 * _EPS) / np.where(self.full, smin, 1.0)
            frob = np.sqrt((s * s).sum(axis=-1))
        # What |W y| may exceed its computed value by, for max|y| <= 1: the rounding bound
        # gamma_K || sum_j |W_ij| || <= gamma_K sqrt(K) ||W||_F (||W||_F from s, with room
        # for its own error), underflow in the product, and sqrt(d tiny) for the squares
        # of a residual below ~1e-154, which underflow.
        self.delta_floor = (_dot_error(K) * math.sqrt(K) * (1.0 + slack) * frob
                            + math.sqrt(d * _TINY) + K * _TINY)
        if b == 1:
            self.delta_floor = np.array([self.delta_floor])

    def take(self, idx: np.ndarray, names: tuple[str, ...] = __slots__) -> _Spectrum:
        """The grasps ``idx``; only the attributes ``names`` are copied (the rest None)."""
        out = object.__new__(_Spectrum)
        for name in self.__slots__:
            value = getattr(self, name) if name in names else None
            setattr(out, name, None if value is None else value[idx])
        return out

    @property
    def WT(self) -> np.ndarray:
        """``(b, K, d)`` the transposes of ``W``, contiguous (computed when first needed)."""
        if self._WT is None:
            self._WT = np.ascontiguousarray(self.W.transpose(0, 2, 1))
        return self._WT

    @property
    def col_abs(self) -> np.ndarray:
        """``(b, K)`` ``sum_i |W_ij|`` (computed once, when first needed)."""
        if self._col_abs is None:
            self._col_abs = np.abs(self.W).sum(axis=1)
        return self._col_abs

    def project(self, x: np.ndarray) -> np.ndarray:
        """Orthogonal projection of ``x (b, K)`` onto ``null(W)`` (full-rank rows only)."""
        return x - np.matmul(_dot(self.Vt, x)[:, None, :], self.Vt)[:, 0]

    def _unit_residual(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``y = x / max|x|`` and ``delta``: ``y`` is within ``delta`` of an exact null
        vector of ``W`` (:meth:`certifies`). ``x`` must be finite."""
        top = np.abs(x).max(axis=-1, keepdims=True)
        y = x / np.maximum(top, _TINY)  # a zero x stays zero and certifies nothing
        r = _dot(self.W, y)
        return y, (np.sqrt((r * r).sum(axis=-1)) + self.delta_floor) * self.inv_smin

    def certifies(self, x: np.ndarray) -> np.ndarray:
        """True where the candidate ``x (b, K)`` proves ``t* > CLOSURE_MARGIN``.

        ``y = x / max|x|`` (the same direction at unit scale, so nothing below underflows)
        is within ``delta = |W y| / s_min`` of an exact null vector ``z`` of ``W`` (the
        part of ``y`` in the row space is moved by ``W`` at least ``s_min``), so
        ``t* >= min z / sum z >= (min y - delta) / (sum y + sqrt(K) delta)``. ``|W y|`` is
        bounded by the computed product plus its rounding error (``gamma_K
        || sum_j |W_ij| ||``, plus underflow) and ``s_min`` from below, so a round-off
        residual is never divided as if it were exact; the margin is widened by the
        rounding of this test itself.
        """
        K = self.W.shape[2]
        y, delta = self._unit_residual(x)
        m = CLOSURE_MARGIN * (1.0 + (K + 8) * _EPS) / (1.0 - 4.0 * _EPS)
        # (min y - delta) / (sum y + sqrt(K) delta) > m, with the denominator positive
        return self.full & (y.min(axis=-1) - (1.0 + m * np.sqrt(K)) * delta
                            > m * y.sum(axis=-1))

    def certified_t(self, x: np.ndarray) -> np.ndarray:
        """The proven lower bound on ``t*`` of :meth:`certifies` itself, ``(b,)``; ``-inf``
        where it is not positive."""
        K = self.W.shape[2]
        y, delta = self._unit_residual(x)
        lo = (y.min(axis=-1) - delta) * (1.0 - 2.0 * _EPS)
        hi = (y.sum(axis=-1) + np.sqrt(K) * delta) * (1.0 + (K + 4) * _EPS)
        return np.divide(lo, hi, out=np.full(lo.shape, -np.inf), where=self.full & (lo > 0))


_PROJECTOR = ("W", "full", "Vt", "inv_smin", "delta_floor")  # what the loop below reads


def _closure_certificate(spec: _Spectrum, steps: int, x: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Projection candidates: True where one proves ``t* > CLOSURE_MARGIN``.

    Candidate ``k`` is the ``k``-th iterate of alternating projections between ``null(W)``
    and ``{x >= a positive floor}``, started from the all-ones vector, each checked by the
    rigorous :meth:`_Spectrum.certifies`. Every iterate is a function of its own grasp
    only (batch-independent arithmetic).

    Parameters
    ----------
    spec : _Spectrum
        The grasps (all full rank).
    steps : int
        Candidates tried.
    x : (b, K) float64, optional
        Iterates returned by an earlier call, to try the next ``steps`` candidates.

    Returns
    -------
    proven : (b,) bool
    x : (b, K) float64
        Each grasp's next iterate (meaningless for the proven ones).
    """
    b, _, K = spec.W.shape
    proven = np.zeros(b, dtype=bool)
    state = np.ones((b, K)) if x is None else x.copy()
    live = np.arange(b)
    sub, x = spec, state
    for _ in range(steps):
        xp = sub.project(x)
        # certifies() needs min x > 0: skip it (the costly part) when no row has that
        if xp.min(axis=-1).max() > 0:
            ok = sub.certifies(xp)
            hits = np.count_nonzero(ok)
            if hits:
                proven[live[ok]] = True
                if hits == live.size:
                    return proven, state
                keep = ~ok
                live, xp, sub = live[keep], xp[keep], sub.take(keep, _PROJECTOR)
        x = _lift(xp)
    state[live] = x
    return proven, state


def _lift(xp: np.ndarray) -> np.ndarray:
    """The next alternating-projection iterate from ``xp (b, K)``: lift the weights below
    0.3 times their mean magnitude and rescale (so round-off never shrinks into
    subnormals: it then looked like a positive null vector). An all-zero projection
    restarts from a constant vector."""
    scale = np.abs(xp).sum(axis=-1, keepdims=True)
    return np.maximum(xp / np.maximum(scale, _TINY), 0.3 / xp.shape[-1])


def _refutation_bound(a: np.ndarray, top: np.ndarray, col_abs: np.ndarray, d: int
                      ) -> np.ndarray:
    """True where the computed ``a = c . W (..., K)`` (``top = max|c|``) proves
    ``t* <= CLOSURE_MARGIN / 2`` (:func:`_refutes`)."""
    K = a.shape[-1]
    a = a - (_dot_error(d) * top * col_abs + d * _TINY)
    delta = np.maximum(0.0, -a.min(axis=-1))
    total = a.sum(axis=-1) - _dot_error(K) * np.abs(a).sum(axis=-1)
    return (total > 0) & (delta * (1.0 + 4.0 * _EPS) <= 0.5 * CLOSURE_MARGIN * total)


def _refutes(c: np.ndarray, spec: _Spectrum | _Columns) -> np.ndarray:
    """True where ``c (b, d)`` proves ``t* <= CLOSURE_MARGIN / 2`` (so no candidate can
    certify closure).

    For any ``x`` with ``W x = 0``, ``sum(x) = 1`` and ``x >= t >= 0``, writing
    ``a_j = c . w_j`` and ``delta = max(0, -min_j a_j)``: ``0 = sum_j x_j a_j =
    sum_j (x_j - t) a_j + t sum_j a_j >= -delta + t sum_j a_j``, so
    ``t* <= delta / sum_j a_j`` when that sum is positive (weak duality; ``delta = 0`` is
    a separating direction, ``t* <= 0``). Each computed ``a_j`` is lowered by its
    rounding error bound (``gamma_d max|c| sum_i |W_ij|``, plus underflow) and the sum by
    its own, so any nonzero ``c``, however it was found and in whatever arithmetic, gives
    a valid bound.
    """
    top = np.abs(c).max(axis=-1, keepdims=True)
    a = _dot(spec.WT, c)
    return (top[:, 0] > 0) & _refutation_bound(a, top, spec.col_abs, spec.W.shape[1])


def _gilbert_refutes_one(W: np.ndarray, steps: int) -> bool:
    """:func:`_separation_certificate` for one grasp ``W (d, K)`` in plain 2-D numpy.

    A refutation is a proof whatever arithmetic found ``c``, so this cheaper loop gives
    the same verdicts as the batched one (only, sometimes, after more work).
    """
    c = W.mean(axis=1)
    d = W.shape[0]
    for step in range(steps + 1):
        proj = c @ W
        j = int(proj.argmin())
        if proj[j] >= 0:  # worth the rigorous check
            top = float(np.abs(c).max())
            if top > 0 and _refutation_bound(proj, top, np.abs(W).sum(axis=0), d):
                return True
        if step == steps:
            return False
        delta = W[:, j] - c
        dd = float(delta @ delta)
        if not dd > 0:
            return False
        c = c + min(1.0, max(0.0, -float(c @ delta) / dd)) * delta
    return False


class _Columns:
    """The part of a :class:`_Spectrum` that :func:`_refutes` reads, cheap to subset."""

    __slots__ = ("W", "WT", "col_abs")

    def __init__(self, W: np.ndarray, WT: np.ndarray, col_abs: np.ndarray):
        self.W, self.WT, self.col_abs = W, WT, col_abs

    def take(self, idx: np.ndarray) -> _Columns:
        return _Columns(self.W[idx], self.WT[idx], self.col_abs[idx])


def _separation_certificate(spec: _Columns, steps: int) -> np.ndarray:
    """True where a direction ``c`` proves that no candidate can certify (:func:`_refutes`).

    The directions tried are Gilbert's minimum-norm-point iterates (Frank–Wolfe with exact
    line search over conv(W), starting from the column mean): when the origin is outside
    the hull, they approach the nearest hull point, which separates it.
    """
    b, d, _ = spec.W.shape
    proven = np.zeros(b, dtype=bool)
    c = spec.W.mean(axis=-1)
    live = np.arange(b)
    sub = spec
    for step in range(steps + 1):
        a = _dot(sub.WT, c)
        # The rigorous check (_refutes) only where it can pass: every c . w_j >= 0 (a
        # refutation with a small negative c . w_j is left to the LP's duals).
        maybe = np.nonzero(a.min(axis=-1) >= 0)[0]
        if maybe.size:
            cm = c[maybe]
            top = np.abs(cm).max(axis=-1, keepdims=True)
            ok = np.zeros(live.size, dtype=bool)
            ok[maybe] = (top[:, 0] > 0) & _refutation_bound(a[maybe], top,
                                                            sub.col_abs[maybe], d)
            if ok.any():
                proven[live[ok]] = True
                keep = ~ok
                if not keep.any():
                    break
                live, c, a, sub = live[keep], c[keep], a[keep], sub.take(keep)
        if step == steps:
            break
        j = a.argmin(axis=-1)
        delta = sub.W[np.arange(len(j)), :, j] - c
        dd = (delta * delta).sum(axis=-1)
        num = -(c * delta).sum(axis=-1)
        lam = np.divide(num, dd, out=np.zeros_like(dd), where=dd > 0)
        c = c + np.clip(lam, 0.0, 1.0)[:, None] * delta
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
    return _solve_highs_t_dual(W)[0]


def _solve_highs_t_dual(W: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The t-LP's ``x`` and the duals ``c (d,)`` of its ``W x = 0`` rows, or ``None``s.

    At the optimum ``c . w_j >= -t*`` for every column (dual feasibility), so when
    ``t* < 0``, ``c`` is a separating direction, and it refutes closure near the
    boundary too (:func:`_refutes`).
    """
    d, K = W.shape
    nc, nr, cost, lo, up, rhs, start, index, integ = _lp_structure(d, K)
    A = _t_lp_matrix(W)
    h = _highs()
    h.passModel(nc, nr, nr * nc, 1, -1, 0.0, cost, lo, up, rhs, rhs, start, index,
                A.T.ravel(), integ)
    h.run()
    if h.getModelStatus().name != "kOptimal":
        return None, None
    sol = h.getSolution()
    x = np.asarray(sol.col_value)
    c = np.asarray(sol.row_dual)[:d] if sol.dual_valid else None
    return x[:K] + x[K], c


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

def _solver_candidates(method: str, spec: _Spectrum, todo: np.ndarray, *,
                       duals: bool) -> tuple[np.ndarray, np.ndarray]:
    """Solver optima for the grasps ``todo`` of ``spec``, and their refutations.

    Returns ``x (n, K)`` (zero where a solve failed, which certifies nothing) and, with
    ``duals``, True where the t-LP's duals refute closure (:func:`_refutes`; for methods
    other than ``"lp"`` the t-LP is solved for them only where the optimum does not
    certify). The duals ``c`` belong to ``Vt = S^-1 U^T W``: ``c . v_j = (U S^-1 c) . w_j``,
    and the refutation is checked on ``W`` itself.
    """
    K = spec.W.shape[2]
    xs = np.zeros((todo.size, K))
    refuted = np.zeros(todo.size, dtype=bool)
    lp_dual = duals and method == "lp"
    for k, i in enumerate(todo):
        x, c = _solve_highs_t_dual(spec.Vt[i]) if lp_dual else (_solve(method, spec.Vt[i]), None)
        if x is not None and np.all(np.isfinite(x)):
            xs[k] = x
        if not duals or (x is not None and x.min() > 0):  # may certify: no refutation
            continue
        if c is None and not lp_dual:
            c = _solve_highs_t_dual(spec.Vt[i])[1]
        if c is not None and np.all(np.isfinite(c)):
            cw = spec.U[i] @ (c / spec.s[i])
            top = float(np.abs(cw).max())
            refuted[k] = top > 0 and bool(_refutation_bound(
                cw @ spec.W[i], top, np.abs(spec.W[i]).sum(axis=0), spec.W.shape[1]))
    return xs, refuted


def _decide_one(spec: _Spectrum, method: str) -> bool:
    """:func:`decide`'s lazy order for one grasp (``spec`` of one full-rank grasp), with
    the same candidate arithmetic and none of the batch bookkeeping."""
    x = np.ones((1, spec.W.shape[2]))
    for _ in range(_LAZY_PROJECTION_STEPS):
        xp = spec.project(x)
        if xp.min() > 0 and spec.certifies(xp)[0]:
            return True
        x = _lift(xp)
    if _gilbert_refutes_one(spec.W[0], _LAZY_GILBERT_STEPS):
        return False
    xs, refuted = _solver_candidates(method, spec, np.zeros(1, dtype=np.intp), duals=True)
    if spec.certifies(xs)[0]:
        return True
    if refuted[0]:
        return False
    more, _ = _closure_certificate(spec, _PROJECTION_STEPS - _LAZY_PROJECTION_STEPS, x)
    return bool(more[0])


def decide(Wb: np.ndarray, method: str = "lp", *, certificates: bool = True) -> np.ndarray:
    """Force-closure verdicts for a validated batch ``(b, d, K)`` (no input checks).

    Used by :mod:`meshgrasp.statics.quality`; users call :func:`is_force_closure`.

    With ``certificates``, a full-rank grasp is closure exactly when one of a fixed list of
    candidates certifies ``t* > CLOSURE_MARGIN`` (:meth:`_Spectrum.certifies`): the
    ``_PROJECTION_STEPS`` iterates of :func:`_closure_certificate` and the solver's
    optimum. Each candidate is computed from its own grasp with batch-independent
    arithmetic, and a candidate is skipped only where a rigorous proof of
    ``t* <= CLOSURE_MARGIN / 2`` (:func:`_refutes`) shows it cannot certify, so the
    verdict of a grasp does not depend on the batch it is in. Batches of at least
    ``_LARGE_BATCH`` grasps try every projection first and refute with
    ``_GILBERT_STEPS`` Gilbert iterations (steps are cheap there); smaller ones try
    ``_LAZY_PROJECTION_STEPS`` projections and ``_LAZY_GILBERT_STEPS`` Gilbert steps, then
    the solver, then the t-LP's duals as a refutation, and only the grasps still
    undecided get the remaining projections (one LP costs less than numpy's per-step
    overhead there; one grasp alone goes through :func:`_decide_one`, the same order
    without the batch bookkeeping). Without ``certificates``: the solver's optimum only.
    """
    b = Wb.shape[0]
    top = np.abs(Wb).max(axis=(1, 2), initial=0.0) if b > 1 else np.abs(Wb).max(initial=0.0)
    if not (2.0**-256 < top.min() and top.max() < 2.0**256):
        Wb, _ = unit_scale(Wb)  # else scaling by 2^k would change no bit of any verdict
    spec = _Spectrum(Wb)
    if b == 1 and certificates:
        return np.array([bool(spec.full[0]) and _decide_one(spec, method)])
    verdict = np.zeros(b, dtype=bool)
    todo = np.nonzero(spec.full)[0]
    if todo.size == 0:
        return verdict
    if not certificates:
        xs, _ = _solver_candidates(method, spec, todo, duals=False)
        verdict[todo] = spec.take(todo, _PROJECTOR).certifies(xs)
        return verdict
    eager = b >= _LARGE_BATCH
    sub = spec if todo.size == b else spec.take(todo)
    yes, state = _closure_certificate(sub, _PROJECTION_STEPS if eager else
                                      _LAZY_PROJECTION_STEPS)
    verdict[todo[yes]] = True
    rest = np.nonzero(~yes)[0]
    if rest.size == 0:
        return verdict
    if eager:
        no = _separation_certificate(_Columns(sub.W[rest], sub.WT[rest], sub.col_abs[rest]),
                                     _GILBERT_STEPS)
    else:
        no = np.fromiter((_gilbert_refutes_one(sub.W[i], _LAZY_GILBERT_STEPS) for i in rest),
                         dtype=bool, count=rest.size)
    rest = rest[~no]
    if rest.size == 0:
        return verdict
    xs, refuted = _solver_candidates(method, sub, rest, duals=not eager)
    yes = (sub if rest.size == todo.size else sub.take(rest, _PROJECTOR)).certifies(xs)
    verdict[todo[rest[yes]]] = True
    if eager:
        return verdict
    # Lazy: the projections not yet tried, where nothing proved they cannot certify.
    rest = rest[~yes & ~refuted]
    if rest.size and _PROJECTION_STEPS > _LAZY_PROJECTION_STEPS:
        more, _ = _closure_certificate(sub.take(rest, _PROJECTOR),
                                       _PROJECTION_STEPS - _LAZY_PROJECTION_STEPS, state[rest])
        verdict[todo[rest[more]]] = True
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
        ``W`` not 2- or 3-dimensional, complex or not finite; unknown ``method``.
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
    spec = _Spectrum(unit_scale(Wb)[0])
    out = np.full(Wb.shape[0], -np.inf)
    for i in np.flatnonzero(spec.full):
        x = _solve("lp", spec.Vt[i])  # same LP, well conditioned (see _solve)
        if x is not None:
            out[i] = x.min() / x.sum()
    return out if batched else float(out[0])


def certified_lp_margin(W: np.ndarray) -> float:
    """A proven lower bound on the LP optimum ``t*`` of one validated ``W (d, K)``.

    The t-LP's optimum (HiGHS, on the orthonormal rows of ``W``'s SVD), checked like every
    closure certificate here (rank, residual, rounding): a positive value proves that the
    columns positively span ``R^d``, whatever its size. ``-inf`` where nothing is proven.
    Used by :mod:`meshgrasp.statics.closure_exact`, whose pyramids are inscribed in its cones.
    """
    top = np.abs(W).max(initial=0.0)
    Wb = unit_scale(W[None])[0] if not 2.0**-256 < top < 2.0**256 else W[None]
    spec = _Spectrum(Wb)
    if not spec.full[0]:
        return -np.inf
    x = _solve_highs_t(spec.Vt[0])
    if x is None or not np.all(np.isfinite(x)):
        return -np.inf
    return float(spec.certified_t(x[None])[0])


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
