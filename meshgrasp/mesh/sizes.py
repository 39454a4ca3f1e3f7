"""Is a mesh's size plausible for a parallel-jaw grasp? The size hint of
:func:`meshgrasp.mesh.objects.load_object` (and ``meshgrasp sample`` / ``generate``).

A mesh whose largest extent lies outside what a gripper can hold, or whose narrowest width
does not fit the opening, most likely was not modelled in metres: :func:`size_hint` names
the scale that brings it into range (standard unit factors first, else a power of ten).
"""

from __future__ import annotations

import numpy as np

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


#: metres: the default gripper's largest opening (the Panda hand's 8 cm stroke), what the
#: size checks compare an object with when no gripper is named. The mesh layer sits below
#: the gripper, so it holds the number; tests/mesh/test_sizes.py keeps it equal to
#: ``ParallelJawGripper().max_width``.
DEFAULT_GRIPPER_WIDTH = 0.08


def size_hint(vertices: np.ndarray, *, scale: float = 1.0,
              gripper_width: float | None = None) -> str | None:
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
    lower bound, never more than the true width. 0 for a flat set.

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
    differences = (corners[:, None, :] - corners[None, :, :]).reshape(-1, 3)
    found = facets(np.unique(differences, axis=0)) if len(corners) > 3 else None
    if found is None:  # flat (or too few) points
        return 0.0
    return max(0.0, float(found.offsets.min()))
