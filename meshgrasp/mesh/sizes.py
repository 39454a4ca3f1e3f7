"""Is a mesh's size plausible for a parallel-jaw grasp? The size hint of
:func:`meshgrasp.mesh.objects.load_object` (and ``meshgrasp sample`` / ``generate``).

A mesh whose largest extent lies outside what a gripper can hold, or whose narrowest width
does not fit the opening, most likely was not modelled in metres: :func:`size_hint` names
the scale that brings it into range (standard unit factors first, else a power of ten).
"""

from __future__ import annotations

import numpy as np

from meshgrasp.tolerances import WIDTH_SCREEN_MARGIN

__all__ = ["DEFAULT_GRIPPER_WIDTH", "narrowest_width", "size_hint"]


# What a parallel-jaw gripper can hold (the rule the size hint applies): an object whose
# largest extent lies in _GRASPABLE_SIZE (metres: a screw or a marble up to a pan or a
# bottle) and whose narrowest width fits the gripper's opening. Outside it, the source's
# units were most likely not metres.
_GRASPABLE_SIZE = (0.005, 0.5)


# Among the scales that bring an object into that range, the hint prefers the one that
# makes it nearest (as a ratio) to a hand-sized object, this large across (metres).
_TYPICAL_SIZE = 0.1


# Source units to metres, tried before plain powers of ten (in this order when equally good).
_UNIT_FACTORS = ((0.001, "millimetres"), (0.01, "centimetres"), (0.0254, "inches"),
                 (10.0, None), (100.0, None), (1000.0, None))


# At most this many vertices, then hull corners, go into narrowest_width (a hull of a
# million vertices takes seconds; the difference body of n corners has n**2 points).
_WIDTH_POINTS = 4096


_WIDTH_CORNERS = 256


# The inner polytope that screens the difference body (see _difference_points): the
# extreme difference along each of this many directions (a Fibonacci sphere) and its
# negative. A difference deeper inside it than WIDTH_SCREEN_MARGIN (relative to its
# largest offset; meshgrasp.tolerances) is interior to the difference body and can be no
# corner of its hull.
_SCREEN_DIRECTIONS = 48


# Fewer corners than this: every difference goes to qhull (the screen's own small hull
# and tests cost more than the rows they would save).
_SCREEN_CORNERS = 32


# The screen works in coordinates where the corners spread about equally in every
# direction, by a linear map of at most this condition number (so its rounding stays far
# below the margin).
_WHITEN_CONDITION = 1e4


#: metres: the default gripper's largest opening (the Panda hand's 8 cm stroke), what the
#: size checks compare an object with when no gripper is named. The mesh layer sits below
#: the gripper, so it holds the number; tests/mesh/test_sizes.py keeps it equal to
#: ``ParallelJawGripper().max_width``.
DEFAULT_GRIPPER_WIDTH = 0.08


def size_hint(vertices: np.ndarray, *, scale: float = 1.0,
              gripper_width: float | None = None,
              declared: tuple[float, str] | None = None) -> str | None:
    """Why an object's size looks wrong for a parallel-jaw gripper, and the scale to use.

    The rule: a parallel-jaw gripper holds an object whose largest extent lies between
    0.005 and 0.5 m and whose narrowest width (see :func:`narrowest_width`) is at most
    its opening ``gripper_width``. An object larger or smaller than that range most likely
    is not in metres: the hint suggests the factor that brings it into the range, a
    standard unit (millimetres 0.001, centimetres 0.01, inches 0.0254, or 10, 100, 1000)
    when one does, else a power of ten, the one that makes it nearest 0.1 m across when
    several do. Wider than the opening in every direction (at any size) is said too: no
    grasp then closes across the whole object, only across thinner parts if it has any.

    Parameters
    ----------
    vertices : (n, 3) float64, metres
        The object's vertices after ``scale``.
    scale : float
        The scale already applied; the suggested scale replaces it (it applies to the
        source's own coordinates).
    gripper_width : float, metres, optional
        The gripper's largest opening; default the default ``ParallelJawGripper``'s.
    declared : (float, str), optional
        The units the source file states for its coordinates (COLLADA's ``<unit>``,
        3MF's ``unit``), as metres per unit and a name. They are not applied at load (a
        mesh is in metres unless ``scale``); at ``scale`` 1 the hint names them and
        suggests their factor instead of a guess.

    Returns
    -------
    str or None
        The warning's text, or None when the object fits the gripper.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp.mesh.sizes import size_hint
    >>> size_hint(trimesh.creation.box(extents=(0.05, 0.04, 0.1)).vertices) is None
    True
    >>> hint = size_hint(trimesh.creation.box(extents=(50.0, 40.0, 100.0)).vertices)
    >>> "scale=0.001" in hint
    True
    """
    opening = DEFAULT_GRIPPER_WIDTH if gripper_width is None else float(gripper_width)
    vertices = np.asarray(vertices, dtype=np.float64)
    extents = np.ptp(vertices, axis=0)
    size = float(extents.max())
    low, high = _GRASPABLE_SIZE
    plausible = low <= size <= high
    if plausible and float(extents.min()) <= opening:
        return None  # the width across one axis already fits
    width = narrowest_width(vertices)
    if plausible and width <= opening:
        return None
    text = f"{size:.4g} m across after scale={scale:g}"
    wide = (f"wider than the gripper's {opening:g} m opening in every direction (narrowest "
            f"width {width:.3g} m)")
    if plausible:
        return (f"{text} and {wide}: no grasp can close across it, only across thinner parts "
                "if it has any")
    # the factor applies to the source's own coordinates, whatever scale was given
    factor, unit = _suggested_factor(size / scale, width / scale, opening)
    units = f"if its units are {unit}, " if unit is not None else ""
    if declared is not None and scale == 1.0:  # what the file says, not a guess
        factor, name = declared
        units = f"its file states its units as {name} ({factor:g} m): "
    text += (f", an unusual size for a grasped object (a parallel-jaw gripper holds objects "
             f"{low:g} to {high:g} m across); {units}load it with scale={factor:g} "
             f"(--scale {factor:g})")
    if width > opening:
        text += f"; at scale={scale:g} it is also {wide}"
    return text


def _suggested_factor(size: float, width: float, opening: float) -> tuple[float, str | None]:
    """The factor that brings an object ``size`` m across and ``width`` m narrow into the
    gripper's range (see :func:`size_hint`), with its unit's name (None for others)."""
    low, high = _GRASPABLE_SIZE

    def fits(factor: float) -> bool:
        return low <= size * factor <= high and width * factor <= opening

    def distance(factor: float) -> float:
        return abs(float(np.log(size * factor / _TYPICAL_SIZE)))

    standard = [(f, unit) for f, unit in _UNIT_FACTORS if fits(f)]
    if standard:
        return min(standard, key=lambda fu: distance(fu[0]))
    powers = [10.0**k for k in range(-12, 13)]
    fitting = [f for f in powers if fits(f)]
    if fitting:
        return min(fitting, key=distance), None
    # A narrow opening leaves no power of ten in range: the largest whose width fits.
    narrow = [f for f in powers if width * f <= opening]
    return (max(narrow) if narrow else min(powers)), None


def narrowest_width(vertices: np.ndarray) -> float:
    """Narrowest width of a point set, metres: the thinnest slab that holds it.

    The width of a convex body across direction ``u`` is its extent along ``u``, which is
    the support of its difference body ``K - K`` along ``u``; so the narrowest width is the
    distance from the origin to the nearest facet of the convex hull of the pairwise
    differences of the hull's corners (exact, with qhull, whether the thinnest slab rests on
    a facet, as for a box, or on two edges, as for a tetrahedron). Large sets are thinned
    first, to at most 4,096 points (spread evenly, each axis's extremes kept) and then 256
    hull corners: the hull of a subset lies inside the whole's, so the result is then a
    lower bound, never more than the true width. 0 for a flat set. Only the differences
    that can be corners go to qhull (those deep inside a polytope known to lie within the
    difference body are screened out; see ``_difference_points``): the hull and so the
    width are those of all ``n**2`` of them, to rounding in qhull (the tests hold it to
    1e-12 relative; on 1,300 assets, PyBullet objects and random sets it was at most 4e-16
    and mostly the same float; below 32 corners it is always the same float).

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp.mesh.sizes import narrowest_width
    >>> round(narrowest_width(trimesh.creation.box(extents=(0.05, 0.04, 0.1)).vertices), 6)
    0.04
    """
    from meshgrasp.statics.hull import facets, qhull

    points = np.asarray(vertices, dtype=np.float64)
    if len(points) > _WIDTH_POINTS:
        keep = np.concatenate([np.linspace(0, len(points) - 1, _WIDTH_POINTS).astype(np.int64),
                               points.argmin(axis=0), points.argmax(axis=0)])
        points = points[np.unique(keep)]
    # the statics' checked hulls (meshgrasp.statics.hull): a refusal by qhull's topology
    # checks falls back (all points: their differences have the same hull); flat is 0
    hull = qhull(points) if len(points) > 3 and np.all(np.isfinite(points)) else None
    corners = points if hull is None else points[hull.vertices]
    if len(corners) > _WIDTH_CORNERS:
        corners = corners[np.linspace(0, len(corners) - 1, _WIDTH_CORNERS).astype(np.int64)]
    found = facets(_difference_points(corners)) if len(corners) > 3 else None
    if found is None:  # flat (or too few) points
        return 0.0
    return max(0.0, float(found.offsets.min()))


def _difference_points(corners: np.ndarray) -> np.ndarray:
    """The pairwise differences of ``corners (n, 3)`` that can matter to their hull.

    Every row is one of the ``n**2`` differences ``c_i - c_j`` (the same floats), each
    once, in lexicographic order (``np.unique``'s). Left out are the rows that lie deeper
    than a margin inside an inner polytope of the difference body, the hull of its
    extreme points along a few fixed directions: such a row is no corner and no facet
    point of the hull, so the hull of what is kept is the hull of all (and dropping
    more could only shrink it, never widen it). Where that polytope cannot be built (a
    flat or degenerate set, non-finite values), and for fewer than ``_SCREEN_CORNERS``
    corners, every difference is kept, so the rows are then exactly ``np.unique`` of all
    the differences.

    Parameters
    ----------
    corners : (n, 3) float64, metres
        The hull corners.

    Returns
    -------
    (m, 3) float64, metres
        The differences kept, ``m <= n**2``.
    """
    full = corners[:, None, :] - corners[None, :, :]  # (n, n, 3); [j, i] = -[i, j]
    if not np.all(np.isfinite(full)):
        return np.unique(full.reshape(-1, 3), axis=0)
    whiten = _whitening(corners) if len(corners) >= _SCREEN_CORNERS else None
    # the screen works on the differences themselves mapped to whitened coordinates
    # (a linear map keeps what lies inside what; rounding is relative to each difference,
    # not to the corners' distance from the origin), where the difference body is about
    # round
    white = None if whiten is None else full @ whiten
    inner = None if white is None else _inner_polytope(white, corners @ whiten)
    if white is None or inner is None:
        i, j = np.triu_indices(len(corners), 1)  # every difference, each sign, and 0
        return _unique_rows(np.concatenate([full[i, j], full[j, i], full[:1, 0]]))
    # the ball of the polytope's inradius screens most pairs at a norm each, the rest
    # are tested against every facet and its opposite (the polytope is its own negative:
    # a pair is dropped when both its differences lie deep inside it)
    normals, offsets = inner
    margin = WIDTH_SCREEN_MARGIN * float(offsets.max())
    radius = float(offsets.min()) - margin
    i, j = np.nonzero(np.triu(np.einsum("ijk,ijk->ij", white, white) >= radius * radius, 1))
    along = np.abs(white[i, j] @ normals.T)  # (pairs, F): c_i - c_j and c_j - c_i
    keep = (along >= offsets - margin).any(axis=1)
    i, j = i[keep], j[keep]
    return _unique_rows(np.concatenate([full[i, j], full[j, i]]))


def _whitening(corners: np.ndarray) -> np.ndarray | None:
    """A (3, 3) map that makes the spread of ``corners (n, 3)`` about equal in every
    direction (``x @ W``), its condition number at most ``_WHITEN_CONDITION``; None for a
    flat or non-finite set."""
    centred = corners - corners.mean(axis=0)
    _, spread, axes = np.linalg.svd(centred, full_matrices=False)
    if len(spread) < 3 or not np.all(np.isfinite(spread)) or not spread[-1] > 0.0:
        return None
    spread = np.maximum(spread, spread[0] / _WHITEN_CONDITION)
    return np.asarray(axes.T / spread, dtype=np.float64)


def _inner_polytope(differences: np.ndarray, corners: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray] | None:
    """Facets ``a . x <= b`` (unit ``a (F, 3)``, ``b (F,)`` > 0) of a polytope inside the
    hull of ``differences (n, n, 3)`` (``[i, j]``: corner i less corner j): the hull of
    the differences extreme along ``_SCREEN_DIRECTIONS`` fixed directions over
    ``corners (n, 3)`` (the same coordinates, any origin), and their negatives. None where
    qhull refuses it or it does not hold the origin well inside."""
    from meshgrasp.statics.hull import qhull

    k = np.arange(_SCREEN_DIRECTIONS) + 0.5
    z = 1.0 - 2.0 * k / _SCREEN_DIRECTIONS
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (1.0 + 5.0**0.5) * k
    directions = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    along = corners @ directions.T  # (n, D)
    top, bottom = along.argmax(axis=0), along.argmin(axis=0)
    points = _unique_rows(np.concatenate([differences[top, bottom],
                                          differences[bottom, top]]))
    hull = qhull(points) if len(points) > 3 else None
    if hull is None:
        return None
    planes = _unique_rows(hull.equations)  # a facet's triangles share its plane
    normals, offsets = planes[:, :3], -planes[:, 3]
    if not np.all(np.isfinite(planes)) \
            or not float(offsets.min()) > 1e3 * WIDTH_SCREEN_MARGIN * float(offsets.max()):
        return None  # the origin is not safely inside: screen nothing
    return normals, offsets


def _unique_rows(rows: np.ndarray) -> np.ndarray:
    """``np.unique(rows, axis=0)`` for finite ``rows (m, k)``: the same rows in the same
    (lexicographic) order, by one lexsort instead of a sort of structured records
    (rows equal but for the sign of a zero are one row; either sign may be the one kept)."""
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    first = np.ones(len(ordered), dtype=bool)
    first[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    return ordered[first]
