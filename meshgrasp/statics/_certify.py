"""Certified closure verdicts on batches of wrench matrices, private to
:mod:`meshgrasp.statics`.

:func:`decide` is the verdict every closure test and score uses (the semantics are in
:mod:`meshgrasp.statics.closure`'s docstring): a grasp is closure exactly when a candidate
``x`` certifies, with the distance from ``x`` to an exact null vector of ``W`` bounded
rigorously (:class:`~meshgrasp.statics._spectrum._Spectrum`); candidates come from
alternating projections and from the solvers of :mod:`meshgrasp.statics._lp`, and are
skipped only where a refutation (Gilbert's minimum-norm point, the LP's duals) shows that
none can certify.
:func:`as_wrench_batch` and :func:`unit_scale` are the input handling the statics share.
"""

from __future__ import annotations

import numpy as np

from meshgrasp._checks import as_float_array
from meshgrasp.statics._lp import _solve, _solve_highs_t, _solve_highs_t_dual
from meshgrasp.statics._spectrum import _EPS, _TINY, _dot, _dot_error, _Spectrum
from meshgrasp.tolerances import CLOSURE_MARGIN

# Iterations of the cheap certificates (an LP costs ~0.2 ms per grasp). The projections
# are closure candidates: with the solver's optimum they define the verdict (module
# docstring), so their number is the same for every batch size. Refutations only save
# work, so their number may differ.
_PROJECTION_STEPS = 30  # alternating projections: the closure candidates (decide)


_GILBERT_STEPS = 40  # minimum-norm-point iterations refuting closure (large batches)


_LAZY_PROJECTION_STEPS = 5  # batches under _LARGE_BATCH grasps: projections before the LP


_LAZY_GILBERT_STEPS = 8  # ... and Gilbert iterations (plain 2-D numpy, grasp by grasp)


_LARGE_BATCH = 32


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


def _refutation_bound(a: np.ndarray, top: float | np.ndarray, col_abs: np.ndarray, d: int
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
