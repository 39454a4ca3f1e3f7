"""A scene is not an object: the early refusal of :func:`meshgrasp.mesh.objects.load_object`
(private).

Uniting a mesh's overlapping bodies (:mod:`meshgrasp.mesh.repair`) costs more than linearly in
their number: 400 small overlapping boxes take about 18 s, PyBullet's
``samurai_monastry.obj`` (24,617 bodies, 125 m across) ran past 400 s. A mesh that is
both far larger than the gripper (more than :data:`meshgrasp.limits.MAX_EXTENT_RATIO`
times its opening) and made of more than :data:`meshgrasp.limits.MAX_SCENE_BODIES`
separate bodies is a scene (a building, a room, a whole shelf), or a model in the wrong
units: it is refused before the repair, in well under a second, with the size and the
scale hint. Either test alone keeps the usual path: a large single body (a model in
millimetres) loads with the size warning, an object-sized mesh of many bodies is united.
"""

from __future__ import annotations

import numpy as np

from meshgrasp.limits import MAX_EXTENT_RATIO, MAX_SCENE_BODIES

__all__ = ["check_not_a_scene"]


def _body_count(vertices: np.ndarray, faces: np.ndarray) -> int:
    """Bodies of the mesh: faces connected through shared vertices, after coincident
    vertices are merged (a triangle soup, as STL stores it, is not one body per face)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    _, index = np.unique(vertices, axis=0, return_inverse=True)
    corners = index.reshape(-1)[faces]  # (f, 3) merged vertex ids
    count = int(corners.max(initial=-1)) + 1
    rows = np.repeat(corners[:, 0], 2)
    cols = corners[:, 1:].reshape(-1)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(count, count))
    labels = connected_components(graph, directed=False)[1]
    return int(len(np.unique(labels[corners[:, 0]])))


def check_not_a_scene(vertices: np.ndarray, faces: np.ndarray, *,
                      gripper_width: float | None, name: str, scale: float) -> None:
    """Raise ``ValueError`` for a scene (module docstring), else return.

    Parameters
    ----------
    vertices : (n, 3) float64, metres
        The validated, scaled vertices.
    faces : (f, 3) int
        Faces indexing ``vertices``.
    gripper_width : float or None, metres
        The gripper's largest opening; None: the default ``ParallelJawGripper``'s.
    name : str
        The mesh, for the message.
    scale : float
        The scale it was loaded at, for the message.
    """
    if gripper_width is None:
        from meshgrasp.mesh.sizes import DEFAULT_GRIPPER_WIDTH

        gripper_width = DEFAULT_GRIPPER_WIDTH
    extent = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    if extent <= MAX_EXTENT_RATIO * gripper_width:
        return
    bodies = _body_count(vertices, faces)
    if bodies <= MAX_SCENE_BODIES:
        return
    raise ValueError(
        f"mesh {name} is {extent:.4g} m across at scale={scale:g} ({extent / gripper_width:,.0f}"
        f" times the gripper's {gripper_width:g} m opening) and has {bodies:,} separate "
        f"bodies: a scene, not one object to grasp (refused before uniting its bodies, "
        f"which would take very long: more than {MAX_SCENE_BODIES} bodies at more than "
        f"{MAX_EXTENT_RATIO} times the opening, meshgrasp.limits); pass one object, or the "
        "scale that brings it to metres if its units are not")
