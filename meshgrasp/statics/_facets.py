"""Epsilon from a list of candidate facets: the decisions the structure paths share
(private to :mod:`meshgrasp.statics`).

:mod:`meshgrasp.statics.pair_epsilon` (two soft fingers) and
:mod:`meshgrasp.statics.triple_epsilon` (three point contacts) list every hyperplane that
can be a facet of their wrench set's hull, each with its support values over the columns
and a conditioning ``kappa``. This module turns those into a verdict and epsilon per grasp,
or sends the grasp to the general path
(:func:`meshgrasp.statics.quality.closure_and_epsilon`); see ``pair_epsilon``'s docstring
for the rules and the tolerances (``FACET_*`` in :mod:`meshgrasp.tolerances`).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from meshgrasp.statics._certify import decide
from meshgrasp.statics.quality import closure_and_epsilon
from meshgrasp.statics.wrench import wrench_matrix
from meshgrasp.tolerances import (
    EPSILON_TOL,
    FACET_ERROR_FACTOR,
    FACET_LP_SAFE_MARGIN,
    FACET_RANK_TOL,
    FACET_RELIABLE_TOL,
    SURFACE_TOL,
)
from meshgrasp.typed import ArrayLike

__all__ = ["FacetReport"]

logger = logging.getLogger(__name__)

_EPS = float(np.finfo(np.float64).eps)
TINY = float(np.finfo(np.float64).tiny)

# Per-grasp outcome codes (0: not decided yet); those from FLAT on go to the general path.
FAST_YES, FAST_NO, BOUNDARY, FLAT, NO_FACET, AMBIGUOUS, MODEL, COINCIDENT, PLANES = range(1, 10)
_REASONS = {"model": MODEL, "coincident": COINCIDENT, "planes": PLANES, "flat": FLAT,
            "no_facet": NO_FACET, "ambiguous": AMBIGUOUS}


@dataclasses.dataclass(frozen=True)
class FacetReport:
    """Where the grasps of one structure-path call were decided.

    Attributes
    ----------
    grasps : int
    fast : int
        Verdict and epsilon from the facets alone.
    boundary : int
        Epsilon from the facets, verdict from :func:`meshgrasp.statics._certify.decide` (the facet
        answer was too close to zero to imply it).
    fallback : dict of str to int
        Grasps sent to the general path (qhull), by reason: ``model`` (outside the
        structure's model, e.g. torsion 0 or a frictionless contact), ``coincident``
        contacts, ``planes`` (three contacts whose cone planes do not span ``R^6``),
        ``flat`` (all columns on one candidate hyperplane), ``no_facet`` (no
        trusted facet), ``ambiguous`` (an untrusted candidate might be the nearest facet).
    """

    grasps: int
    fast: int
    boundary: int
    fallback: dict[str, int]


def cross4(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Generalized cross product of three 4-vectors (``(..., 4)`` each): orthogonal to all."""
    p01 = x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]
    p02 = x[..., 0] * y[..., 2] - x[..., 2] * y[..., 0]
    p03 = x[..., 0] * y[..., 3] - x[..., 3] * y[..., 0]
    p12 = x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1]
    p13 = x[..., 1] * y[..., 3] - x[..., 3] * y[..., 1]
    p23 = x[..., 2] * y[..., 3] - x[..., 3] * y[..., 2]
    z0, z1, z2, z3 = z[..., 0], z[..., 1], z[..., 2], z[..., 3]
    return np.stack([z1 * p23 - z2 * p13 + z3 * p12,
                     -(z0 * p23 - z2 * p03 + z3 * p02),
                     z0 * p13 - z1 * p03 + z3 * p01,
                     -(z0 * p12 - z1 * p02 + z2 * p01)], axis=-1)


def polygon_extremes(alpha: np.ndarray, beta: np.ndarray, m: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``max_j`` and ``min_j`` of ``alpha cos(phi_j) + beta sin(phi_j)``, ``phi_j = 2 pi j / m``.

    The largest is at the vertex nearest the direction ``atan2(beta, alpha)``, the
    smallest at the one nearest the opposite direction: O(1) per candidate, not O(m).
    """
    phi = 2.0 * np.pi * np.arange(m) / m
    cos, sin = np.cos(phi), np.sin(phi)
    turns = np.arctan2(beta, alpha) * (m / (2.0 * np.pi))
    hi = np.rint(turns).astype(np.intp) % m
    lo = np.rint(turns + 0.5 * m).astype(np.intp) % m
    return alpha * cos[hi] + beta * sin[hi], alpha * cos[lo] + beta * sin[lo]


def supporting(s_max: np.ndarray, s_min: np.ndarray, offset: np.ndarray, kappa: np.ndarray,
               scale: np.ndarray) -> tuple[np.ndarray, ...]:
    """Orientation, error bounds and support flags of every candidate, ``(b, C)`` each.

    Parameters
    ----------
    s_max, s_min : (b, C) float64
        Largest / smallest signed distance of a column from each candidate hyperplane,
        with its normal as computed.
    offset : (b, C) float64
        The origin's distance, positive on the side ``s <= 0``.
    kappa : (b, C) float64
        Conditioning of each candidate's normal.
    scale : (b,) float64
        The coordinates' scale.

    Returns
    -------
    below, above : (b, C) bool
        Every column on the side ``s <= 0`` / ``s >= 0`` to within the error bound (and
        ``kappa >= FACET_RANK_TOL``).
    offset : (b, C) float64
        The origin's distance from the hyperplane, positive on the columns' side (for
        ``below``, else flipped).
    err : (b, C) float64
        Error bound of ``s`` and ``offset``.
    reliable : (b, C) bool
        ``err <= FACET_RELIABLE_TOL * scale``: trusted for the answer.
    """
    err = FACET_ERROR_FACTOR * _EPS * scale[:, None] / np.maximum(kappa, TINY)
    usable = kappa >= FACET_RANK_TOL
    below = usable & (s_max <= err)
    above = usable & (s_min >= -err)
    offset = np.where(below, offset, -offset)
    reliable = err <= FACET_RELIABLE_TOL * scale[:, None]
    return below, above, offset, err, reliable


def answer(W: np.ndarray, below: np.ndarray, above: np.ndarray, offset: np.ndarray,
           err: np.ndarray, reliable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Facet answer ``(b,)`` (the smallest trusted facet offset, signed) and an outcome code
    ``(b,)`` per grasp of the batch ``W (b, d, K)``, from :func:`supporting`'s flags."""
    support = below | above
    eps = np.where(support & reliable, offset, np.inf).min(axis=1)
    code = np.full(len(W), BOUNDARY, dtype=np.int8)
    # LP margin implied by the inscribed ball (closure's module docstring): a convex
    # combination of the columns equal to -lam * mean with lam = eps / |mean| gives weights
    # >= lam / (K (1 + lam)), so t* is at least that.
    # a zero mean column (a symmetric grasp through the reference point) gives lam = inf
    # and t_low = NaN: no fast verdict, the grasp takes the LP below
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.maximum(eps, 0.0) / np.linalg.norm(W.mean(axis=2), axis=1)
        t_low = lam / (W.shape[2] * (1.0 + lam))
    code[t_low >= FACET_LP_SAFE_MARGIN] = FAST_YES
    unsure = support & ~reliable & (offset - err <= eps[:, None])
    code[unsure.any(axis=1)] = AMBIGUOUS
    code[~np.isfinite(eps)] = NO_FACET
    code[(below & above).any(axis=1)] = FLAT
    # A trusted supporting hyperplane with the origin outside is a proof on its own.
    code[eps < -EPSILON_TOL] = FAST_NO
    return np.where(np.isfinite(eps), eps, 0.0), code


def resolve(W: np.ndarray, eps: np.ndarray, code: np.ndarray, what: str
            ) -> tuple[np.ndarray, np.ndarray, FacetReport]:
    """Verdicts and epsilon of a batch ``W (b, d, K)`` from :func:`answer`'s outcome.

    Rows near the boundary take :func:`meshgrasp.statics._certify.decide`'s verdict; rows coded
    ``FLAT`` and above (``MODEL`` and ``COINCIDENT`` set by the caller) go to
    :func:`meshgrasp.statics.quality.closure_and_epsilon`. Logs the tally at debug level.
    """
    closure = code == FAST_YES
    eps = np.where(closure | (code == BOUNDARY), eps, 0.0)
    band = np.flatnonzero(code == BOUNDARY)
    if band.size:
        closure[band] = decide(W[band])
        eps[band] = np.where(closure[band], np.maximum(eps[band], 0.0), 0.0)
    rest = np.flatnonzero(code >= FLAT)
    if rest.size:
        closure[rest], eps[rest] = closure_and_epsilon(W[rest])
    report = FacetReport(grasps=len(W), fast=int(np.sum((code == FAST_YES) | (code == FAST_NO))),
                         boundary=int(band.size),
                         fallback={name: int(np.sum(code == value))
                                   for name, value in _REASONS.items()})
    if report.fast < report.grasps:
        logger.debug("%s: %d of %d grasps from the facets, %d with the LP verdict (near the "
                     "boundary), to qhull: %s", what, report.fast, report.grasps,
                     report.boundary, report.fallback)
    return closure, eps, report


# The candidates of one chunk ``W (c, d, K)``: s_max, s_min, offset, kappa ``(c, C)``, the
# coordinates' scale ``(c,)`` and the rows that go to the general path as ``PLANES``
# (``(c,)`` bool, or None for none).
Candidates = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          np.ndarray, "np.ndarray | None"]]


def classify_in_chunks(W: np.ndarray, step: int, candidates: Candidates
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Facet answer ``(b,)`` and outcome code ``(b,)`` (:func:`answer`) for a batch
    ``W (b, d, K)``, ``step`` grasps at a time (the candidates of a chunk are the memory).

    Parameters
    ----------
    W : (b, d, K) float64
        Wrench matrices.
    step : int
        Grasps per chunk, ``>= 1``.
    candidates : callable
        ``candidates(W[chunk])`` returns ``(s_max, s_min, offset, kappa, scale, planes)``
        as :func:`supporting` takes them, and a ``(c,)`` bool mask (or None) of the rows
        coded ``PLANES`` whatever their answer.
    """
    b = len(W)
    eps = np.zeros(b)
    code = np.zeros(b, dtype=np.int8)
    for lo in range(0, b, step):
        sl = slice(lo, min(b, lo + step))
        s_max, s_min, offset, kappa, scale, planes = candidates(W[sl])
        eps[sl], code[sl] = answer(W[sl], *supporting(s_max, s_min, offset, kappa, scale))
        if planes is not None:
            code[sl][planes] = PLANES
    return eps, code


def facet_lists(normals: np.ndarray, below: np.ndarray, above: np.ndarray,
                offset: np.ndarray, err: np.ndarray
                ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per grasp, the supporting candidates as ``(unit outward normals (f, d), offsets (f,),
    errors (f,))``, from the normals as computed ``(b, C, d)`` and :func:`supporting`'s
    ``below, above, offset, err`` ``(b, C)``."""
    normals = np.where(below[..., None], normals, -normals)
    keep = below | above
    return [(normals[i, keep[i]], offset[i, keep[i]], err[i, keep[i]])
            for i in range(len(normals))]


def structure_path(points: ArrayLike, normals: ArrayLike, *, contacts: int, what: str,
                   friction: ArrayLike, num_edges: int, characteristic_length: ArrayLike,
                   center: ArrayLike | None, torsion: float, return_report: bool,
                   classify: Callable[[np.ndarray, int], tuple[np.ndarray, np.ndarray]]
                   ) -> tuple[Any, ...]:
    """The public call of a structure path: wrench matrices, the grasps outside its model,
    the facets of the others, resolution.

    Parameters
    ----------
    points, normals : (k, 3) or (b, k, 3) float64
        The contacts (metres) and their inward normals, ``k = contacts``.
    contacts : int
        ``k``, 2 or 3.
    what : str
        The contacts in words (``"two soft fingers"``), for the log.
    friction, num_edges, characteristic_length, center, torsion
        As :func:`meshgrasp.wrench_matrix`. A grasp with a frictionless contact, or any with
        ``torsion`` 0 when ``contacts`` is 2, is ``MODEL``; two contacts within
        ``SURFACE_TOL * characteristic_length`` of each other are ``COINCIDENT``.
    return_report : bool
        Also return the :class:`FacetReport`.
    classify : callable
        ``classify(W (n, 6, K), num_edges)`` returns the facet answer and code
        (:func:`classify_in_chunks`) of the grasps in the model.

    Returns
    -------
    force_closure, epsilon[, report]
        Scalars for one grasp, ``(b,)`` arrays for a batch.

    Raises
    ------
    ValueError
        As :func:`meshgrasp.wrench_matrix`, or when ``points`` are not ``k`` spatial contacts.
    """
    W = wrench_matrix(points, normals, friction=friction, num_edges=num_edges,
                      torsion=torsion, center=center,
                      characteristic_length=characteristic_length)
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[-2:] != (contacts, 3):
        raise ValueError(f"points must hold {what.split()[0]} spatial contacts, shape "
                         f"({contacts}, 3) or (b, {contacts}, 3), got {pts.shape}")
    batched = W.ndim == 3
    Wb = W if batched else W[None]
    pts = pts.reshape(-1, contacts, 3)
    mu = np.broadcast_to(np.asarray(friction, dtype=np.float64), pts.shape[:2])
    rho = np.broadcast_to(np.asarray(characteristic_length, dtype=np.float64), (len(pts),))
    code = np.zeros(len(pts), dtype=np.int8)
    first, second = np.triu_indices(contacts, 1)
    gaps = np.linalg.norm(pts[:, second] - pts[:, first], axis=-1).min(axis=1)
    code[gaps <= SURFACE_TOL * rho] = COINCIDENT  # two contacts in one place: a flat set
    # A frictionless contact collapses a cone (a polygon to a point), zero torsion a
    # soft finger's prism: outside the structures' models.
    code[np.any(mu <= 0, axis=1) | (contacts == 2 and not float(torsion) > 0)] = MODEL
    eps = np.zeros(len(pts))
    live = np.flatnonzero(code == 0)
    if live.size:
        eps[live], code[live] = classify(Wb[live], int(num_edges))
    closure, eps, report = resolve(Wb, eps, code, what)
    out: tuple[Any, ...] = (closure, eps) if batched else (bool(closure[0]), float(eps[0]))
    return (*out, report) if return_report else out
