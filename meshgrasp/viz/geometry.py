"""Rerun-free geometry of what is drawn: cones, cone edges, contact axes, gripper boxes.

Pure numpy functions over batched arrays (metres), testable without a recording.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshgrasp.gripper.parallel_jaw import fork_marker
from meshgrasp.statics.wrench import cone_edges as edge_directions
from meshgrasp.statics.wrench import tangent_basis

__all__ = [
    "cone_meshes", "cone_edge_segments", "quaternions_xyzw", "gripper_boxes", "box_edges",
    "contact_axes", "fork_points", "fork_strips", "posed", "drawn_indices", "set_links",
    "links_per_set", "bounding_sphere",
]



def cone_meshes(points: np.ndarray, normals: np.ndarray, friction: float, height: float,
                *, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the true Coulomb cones, drawn outside the surface.

    Cone k has its apex at ``points[k]``, its axis along ``-normals[k]`` (out of the
    object) and half-angle ``atan(friction)``: the lines of action of every force a finger
    may push with (a force pushes from inside the cone towards the apex).

    Parameters
    ----------
    points : (k, 3) float64, metres
        Contact points.
    normals : (k, 3) float64
        Unit normals pointing INTO the object.
    friction : float
        Coulomb coefficient mu (>= 0).
    height : float, metres
        Distance from apex to rim along the axis.
    segments : int
        Triangles per cone.

    Returns
    -------
    vertices : (k * (segments + 1), 3) float64, metres
    triangles : (k * segments, 3) uint32

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import cone_meshes
    >>> vertices, triangles = cone_meshes(np.array([[0.025, 0.0, 0.0]]),
    ...                                   np.array([[-1.0, 0.0, 0.0]]), 0.5, 0.02)
    >>> vertices.shape, triangles.shape  # the apex and a rim of 24
    ((25, 3), (24, 3))
    >>> vertices[0].tolist(), bool(np.allclose(vertices[1:, 0], 0.045))  # rim outside
    ([0.025, 0.0, 0.0], True)
    """
    k = len(points)
    # the statics code's own tangent basis: drawn pyramid edges are the wrench matrix's
    t1, t2 = tangent_basis(normals)
    theta = 2 * np.pi * np.arange(segments) / segments
    ring = (np.cos(theta)[None, :, None] * t1[:, None, :]
            + np.sin(theta)[None, :, None] * t2[:, None, :])
    rim = (points - height * normals)[:, None, :] + friction * height * ring
    vertices = np.concatenate([points[:, None, :], rim], axis=1).reshape(-1, 3)
    base = (np.arange(k) * (segments + 1))[:, None]
    j = np.arange(segments)[None, :]
    tri = np.stack([np.broadcast_to(base, (k, segments)), base + 1 + j,
                    base + 1 + (j + 1) % segments], axis=-1)
    return vertices, tri.reshape(-1, 3).astype(np.uint32)


def cone_edge_segments(points: np.ndarray, normals: np.ndarray, friction: float,
                       height: float, num_edges: int) -> np.ndarray:
    """Line segments along the linearized cone edges, (k * num_edges, 2, 3), metres.

    Segments to draw along the edge DIRECTIONS of :func:`meshgrasp.statics.wrench.cone_edges`:
    edge j, ``d_j = n + mu (cos(2 pi j/m) t1 + sin(2 pi j/m) t2)`` (the edges the wrench
    matrix uses), is drawn from ``p - height * d_j`` (on the true cone's rim: the pyramid is
    inscribed) to the contact ``p``.

    Parameters
    ----------
    points : (k, 3) float64, metres
        Contact points.
    normals : (k, 3) float64
        Unit normals pointing INTO the object.
    friction : float
        Coulomb coefficient mu (>= 0).
    height : float, metres
        Length scale of the drawn edges (the true cone's height).
    num_edges : int
        Edges m of each linearized cone (>= 3).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import cone_edge_segments
    >>> seg = cone_edge_segments(np.array([[0.025, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]]),
    ...                          0.5, 0.02, 8)
    >>> seg.shape, bool(np.allclose(seg[:, 1], [0.025, 0.0, 0.0]))  # all end at the contact
    ((8, 2, 3), True)
    """
    d = edge_directions(normals, np.full(len(normals), friction), num_edges)
    start = points[:, None, :] - height * d
    end = np.broadcast_to(points[:, None, :], start.shape)
    return np.stack([start, end], axis=2).reshape(-1, 2, 3)


def quaternions_xyzw(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(n, 4)``, ``x, y, z, w`` (rerun's order), of rotation matrices
    ``(n, 3, 3)``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import quaternions_xyzw
    >>> quaternions_xyzw(np.eye(3)[None])
    array([[0., 0., 0., 1.]])
    """
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(rotations).as_quat()  # scipy's order is xyzw, as rerun's



def gripper_boxes(gripper: Any, widths: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """The boxes a gripper is made of, closed to each grasp's width, or None when the
    gripper is not made of boxes.

    A :class:`~meshgrasp.gripper.parallel_jaw.ParallelJawGripper` with the default box
    geometry gives its own ``boxes(w)`` (finger at -x, finger at +x, palm, then both sides
    of each link: the hand's own shape, the boxes fcl checks) at ``w = width`` clipped to
    its opening range. One built with ``from_mesh`` gives None (its ``boxes()``
    are only the bounding boxes of its meshes, not its geometry): it is drawn as its mesh,
    fully open.
    So does a duck-typed gripper with ``mesh()`` only.

    Parameters
    ----------
    gripper : ParallelJawGripper
    widths : (n,) float, metres

    Returns
    -------
    extents : (m, 3) float64, metres
    transforms : (n, m, 4, 4) float64
        Gripper-from-box transforms of each grasp's boxes.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.viz.geometry import gripper_boxes
    >>> extents, transforms = gripper_boxes(ParallelJawGripper(), [0.04])
    >>> extents.shape, transforms.shape
    ((3, 3), (1, 3, 4, 4))
    >>> transforms[0, :, 0, 3].round(5).tolist()  # box centres in x: fingers closed to 4 cm
    [-0.03325, 0.03325, 0.0]
    """
    boxes = getattr(gripper, "boxes", None)
    lo, hi = getattr(gripper, "min_width", None), getattr(gripper, "max_width", None)
    if boxes is None or lo is None or hi is None or getattr(gripper, "has_meshes", False):
        return None
    # Box fingers translate along x with the opening and the palm stays: every box
    # transform is affine in the width, so two calls give them all (no call per grasp).
    extents, t_lo = boxes(lo)
    _, t_hi = boxes(hi)
    w = np.clip(np.asarray(widths, dtype=np.float64), lo, hi)
    s = ((w - lo) / (hi - lo))[:, None, None, None]
    transforms = (1.0 - s) * np.asarray(t_lo)[None] + s * np.asarray(t_hi)[None]
    return np.asarray(extents, dtype=np.float64), transforms


#: The 12 edges of a box as pairs of corner indices; corner k is at ``(+-1, +-1, +-1)``
#: half sizes with bit 2, 1, 0 of ``k`` choosing the sign of x, y, z.
_BOX_EDGES = np.array([(a, a | bit) for bit in (1, 2, 4) for a in range(8) if not a & bit])


def box_edges(extents: np.ndarray, transforms: np.ndarray) -> np.ndarray:
    """The 12 edges of each box, as segments: a box's outline, cheap to draw.

    Parameters
    ----------
    extents : (m, 3) float, metres
        Side lengths of each box along its own axes.
    transforms : (..., m, 4, 4) float
        Frame-from-box transforms (the leading axes, e.g. one per grasp, are kept).

    Returns
    -------
    (..., m, 12, 2, 3) float64, metres
        Both ends of every edge, in the transforms' frame.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import box_edges
    >>> edges = box_edges(np.array([[0.02, 0.04, 0.06]]), np.eye(4)[None])
    >>> edges.shape
    (1, 12, 2, 3)
    >>> np.linalg.norm(edges[0, :, 1] - edges[0, :, 0], axis=1).round(3).tolist()
    [0.06, 0.06, 0.06, 0.06, 0.04, 0.04, 0.04, 0.04, 0.02, 0.02, 0.02, 0.02]
    """
    half = 0.5 * np.asarray(extents, dtype=np.float64)
    t = np.asarray(transforms, dtype=np.float64)
    bits = (np.arange(8)[:, None] >> np.array([2, 1, 0])[None, :]) & 1
    signs = 2.0 * bits - 1.0  # (8, 3)
    corners = signs[None] * half[:, None, :]  # (m, 8, 3), box frame
    world = np.einsum("...mij,mkj->...mki", t[..., :3, :3], corners) + t[..., None, :3, 3]
    return world[..., _BOX_EDGES, :]


def contact_axes(contacts: np.ndarray, overhang: float) -> np.ndarray:
    """Each grasp's contact axis: the segment from contact 0 to contact 1, extended by
    ``overhang`` metres beyond each contact (so that it shows outside an opaque object).

    Parameters
    ----------
    contacts : (n, 2, 3) float, metres
    overhang : float, metres

    Returns
    -------
    (n, 2, 3) float64, metres

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import contact_axes
    >>> contact_axes(np.array([[[0.025, 0.0, 0.0], [-0.025, 0.0, 0.0]]]), 0.01)
    array([[[ 0.035,  0.   ,  0.   ],
            [-0.035,  0.   ,  0.   ]]])
    """
    c = np.asarray(contacts, dtype=np.float64)
    axis = c[:, 1] - c[:, 0]
    u = axis / np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-300)
    return np.stack([c[:, 0] - overhang * u, c[:, 1] + overhang * u], axis=1)




def fork_points(gripper: Any, widths: Any) -> tuple[np.ndarray, np.ndarray]:
    """The fork marker of each grasp in the gripper's base frame, closed to its width.

    ACRONYM's and GraspGen's line fork (:func:`meshgrasp.gripper.parallel_jaw.fork_marker`: a stem
    from the base origin to the top of the palm, a crossbar there, two fingers up to the
    fingertips), in the gripper's own dimensions, but with its fingers at the grasp's
    width, ``x = +-w/2``: they pass through the two contacts (at ``z = tcp_offset``).

    Parameters
    ----------
    gripper : ParallelJawGripper
    widths : (n,) float, metres
        Clipped to the gripper's opening range.

    Returns
    -------
    stems : (n, 4, 3) float64, metres
        From the base origin to the top of the palm, in four evenly spaced points (four
        like ``forks``: strips of one length go to rerun as one array, fast).
    forks : (n, 4, 3) float64, metres
        One strip: -x fingertip, -x finger base, +x finger base, +x fingertip.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.viz.geometry import fork_points
    >>> stems, forks = fork_points(ParallelJawGripper(), [0.04])
    >>> stems.shape, forks.shape
    ((1, 4, 3), (1, 4, 3))
    >>> forks[0].round(4)  # fingertip, finger base, finger base, fingertip
    array([[-0.02  ,  0.    ,  0.1122],
           [-0.02  ,  0.    ,  0.066 ],
           [ 0.02  ,  0.    ,  0.066 ],
           [ 0.02  ,  0.    ,  0.1122]])
    """
    seg = fork_marker(gripper)
    palm_top, tip = float(seg[0, 1, 2]), float(seg[2, 1, 2])
    w = np.clip(np.asarray(widths, dtype=np.float64), gripper.min_width, gripper.max_width)
    n = len(w)
    stems = np.zeros((n, 4, 3))
    stems[:, :, 2] = palm_top * np.linspace(0.0, 1.0, 4)
    forks = np.zeros((n, 4, 3))
    forks[:, :, 0] = np.outer(0.5 * w, [-1.0, -1.0, 1.0, 1.0])
    forks[:, :, 2] = [tip, palm_top, palm_top, tip]
    return stems, forks


def fork_strips(stems: np.ndarray, forks: np.ndarray) -> np.ndarray:
    """(2n, 4, 3): each grasp's stem then its fork, interleaved, as one strip array.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.viz.geometry import fork_points, fork_strips
    >>> fork_strips(*fork_points(ParallelJawGripper(), [0.04, 0.06])).shape
    (4, 4, 3)
    """
    return np.stack([stems, forks], axis=1).reshape(-1, 4, 3)


def posed(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points given per pose in its local frame, (n, k, 3), moved by ``poses`` (n, 4, 4)
    to the object frame.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import posed
    >>> pose = np.eye(4)[None]
    >>> pose[0, :3, 3] = (0.0, 0.0, 0.1)
    >>> posed(pose, np.zeros((1, 2, 3)))
    array([[[0. , 0. , 0.1],
            [0. , 0. , 0.1]]])
    """
    return np.einsum("nij,nkj->nki", poses[:, :3, :3], points) + poses[:, None, :3, 3]


def drawn_indices(count: int, max_grasps: int | None, *, best: bool = False) -> np.ndarray:
    """Which of ``count`` grasps, ranked best first, to draw together.

    All when ``max_grasps`` is None or at least ``count``; else the best ``max_grasps``
    (``best=True``) or ``max_grasps`` spread evenly over the whole ranking: the best, the
    worst and those between, so that failures (ranked last) are in view too.

    Returns
    -------
    (m,) int64, increasing

    Examples
    --------
    >>> from meshgrasp.viz.geometry import drawn_indices
    >>> drawn_indices(10, 4)  # spread: the best, the worst and two between
    array([0, 3, 6, 9])
    >>> drawn_indices(10, 4, best=True), drawn_indices(3, None)
    (array([0, 1, 2, 3]), array([0, 1, 2]))
    """
    if max_grasps is None or max_grasps >= count:
        return np.arange(count)
    if best or max_grasps <= 1:
        return np.arange(max_grasps)
    return np.unique(np.round(np.linspace(0, count - 1, max_grasps)).astype(np.int64))


def set_links(contacts: np.ndarray) -> np.ndarray:
    """Lines linking the contacts of each contact set, as strips.

    Two contacts: the segment between them; three: the closed triangle; more: a star from
    the set's centroid to each contact (a polygon through unordered points could cross
    itself).

    Parameters
    ----------
    contacts : (n, k, 3) float, metres

    Returns
    -------
    (m, p, 3) float64, metres
        ``m = n`` strips of ``p = 2`` (k = 2) or ``4`` (k = 3) points, else ``m = n k``
        strips of 2 points, set by set.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import set_links
    >>> set_links(np.zeros((2, 3, 3))).shape  # closed triangles: 4 points each
    (2, 4, 3)
    >>> set_links(np.zeros((2, 5, 3))).shape  # stars: 5 segments per set
    (10, 2, 3)
    """
    c = np.asarray(contacts, dtype=np.float64)
    n, k = c.shape[:2]
    if k <= 2:
        return c
    if k == 3:
        return np.concatenate([c, c[:, :1]], axis=1)
    centre = np.broadcast_to(c.mean(axis=1, keepdims=True), c.shape)
    return np.stack([centre, c], axis=2).reshape(n * k, 2, 3)


def links_per_set(contacts: int) -> int:
    """How many strips :func:`set_links` gives per set of ``contacts`` contacts.

    Examples
    --------
    >>> from meshgrasp.viz.geometry import links_per_set
    >>> links_per_set(3), links_per_set(5)
    (1, 5)
    """
    return 1 if contacts <= 3 else contacts


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (of the bounding box) and radius of a sphere holding ``points`` (m, 3).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.geometry import bounding_sphere
    >>> bounding_sphere(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]))
    (array([0.05, 0.  , 0.  ]), 0.05)
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    c = 0.5 * (lo + hi)
    return c, float(np.linalg.norm(p - c, axis=1).max())
