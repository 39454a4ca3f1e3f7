"""Wrench matrices of grasps: contact models and linearized friction cones.

A wrench matrix has one column per generator of the contact wrench cones; force closure
and the Ferrari–Canny epsilon are properties of its columns (chapter 3, eqs. 3.18, 3.25,
3.37). Conventions (see ``DESIGN.md``):

* normals point INTO the object (the direction a finger pushes);
* cone edge ``j`` of a contact with normal ``n`` and friction ``mu`` is
  ``d_j = n + mu * (cos(2 pi j / m) t1 + sin(2 pi j / m) t2)`` (unit normal component,
  inscribed in the true cone, so a linearized verdict of closure is conservative);
* a column is ``[d ; (p - c) x d / rho]`` with ``c`` the reference point and ``rho`` the
  characteristic length;
* soft finger (torsional coefficient ``gamma``, metres, ``|tau_n| <= gamma f_n``): the
  products of the edges with the two torsion extremes, ``[d_j ; ((p - c) x d_j +/- gamma n)
  / rho]``;
* planar: two edges ``n + mu t`` and ``n - mu t`` with ``t = (-n_y, n_x)`` (``n`` turned
  a quarter turn anticlockwise) and the moment ``(p - c) x d`` as a scalar (eq. 3.37);
* frictionless: one column ``[n ; (p - c) x n / rho]`` (eq. 3.25).

Column order is contact-major: contact ``i`` owns the contiguous columns
``i * g ... (i + 1) * g - 1`` where ``g`` is the number of generators per contact:

* all friction zero: ``g = 1`` (``2`` with torsion: ``+gamma`` then ``-gamma``);
* otherwise spatial ``g = m`` edges ``j = 0 .. m-1`` (soft finger: ``2 m``, first the ``m``
  edges with ``+gamma``, then the ``m`` edges with ``-gamma``); planar ``g = 2``
  (``n + mu t``, then ``n - mu t``).

When some but not all friction coefficients are zero, every contact keeps ``g`` columns
(a frictionless contact's columns are then copies of its normal wrench), so the column
count never depends on the values of ``friction``, only on whether all of them are zero.
"""

from __future__ import annotations

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive
from meshgrasp.limits import MAX_NUM_EDGES
from meshgrasp.tolerances import NORMAL_ZERO_TOL
from meshgrasp.typed import ArrayLike, FloatArray

__all__ = ["wrench_matrix", "tangent_basis", "cone_edges", "validate_contacts"]


#: Largest Coulomb coefficient accepted. Closure is monotone in friction, and the
#: certified verdicts are right up to here (a property test checks 1e-3 to this bound,
#: linearized and exact); far above it the normal part of each cone edge drops below
#: the certificates' resolution and closure turned False (1e8-1e10). No physical
#: coefficient comes near it.
MAX_FRICTION = 1e3

#: Largest ``torsion / characteristic_length`` accepted, for the same reason (torsion
#: about 1e8 times the length lost closure). 1e6, not lower: the samplers give every
#: object the gripper's pad torsion (1.75 mm), and a mesh in the wrong units may be
#: micrometres across.
MAX_TORSION_RATIO = 1e6


def tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents ``t1, t2`` with ``(t1, t2, n)`` a right-handed orthonormal frame.

    A deterministic, branch-free function of ``n`` (Duff et al., "Building an Orthonormal
    Basis, Revisited", JCGT 6(1), 2017), so the same normal always gets the same edges.

    Parameters
    ----------
    normals : (..., 3) float64
        Unit vectors.

    Returns
    -------
    t1, t2 : (..., 3) float64

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import tangent_basis
    >>> t1, t2 = tangent_basis(np.array([0.0, 0.0, 1.0]))
    >>> np.cross(t1, t2) + 0.0  # (t1, t2, n) is right-handed
    array([0., 0., 1.])
    """
    nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
    sign = np.where(nz >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    t1 = np.stack([1.0 + sign * nx * nx * a, sign * b, -sign * nx], axis=-1)
    t2 = np.stack([b, sign + ny * ny * a, -ny], axis=-1)
    return t1, t2


def cone_edges(normals: np.ndarray, friction: np.ndarray, num_edges: int) -> np.ndarray:
    """Edges of the linearized (inscribed) Coulomb pyramids.

    Parameters
    ----------
    normals : (..., 3) float64
        Unit inward normals.
    friction : (...) float64
        Friction coefficient per contact (broadcast against ``normals[..., 0]``).
    num_edges : int
        Edges per pyramid, ``m``.

    Returns
    -------
    (..., m, 3) float64
        ``d_j = n + mu (cos(2 pi j / m) t1 + sin(2 pi j / m) t2)``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import cone_edges
    >>> cone_edges(np.array([0.0, 0.0, 1.0]), np.array(0.5), 4).round(3) + 0.0
    array([[ 0.5,  0. ,  1. ],
           [ 0. ,  0.5,  1. ],
           [-0.5,  0. ,  1. ],
           [ 0. , -0.5,  1. ]])
    """
    t1, t2 = tangent_basis(normals)
    phi = 2.0 * np.pi * np.arange(num_edges) / num_edges
    mu = np.asarray(friction)[..., None, None]
    tangential = (np.cos(phi)[:, None] * t1[..., None, :]
                  + np.sin(phi)[:, None] * t2[..., None, :])
    return normals[..., None, :] + mu * tangential


def validate_contacts(points: ArrayLike, normals: ArrayLike, friction: ArrayLike,
                      num_edges: int, torsion: float, center: ArrayLike | None,
                      characteristic_length: ArrayLike
                      ) -> tuple[FloatArray, FloatArray, FloatArray, int, float, FloatArray,
                                 FloatArray]:
    """Check the contact arguments of the statics entry points; normals come back unit.

    Parameters
    ----------
    points, normals, friction, num_edges, torsion, center, characteristic_length
        As :func:`wrench_matrix`.

    Returns
    -------
    points : (n, d) or (b, n, d) float64, metres
    normals : same shape, unit
    friction : (n,) or (b, n) float64
        Broadcast from the input.
    num_edges : int
    torsion : float, metres
    center : (d,) or (b, d) float64, metres
        The origin when ``center`` is None.
    characteristic_length : () or (b,) float64, metres

    Raises
    ------
    ValueError
        Naming the parameter, as listed in :func:`wrench_matrix`.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import validate_contacts
    >>> points = np.zeros((2, 3))
    >>> normals = np.array([[2.0, 0.0, 0.0], [-3.0, 0.0, 0.0]])
    >>> validate_contacts(points, normals, 0.5, 8, 0.0, None, 1.0)[1]  # unit normals
    array([[ 1.,  0.,  0.],
           [-1.,  0.,  0.]])
    """
    pts = as_float_array("points", points, ndim=(2, 3), last=(2, 3))
    nrm = as_float_array("normals", normals, ndim=(2, 3), last=(2, 3))
    if nrm.shape != pts.shape:
        raise ValueError(f"normals must have the same shape as points {pts.shape}, "
                         f"got {nrm.shape}")
    if pts.shape[-2] < 1:
        raise ValueError(f"points must hold at least one contact, got shape {pts.shape}")
    with np.errstate(over="ignore", under="ignore"):
        length = np.linalg.norm(nrm, axis=-1, keepdims=True)
    if not np.all((length > 1e-150) & (length < 1e150)):
        # Scale-free: divide by the largest component first, so |n| neither overflows
        # (normals longer than ~1e154 became zero) nor underflows; only the direction
        # matters.
        top = np.abs(nrm).max(axis=-1, keepdims=True)
        if np.any(top < NORMAL_ZERO_TOL):
            raise ValueError("normals must be nonzero vectors; got a zero (or subnormal) "
                             "normal")
        nrm = nrm / top
        length = np.linalg.norm(nrm, axis=-1, keepdims=True)
    nrm = nrm / length
    dim = pts.shape[-1]
    lead = pts.shape[:-1]  # (n,) or (b, n)

    mu = as_float_array("friction", friction)
    if mu.ndim > len(lead) or mu.shape != lead[len(lead) - mu.ndim:]:
        shapes = " or ".join(dict.fromkeys(map(str, (lead[-1:], lead))))  # one grasp: one
        raise ValueError(f"friction must be a scalar or have shape {shapes}, "
                         f"got shape {mu.shape}")
    if np.any(mu < 0):
        raise ValueError(f"friction must be finite and >= 0, got {float(mu.min())!r}")
    if np.any(mu > MAX_FRICTION):
        raise ValueError(f"friction must be at most {MAX_FRICTION:g} (MAX_FRICTION: closure "
                         f"is certified up to it), got {float(mu.max())!r}")
    mu = np.broadcast_to(mu, lead)

    m = check_int("num_edges", num_edges, minimum=3, maximum=MAX_NUM_EDGES)
    gamma = check_positive("torsion", torsion, allow_zero=True)
    if dim == 2 and gamma > 0:
        raise ValueError("torsion must be 0 for planar (n, 2) contacts: the soft-finger "
                         "model is spatial only")

    if center is None:
        c = np.zeros(dim)
    else:
        c = as_float_array("center", center, ndim=(1, 2), last=(dim,))
        if c.ndim == 2 and (pts.ndim != 3 or c.shape[0] != pts.shape[0]):
            raise ValueError(f"center must have shape ({dim},) or (b, {dim}) matching the "
                             f"batch of points {pts.shape}, got {c.shape}")
    rho = as_float_array("characteristic_length", characteristic_length, ndim=(0, 1))
    if np.any(rho <= 0):
        raise ValueError("characteristic_length must be > 0")
    if np.any(rho < np.finfo(np.float64).tiny):  # 1e-310 gave inf in W
        raise ValueError(f"characteristic_length must be at least "
                         f"{np.finfo(np.float64).tiny:.3g} (a normal float), got "
                         f"{float(rho.min())!r}")
    if rho.ndim == 1 and (pts.ndim != 3 or rho.shape[0] != pts.shape[0]):
        raise ValueError(f"characteristic_length must be a scalar or one per grasp (b,), "
                         f"got shape {rho.shape} for points {pts.shape}")
    if gamma > MAX_TORSION_RATIO * float(rho.min(initial=np.inf)):
        raise ValueError(f"torsion must be at most {MAX_TORSION_RATIO:,.0f} x "
                         f"characteristic_length (MAX_TORSION_RATIO: closure is certified up "
                         f"to it; {MAX_TORSION_RATIO * float(rho.min()):.6g} m here), got "
                         f"{gamma!r}")
    # Torques must not overflow: a cheap bound first, the exact lever arms only if it fails.
    # initial=: an empty batch (0, n, d) has no lever arm and no length to reduce
    reach = float(np.abs(pts).max(initial=0.0)) + float(np.abs(c).max(initial=0.0))
    rho_min = float(rho.min(initial=np.inf))
    scale = (1.0 + float(mu.max(initial=0.0))) / rho_min
    if not reach * scale + gamma / rho_min < 1e300:
        with np.errstate(over="ignore", invalid="ignore"):
            lever = np.abs(pts - (c[:, None, :] if c.ndim == 2 else c)).max(axis=-1)
            arm = lever / (rho[:, None] if rho.ndim == 1 else rho)
        if not np.all(np.isfinite(lever)):
            raise ValueError("points and center must not be so far apart that their "
                             "difference overflows")
        if not np.all(arm * (1.0 + float(mu.max(initial=0.0))) + gamma / rho_min < 1e300):
            raise ValueError(f"characteristic_length {rho_min!r} is too small for "
                             f"these lever arms (up to {float(lever.max()):.3g} m): torques "
                             f"overflow")
    return pts, nrm, mu, m, gamma, c, rho


def wrench_matrix(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike = 0.0,
                  num_edges: int = 8, torsion: float = 0.0, center: ArrayLike | None = None,
                  characteristic_length: ArrayLike = 1.0) -> FloatArray:
    """Wrench matrix of a grasp (or a batch of grasps): columns are contact wrenches.

    Parameters
    ----------
    points : (n, 3) or (n, 2) or (b, n, 3) or (b, n, 2) float64, metres
        Contact points.
    normals : same shape as ``points``
        Contact normals pointing INTO the object; normalized here.
    friction : float or (n,) or (b, n) float64
        Coulomb coefficient ``0 <= mu <=`` :data:`MAX_FRICTION` (1e3) per contact. All
        zero: the frictionless model.
    num_edges : int
        Edges ``m >= 3`` of each linearized spatial cone, at most
        :data:`meshgrasp.limits.MAX_NUM_EDGES` (256; planar cones have two edges and
        ignore it).
    torsion : float, metres
        Soft-finger torsional coefficient ``gamma >= 0`` (``|tau_n| <= gamma f_n``), at
        most :data:`MAX_TORSION_RATIO` (1e6) times ``characteristic_length``; spatial only.
    center : (d,) or (b, d) float64, metres, optional
        Reference point for torques; ``None`` means the origin.
    characteristic_length : float or (b,) float64, metres
        Torques are divided by it so that forces and torques share units.

    Returns
    -------
    W : (6, K) or (3, K) or (b, 6, K) or (b, 3, K) float64
        ``K = n * g`` columns, contact-major (see the module docstring for ``g`` and the
        order within a contact).

    Raises
    ------
    ValueError
        Naming the parameter: non-finite, complex or mis-shaped ``points``/``normals``/
        ``center``, a zero (or subnormal) normal, negative ``friction``, ``num_edges < 3``
        or above the bound,
        ``friction`` above ``MAX_FRICTION``, negative ``torsion`` (or ``torsion > 0``
        with planar contacts, or above ``MAX_TORSION_RATIO * characteristic_length``),
        ``characteristic_length <= 0`` or subnormal, or so small for the lever arms that
        torques would overflow. Normals of any other length are fine: they are
        normalised scale-free.

    Examples
    --------
    Three fingertips on a 10 cm cube (normals point INTO the object), eight cone edges each:

    >>> import numpy as np
    >>> from meshgrasp.statics import wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, num_edges=8,
    ...                   center=np.zeros(3), characteristic_length=0.0866)
    >>> W.shape
    (6, 24)
    >>> wrench_matrix(np.stack([points, points]), np.stack([normals, normals]),
    ...               friction=0.5).shape  # a batch of two grasps
    (2, 6, 24)
    """
    pts, nrm, mu, m, gamma, c, rho = validate_contacts(
        points, normals, friction, num_edges, torsion, center, characteristic_length)
    batched = pts.ndim == 3
    if not batched:
        pts, nrm, mu = pts[None], nrm[None], mu[None]
        c = c[None]
    elif c.ndim == 1:
        c = c[None]
    b, n, dim = pts.shape
    rho = np.broadcast_to(rho, (b,))[:, None, None]
    r = pts - c[:, None, :]  # (b, n, dim) lever arms
    # an empty batch has no coefficient to look at: the columns follow the friction given
    frictionless = not np.any(mu > 0 if mu.size else np.asarray(friction, float) > 0)

    # Each wrench row is built as a (b, n, g) array written straight into the output, so
    # the result is contiguous without a transposing copy.
    if dim == 2:
        if frictionless:
            d = [nrm[..., k, None] for k in range(2)]  # each (b, n, 1)
        else:
            mt = mu * nrm[..., 0]  # mu * t_y, with t = (-n_y, n_x)
            ms = mu * nrm[..., 1]  # -mu * t_x
            d = [np.stack([nrm[..., 0] - ms, nrm[..., 0] + ms], axis=-1),
                 np.stack([nrm[..., 1] + mt, nrm[..., 1] - mt], axis=-1)]
        g = d[0].shape[-1]
        out = np.empty((b, 3, n, g))
        out[:, 0], out[:, 1] = d
        out[:, 2] = (r[..., 0, None] * d[1] - r[..., 1, None] * d[0]) / rho
    else:
        if frictionless:
            d = [nrm[..., k, None] for k in range(3)]  # each (b, n, 1)
        else:
            # cone_edges' formula, one component at a time: the (b, n, m, 3) edges sliced
            # per component made this 2-4x slower (test_wrench compares the two).
            t1, t2 = tangent_basis(nrm)
            phi = 2.0 * np.pi * np.arange(m) / m
            cphi, sphi = np.cos(phi), np.sin(phi)
            d = [nrm[..., k, None] + mu[..., None] * (t1[..., k, None] * cphi
                                                       + t2[..., k, None] * sphi)
                 for k in range(3)]
        e = d[0].shape[-1]
        g = 2 * e if gamma > 0 else e
        out = np.empty((b, 6, n, g))
        rx, ry, rz = (r[..., k, None] for k in range(3))
        moment = [ry * d[2] - rz * d[1], rz * d[0] - rx * d[2], rx * d[1] - ry * d[0]]
        for k in range(3):
            out[:, k, :, :e] = d[k]
            if gamma > 0:
                out[:, k, :, e:] = d[k]
                twist = gamma * nrm[..., k, None]
                out[:, 3 + k, :, :e] = (moment[k] + twist) / rho
                out[:, 3 + k, :, e:] = (moment[k] - twist) / rho
            else:
                out[:, 3 + k] = moment[k] / rho
    W = out.reshape(b, out.shape[1], n * g)
    return W if batched else W[0]
