"""The thin SVD of a batch of wrench matrices with rigorous rounding bounds: the check of
every closure certificate, private to :mod:`meshgrasp.statics`.

:class:`_Spectrum` holds the rank verdict and a lower bound on each grasp's smallest
singular value, and :meth:`_Spectrum.certifies` proves ``t* > CLOSURE_MARGIN`` from a
candidate ``x`` by bounding its distance to an exact null vector of ``W`` (the computed
residual plus its rounding error, over ``s_min`` from below). :func:`_dot_error` is the
rounding bound of a dot product (Higham's ``gamma_n``) that the refutations of
:mod:`meshgrasp.statics._certify` use too.
"""

from __future__ import annotations

import math

import numpy as np

from meshgrasp.tolerances import CLOSURE_MARGIN, RANK_TOL

_EPS = float(np.finfo(np.float64).eps)


_TINY = float(np.finfo(np.float64).tiny)


# The computed singular values of W are those of W + E with ||E|| <= p eps s_max, p a
# small multiple of the matrix size (LAPACK's backward stability; Weyl's inequality then
# bounds the error of s_min). This is p / (d + K), generous.
_SVD_SLACK = 8.0


def _dot_error(n: int) -> float:
    """Relative error bound of an ``n``-term float64 dot product (Higham's ``gamma_n``)."""
    return (n + 2) * _EPS / (1.0 - (n + 2) * _EPS)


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
    _WT: np.ndarray | None
    _col_abs: np.ndarray | None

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
        delta = (_dot_error(K) * math.sqrt(K) * (1.0 + slack) * frob
                 + math.sqrt(d * _TINY) + K * _TINY)
        self.delta_floor = np.atleast_1d(np.asarray(delta, dtype=np.float64))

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
