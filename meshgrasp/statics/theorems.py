"""Analytic force-closure tests for small contact sets (chapter 3, sections 3.3.3-3.3.4).

Each function takes contact geometry (not a wrench matrix), is vectorised over a leading
batch axis, and states which cones it is about:

* :func:`nguyen_closure` — two planar contacts with friction (Nguyen, IJRR 1988). Planar
  Coulomb cones are exactly the two-edge cones of the linearized model, so it agrees with
  the planar LP (``is_force_closure``) as well as with the true cones.
* :func:`li_closure` — three spatial contacts with friction (Li, Liu and Cai, IEEE T-RA
  2003; theorem 3.2 of the chapter). About the TRUE cones.
* :func:`two_soft_finger_closure` — two soft-finger contacts. About the TRUE cones, or the
  linearized pyramids when ``num_edges`` is given; only partly decisive (see there).

``meshgrasp.is_force_closure`` does not call these: it receives a wrench matrix, from
which the geometry is not recoverable. Callers that hold the contacts (samplers) may use
them as fast paths where the docstring says the verdict matches the model they want.
"""

from __future__ import annotations

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp.statics._certify import decide
from meshgrasp.statics.wrench import tangent_basis, validate_contacts, wrench_matrix
from meshgrasp.tolerances import RANK_TOL
from meshgrasp.typed import ArrayLike, BoolOrArray, FloatArray

__all__ = ["nguyen_closure", "li_closure", "two_soft_finger_closure", "inside_cone",
           "inside_pyramid"]


def _contacts(points: ArrayLike, normals: ArrayLike, friction: ArrayLike, n: int, dim: int
              ) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    """Validated ``(b, n, dim)`` points, unit normals, ``(b, n)`` friction, and batched."""
    pts, nrm, mu, *_ = validate_contacts(points, normals, friction, 3, 0.0, None, 1.0)
    if pts.shape[-1] != dim:
        raise ValueError(f"points must have last axis of size {dim}, got shape {pts.shape}")
    if pts.shape[-2] != n:
        raise ValueError(f"points must hold exactly {n} contacts, got shape {pts.shape}")
    batched = pts.ndim == 3
    if not batched:
        pts, nrm, mu = pts[None], nrm[None], mu[None]
    return pts, nrm, mu, batched


def _line(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit direction ``e (b, d)`` from contact 0 to contact 1 of ``pts (b, 2, d)``, their
    distance ``(b,)`` (metres) and ``ok (b,)``: False where the contacts coincide."""
    delta = pts[:, 1] - pts[:, 0]
    dist = np.linalg.norm(delta, axis=-1)
    ok = dist > RANK_TOL * np.abs(pts).max(axis=(1, 2))  # relative: any object size
    e = delta / np.where(ok, dist, 1.0)[:, None]
    return e, dist, ok


def inside_cone(v: np.ndarray, n: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """True where unit ``v`` is strictly inside the Coulomb cone (unit axis ``n``, ``mu``).

    ``angle(v, n) < atan(mu)``, i.e. ``v . n > cos(atan(mu)) = 1 / sqrt(1 + mu^2)``.
    Shapes broadcast: ``v, n (..., d)``, ``mu (...)``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import inside_cone
    >>> v = np.array([[0.1, 0.0, 1.0], [1.0, 0.0, 0.1]])  # inside, far outside
    >>> inside_cone(v, np.array([0.0, 0.0, 1.0]), np.array(0.5))
    array([ True, False])
    """
    return np.einsum("...d,...d->...", v, n) > 1.0 / np.sqrt(1.0 + mu * mu)


def inside_pyramid(v: np.ndarray, n: np.ndarray, mu: np.ndarray, num_edges: int
                   ) -> np.ndarray:
    """True where ``v (..., 3)`` is strictly inside the linearized pyramid of
    :func:`meshgrasp.statics.wrench.cone_edges` (same tangents, ``num_edges`` edges).

    The pyramid's section at unit normal component is a regular polygon inscribed in the
    circle of radius ``mu``; its facets lie at distance ``mu cos(pi / m)`` along the
    directions ``2 pi (k + 1/2) / m``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import inside_pyramid
    >>> v = np.array([[0.3, 0.0, 1.0], [0.3, 0.3, 1.0]])  # inside; past a facet
    >>> inside_pyramid(v, np.array([0.0, 0.0, 1.0]), np.array(0.5), 4)
    array([ True, False])
    """
    t1, t2 = tangent_basis(n)
    vn = np.einsum("...d,...d->...", v, n)
    a = np.einsum("...d,...d->...", v, t1)
    b = np.einsum("...d,...d->...", v, t2)
    psi = 2.0 * np.pi * (np.arange(num_edges) + 0.5) / num_edges
    reach = a[..., None] * np.cos(psi) + b[..., None] * np.sin(psi)  # (..., m)
    bound = (mu * np.cos(np.pi / num_edges))[..., None] * vn[..., None]
    return (vn > 0) & np.all(reach < bound, axis=-1)


def nguyen_closure(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike
                   ) -> BoolOrArray:
    """Nguyen's theorem: two planar contacts with friction are in force closure iff the
    segment between them lies strictly inside both friction cones.

    "Either way round": the segment direction ``e = (p2 - p1) / |p2 - p1|`` must be inside
    cone 1 with ``-e`` inside cone 2 (the fingers squeeze), or ``-e`` inside cone 1 with
    ``e`` inside cone 2 (the fingers push apart, e.g. inside a ring). Both are internal
    forces along the line through the contacts.

    Exact for the true planar cones, which are the linearized planar cones, so the verdict
    is the planar LP's (except within round-off of the cone boundaries).

    Parameters
    ----------
    points : (2, 2) or (b, 2, 2) float64, metres
    normals : same shape, inward
    friction : float or (2,) or (b, 2) float64

    Returns
    -------
    bool or (b,) bool

    Examples
    --------
    Two planar contacts facing each other across a 10 cm object, friction 0.5:

    >>> import numpy as np
    >>> from meshgrasp.statics import nguyen_closure
    >>> nguyen_closure(np.array([[-0.05, 0.0], [0.05, 0.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]]),
    ...                friction=0.5)
    True
    """
    pts, nrm, mu, batched = _contacts(points, normals, friction, 2, 2)
    e, _, ok = _line(pts)
    squeeze = inside_cone(e, nrm[:, 0], mu[:, 0]) & inside_cone(-e, nrm[:, 1], mu[:, 1])
    spread = inside_cone(-e, nrm[:, 0], mu[:, 0]) & inside_cone(e, nrm[:, 1], mu[:, 1])
    out = ok & (mu[:, 0] > 0) & (mu[:, 1] > 0) & (squeeze | spread)
    return out if batched else bool(out[0])


def li_closure(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike) -> BoolOrArray:
    """Li et al.'s theorem for three spatial contacts with friction (TRUE cones).

    The grasp is force closure iff the contacts are not collinear, each friction cone
    meets the contact plane ``S`` in a planar cone (not just a line or the apex), and the
    planar grasp in ``S`` made of those planar cones is force closure.

    The cone with axis ``n`` and half-angle ``alpha = atan(mu)`` meets ``S`` (unit normal
    ``nu``) in a planar cone iff ``|n . nu| < sin(alpha)``; that planar cone has axis the
    projection ``n_S = n - (n . nu) nu`` and half-angle ``beta`` with
    ``cos(beta) = cos(alpha) / |n_S|``, i.e. planar friction
    ``mu_S = sqrt(|n_S|^2 - cos^2 alpha) / cos alpha``. The planar subproblem is decided by
    the planar LP (:func:`meshgrasp.is_force_closure`) on the projected 2-D contacts, which
    is exact for planar cones.

    Parameters
    ----------
    points : (3, 3) or (b, 3, 3) float64, metres
    normals : same shape, inward
    friction : float or (3,) or (b, 3) float64

    Returns
    -------
    bool or (b,) bool

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import li_closure
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> li_closure(points, normals, friction=0.5)
    True
    """
    pts, nrm, mu, batched = _contacts(points, normals, friction, 3, 3)
    b = pts.shape[0]
    u = pts[:, 1] - pts[:, 0]
    w = pts[:, 2] - pts[:, 0]
    cross = np.cross(u, w)
    area = np.linalg.norm(cross, axis=-1)
    len_u = np.linalg.norm(u, axis=-1)
    scale = np.maximum(len_u, np.linalg.norm(w, axis=-1))
    ok = area > RANK_TOL * np.maximum(scale * scale, 1e-300)
    nu = cross / np.where(ok, area, 1.0)[:, None]

    cos_a = 1.0 / np.sqrt(1.0 + mu * mu)
    sin_a = mu * cos_a
    s = np.einsum("bid,bd->bi", nrm, nu)
    ok &= np.all(np.abs(s) < sin_a, axis=-1)

    n_s = nrm - s[..., None] * nu[:, None, :]
    len_s = np.sqrt(np.maximum(1.0 - s * s, 0.0))
    mu_s = np.sqrt(np.maximum(len_s ** 2 - cos_a ** 2, 0.0)) / cos_a
    e1 = u / np.where(len_u > 0, len_u, 1.0)[:, None]
    e2 = np.cross(nu, e1)
    rel = pts - pts[:, :1]
    q = np.stack([np.einsum("bid,bd->bi", rel, e1), np.einsum("bid,bd->bi", rel, e2)], -1)
    m2 = np.stack([np.einsum("bid,bd->bi", n_s, e1), np.einsum("bid,bd->bi", n_s, e2)], -1)
    out = np.zeros(b, dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size:
        length = np.maximum(scale[idx], 1e-300)
        W = wrench_matrix(q[idx], m2[idx], friction=np.maximum(mu_s[idx], 1e-300),
                          characteristic_length=length)
        out[idx] = decide(W)
    return out if batched else bool(out[0])


def two_soft_finger_closure(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                            torsion: float, num_edges: int | None = None
                            ) -> tuple[BoolOrArray, BoolOrArray]:
    """Two soft-finger contacts: the line test, with what it does and does not decide.

    Sufficient: with ``torsion > 0``, if the segment between the contacts lies strictly
    inside both friction cones (either way round, as in :func:`nguyen_closure`), the grasp
    is force closure: the squeezing force along the line is an internal force in the
    interior of the contact cones, and the two torsions resist the moment about the line.

    NOT necessary in general: the torsions can also balance the moment of a force pair
    tilted off the line, so a grasp whose line is slightly outside a cone can still be
    closure when ``gamma`` is large compared with the contact distance ``d``. The
    rigorous converse used here: balancing needs ``d |f| sin(theta) < 2 gamma |f|`` for the
    tilt ``theta`` of the squeeze force from the line, so if for both orientations some
    cone misses the line by an angle of at least ``asin(2 gamma / d)``, the grasp is NOT
    force closure. Grasps in between are undecided.

    Parameters
    ----------
    points : (2, 3) or (b, 2, 3) float64, metres
    normals : same shape, inward
    friction : float or (2,) or (b, 2) float64
    torsion : float, metres
        ``gamma`` (``|tau_n| <= gamma f_n``).
    num_edges : int, optional
        ``None``: the verdicts are about the TRUE cones (:func:`is_force_closure_exact`).
        An integer: about the linearized pyramids of :func:`meshgrasp.wrench_matrix` with
        that many edges (the sufficient test uses the pyramid; the converse holds because
        linearized closure implies true closure).

    Returns
    -------
    closure : bool or (b,) bool
        True where force closure is proven.
    decided : bool or (b,) bool
        True where the verdict is proven either way; ``closure`` is False where undecided.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import two_soft_finger_closure
    >>> points = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])
    >>> normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> two_soft_finger_closure(points, normals, friction=0.5, torsion=0.002)  # (closure, decided)
    (True, True)
    """
    pts, nrm, mu, batched = _contacts(points, normals, friction, 2, 3)
    gamma = check_positive("torsion", torsion, allow_zero=True)
    if num_edges is not None:
        num_edges = check_int("num_edges", num_edges, minimum=3)
    e, dist, ok = _line(pts)
    n1, n2, mu1, mu2 = nrm[:, 0], nrm[:, 1], mu[:, 0], mu[:, 1]

    if num_edges is None:
        def inside(v: np.ndarray, n: np.ndarray, m: np.ndarray) -> np.ndarray:
            return inside_cone(v, n, m)
    else:
        def inside(v: np.ndarray, n: np.ndarray, m: np.ndarray) -> np.ndarray:
            return inside_pyramid(v, n, m, num_edges)
    proven = ((inside(e, n1, mu1) & inside(-e, n2, mu2))
              | (inside(-e, n1, mu1) & inside(e, n2, mu2)))
    proven &= ok & (gamma > 0) & (mu1 > 0) & (mu2 > 0)

    # Converse: angular miss of each cone by the line, for both orientations.
    alpha1, alpha2 = np.arctan(mu1), np.arctan(mu2)

    def miss(v: np.ndarray, n: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        return np.arccos(np.clip(np.einsum("bd,bd->b", v, n), -1.0, 1.0)) - alpha

    ratio = 2.0 * gamma / np.where(ok, dist, 1.0)
    theta = np.where(ratio < 1.0, np.arcsin(np.minimum(ratio, 1.0)), np.inf)
    possible = (((miss(e, n1, alpha1) < theta) & (miss(-e, n2, alpha2) < theta))
                | ((miss(-e, n1, alpha1) < theta) & (miss(e, n2, alpha2) < theta)))
    # Two point contacts (gamma = 0) never resist a moment about the line between them.
    disproven = ~ok | ~possible | (gamma == 0)
    decided = proven | disproven
    if batched:
        return proven, decided
    return bool(proven[0]), bool(decided[0])
