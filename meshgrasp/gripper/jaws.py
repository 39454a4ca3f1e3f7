"""Close a parallel-jaw gripper on a mesh from any pose: collision, first touch, contact patches.

:func:`close_jaws` answers, for a batch of gripper poses, what a real parallel-jaw gripper
placed there would touch:

1. **Collision.** The fully open gripper (:meth:`ParallelJawGripper.body`) is checked
   against the object with its :class:`~meshgrasp.mesh.collision.ObjectCollision` (python-fcl,
   batched). A pose that collides is flagged and goes no further.
2. **Closing.** Each finger's inner face (the *pad*) is sampled by a grid of points,
   ``pad_spacing`` apart, over the whole face: its width along ``y`` and its length along
   ``z`` from the finger base to the fingertip. From every pad point a ray is cast along
   the closing axis towards the other finger (finger 0 at ``-x`` moves along ``+x``,
   finger 1 along ``-x``), all rays of all poses in one call of the sampler's ray engine
   (embree through embreex or pyemblite, else trimesh's numpy engine, with the same first
   hits; see :func:`meshgrasp.mesh.surface.ray_engine_name`). A box finger
   sweeps exactly its pad face, so the rays cover the swept volume up to the grid's
   resolution. A ray's hit is kept when it lies within the opening (before the other
   finger's open pad). Each finger stops at its first touch: the smallest hit distance of
   its pad points. The fingers close independently (the object or the arm complies), as
   Dex-Net's and GraspNet's closing does.
3. **Patches.** The contact patch of a finger is every pad point whose hit lies within
   ``patch_tolerance`` of that finger's first touch, so a pad closing flat on a face or
   on a thin wall touches along the whole overlap, not at one point. The default,
   :data:`PATCH_TOLERANCE` (4 mm), is the pad *settled* against the surface, not the pad
   at first touch: squeezed at the Franka hand's 70 N the object (or the pad) turns until
   the pad lies flat on it, and a 46 mm pad that settles through about 5 degrees closes a
   gap of 46 mm * sin(5 deg) = 4.0 mm across its length. Measured against MuJoCo labels
   (``benchmarks/physics.py --poseeval-only``, 37 objects, 592 sampler grasps and
   first-touch negatives, friction 0.5; ``docs/evaluate.md``) whole pads at 4 mm agreed
   with *held* on 0.90 of the grasps (precision 0.95, recall 0.94), the single closing
   line (``pad="point"``) on 0.83, and whole pads at first touch (:data:`PAD_COMPLIANCE`,
   0.5 mm: only the rubber's compression) on 0.36, with recall 0.28: that strict patch
   misses the contact the settled pad makes and calls most grasps that hold failures. On
   592 unfiltered candidate poses the default (with the facet normals below) is right on
   0.68 of them, the strict patch on 0.51. Pass ``patch_tolerance=PAD_COMPLIANCE`` for
   the strict, first-touch model (a part that cannot turn in the hand).
4. **Width and contact.** The width at contact is the opening minus both fingers'
   travel. A pose has contact when both fingers touch before the gripper is closed to
   ``min_width``; a finger that closes on nothing (no hit within the opening) leaves the
   pose with no contact.

Contact normals follow the pad, not the mesh facet, where the pad decides them: a rigid
flat pad touching the object at a point of its face's *interior* can only be tangent to
the object there (or press an edge or a vertex of it), so the contact normal is the
pad's normal, the closing direction. At a point on the pad's *border* (its first or last
row or column) whose hit facet recedes from the pad towards the pad's interior, the pad's
edge presses on that facet, and the contact normal is the facet's (oriented to face the
finger). This is what makes a wedge squeezed by the fingertips need ``mu > tan(alpha)``
while a box edge pressed into the middle of a pad needs no friction to be squeezed. A
patch point the pad reaches only by settling (its hit more than :data:`PAD_COMPLIANCE`
beyond the first touch) is one the pad turned onto, so it presses that facet: its normal
is the facet's (``settled_normals="facet"``, the default). That keeps the wedge's
``mu > tan(alpha)`` at the settled tolerance: a rigid pad cannot lie flat on both faces of
a wedge at once. ``settled_normals="pad"`` is the optimistic bound (the object turned
flush on both pads).

Each patch is summarised by up to four *extreme points*: the patch points farthest along
the pad's four diagonal directions (``+-y +-z``), the corners of a rectangular patch and
the two ends of a line. For a fixed cone edge the wrench column of a point contact is
affine in the contact point, so the extreme points stand for the whole patch exactly when
every patch point has **one shared normal**, theirs, and lies in their convex hull (a flat
face whose patch is a rectangle of the pad grid, or a segment). A curved patch (normals
that differ across it: facet normals at border and settled points) or a flat one whose
outline has corners the four diagonals miss is approximated from below: the extremes are
some of the patch's points, their cone is at most the patch's, so a verdict of closure
from them stays conservative. How :mod:`meshgrasp.evaluate.poses` turns them into wrench
columns, and when they are exact, is documented there and in ``docs/evaluate.md``.

The gripper frame is the one ``gripper.boxes()`` is expressed in (the BASE frame once the
TCP offset is part of the gripper); the pad geometry is read from the first two boxes (the
fingers at ``-x`` and ``+x``) by :func:`pad_grid`, the one function here that reads the
gripper's frame. A gripper built from meshes (:meth:`ParallelJawGripper.from_mesh`) is
closed with the pads of its fingers' bounding boxes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from meshgrasp._checks import check_instance, check_positive
from meshgrasp.frames import check_poses
from meshgrasp.grasps import Grasps
from meshgrasp.mesh.surface import first_hits

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["PAD_COMPLIANCE", "PATCH_TOLERANCE", "PAD_SPACING", "PadGrid", "JawClosure",
           "pad_grid", "close_jaws", "tcp_offset", "as_poses"]

#: Relative round-off (of the opening) within which a closing that reaches ``min_width``
#: touches at ``min_width``: contact, width ``min_width``.
WIDTH_ROUND_OFF = 1e-12

#: Strict (first-touch) patch tolerance, metres: about how far a rubber fingertip pad
#: compresses under a grasping force (a few newtons on 1-2 mm of rubber). The patch of a
#: pad that does not turn; the default until physics showed it misses settled contact.
PAD_COMPLIANCE = 5e-4

#: Default patch tolerance, metres: pad points whose hit lies within this distance of the
#: finger's first touch are in contact. The pad settled flat: a 46 mm pad turning through
#: about 5 degrees, 46 mm * sin(5 deg) = 4.0 mm; the most accurate tolerance against
#: MuJoCo labels (module docstring, step 3; ``benchmarks/physics_results.md``).
PATCH_TOLERANCE = 4e-3

#: Default distance between neighbouring pad sample points, metres (the grid's resolution:
#: 8 x 17 points on the Franka hand's 21 x 46 mm finger pad).
PAD_SPACING = 3e-3

#: Pad directions whose extremes summarise a patch: the diagonals (+-y, +-z) of the pad.
_EXTREME_DIRECTIONS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])


@dataclasses.dataclass(frozen=True, eq=False)
class PadGrid:
    """The sample points of both finger pads at full opening, in the gripper frame.

    Attributes
    ----------
    points : (2, g, 3) float64, metres
        Ray origins on each finger's inner face: finger 0 (at ``-x``), then finger 1.
    directions : (2, 3) float64
        Closing direction of each finger: ``+x`` for finger 0, ``-x`` for finger 1.
    uv : (g, 2) float64, metres
        Pad coordinates ``(y, z)`` of the points (the same for both fingers).
    border : (g, 4) bool
        Whether the point lies on the pad's ``-y``, ``+y``, ``-z`` (finger base) or ``+z``
        (fingertip) border.
    shape : (int, int)
        Points along ``y`` and along ``z``.
    span : float, metres
        Distance between the two open pads (the gripper's ``max_width``).
    min_width : float, metres
        The gripper's smallest opening.
    tip : float, metres
        ``z`` of the fingertips in the gripper frame.
    """

    points: np.ndarray
    directions: np.ndarray
    uv: np.ndarray
    border: np.ndarray
    shape: tuple[int, int]
    span: float
    min_width: float
    tip: float

    def __len__(self) -> int:
        return len(self.uv)


def tcp_offset(gripper: ParallelJawGripper) -> float:
    """``z`` of the grasp centre (TCP) in the gripper's base frame, metres.

    The one place the jaws read the base-to-TCP conversion: ``gripper.tcp_offset``
    (:func:`meshgrasp.gripper.parallel_jaw.tcp_poses` applies the same offset to poses).

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.jaws import tcp_offset
    >>> tcp_offset(ParallelJawGripper())
    0.1034
    """
    return float(gripper.tcp_offset)


def pad_grid(gripper: ParallelJawGripper, spacing: float = PAD_SPACING,
             pad: str | tuple[float, float] = "finger") -> PadGrid:
    """The pad sample points of ``gripper`` at full opening.

    Parameters
    ----------
    gripper : ParallelJawGripper
        Its first two collision boxes (``gripper.boxes()``) are the fingers at ``-x`` and
        ``+x``; their inner faces are the pads.
    spacing : float, metres
        Largest distance between neighbouring points along ``y`` and ``z`` (> 0); each
        pad gets ``ceil(extent / spacing) + 1`` points per axis, borders included.
    pad : "finger", "point" or (float, float)
        The pad: ``"finger"`` the finger's whole inner face; ``"point"`` one point at the
        grasp centre's height (``y = 0``, ``z`` of the TCP), the single closing line of
        Dex-Net and GraspNet; ``(width, length)`` in metres, a pad of that size centred
        there, clipped to the finger's face.

    Returns
    -------
    PadGrid

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.jaws import pad_grid
    >>> grid = pad_grid(ParallelJawGripper())
    >>> grid.shape, len(grid)  # rows along the pad's length, columns across its width
    ((8, 17), 136)
    """
    spacing = check_positive("pad_spacing", spacing, unit="metres")
    extents, transforms = gripper.boxes(gripper.max_width)
    if len(extents) < 2 or not np.allclose(transforms[:2, :3, :3], np.eye(3)):
        raise ValueError("gripper must have two axis-aligned finger boxes first (finger at "
                         "-x, finger at +x), as ParallelJawGripper.boxes() describes")
    centre = transforms[:2, :3, 3]
    inner = np.array([centre[0, 0] + extents[0, 0] / 2, centre[1, 0] - extents[1, 0] / 2])
    lo = centre[0, 1:] - extents[0, 1:] / 2
    hi = centre[0, 1:] + extents[0, 1:] / 2
    tip = float(hi[1])
    if isinstance(pad, str) and pad == "finger":
        pass
    elif isinstance(pad, str) and pad == "point":
        lo = hi = np.array([0.0, min(max(tcp_offset(gripper), lo[1]), hi[1])])
    elif not isinstance(pad, str) and np.ndim(pad) == 1 and len(pad) == 2:
        size = np.array([check_positive("pad width", pad[0], allow_zero=True, unit="metres"),
                         check_positive("pad length", pad[1], allow_zero=True,
                                        unit="metres")])
        mid = np.array([0.0, tcp_offset(gripper)])
        lo, hi = np.maximum(lo, mid - size / 2), np.minimum(hi, mid + size / 2)
        if np.any(lo > hi):
            raise ValueError(f"pad {tuple(pad)} centred on the TCP misses the finger's face")
    else:
        raise ValueError(f"pad must be 'finger', 'point' or (width, length) in metres, "
                         f"got {pad!r}")
    counts = [int(math.ceil((h - low) / spacing)) + 1 for low, h in zip(lo, hi, strict=True)]
    ys = np.linspace(lo[0], hi[0], counts[0])
    zs = np.linspace(lo[1], hi[1], counts[1])
    yy, zz = np.meshgrid(ys, zs, indexing="ij")
    uv = np.column_stack([yy.ravel(), zz.ravel()])
    iy, iz = (a.ravel() for a in np.meshgrid(np.arange(counts[0]), np.arange(counts[1]),
                                             indexing="ij"))
    border = np.column_stack([iy == 0, iy == counts[0] - 1, iz == 0, iz == counts[1] - 1])
    points = np.zeros((2, len(uv), 3))
    points[:, :, 0] = inner[:, None]
    points[:, :, 1:] = uv[None]
    return PadGrid(points=points, directions=np.array([[1.0, 0, 0], [-1.0, 0, 0]]), uv=uv,
                   border=border, shape=(counts[0], counts[1]),
                   span=float(inner[1] - inner[0]), min_width=float(gripper.min_width),
                   tip=tip)


@dataclasses.dataclass(frozen=True, eq=False)
class JawClosure:
    """What the jaws touched at each pose (see the module docstring).

    Rows of poses that collide or have no contact hold NaN points and normals, a NaN
    width and empty patches.

    Attributes
    ----------
    collides : (n,) bool
        The fully open gripper touches, penetrates or encloses the object.
    contact : (n,) bool
        Both fingers touched the object (and the opening at contact is at least the
        gripper's ``min_width``); False where ``collides``.
    widths : (n,) float64, metres
        Distance between the pads at contact.
    travel : (n, 2) float64, metres
        How far each finger moved from the open pad to its first touch.
    first_touch : (n, 2, 3) float64, metres
        The hit of each finger's first-touching pad point (object frame).
    first_normals : (n, 2, 3) float64
        The contact normal there (unit, pointing into the object).
    patch : (n, 2, g) bool
        Pad points in each finger's contact patch.
    patch_sizes : (n, 2) int64
        Pad points in each patch (0 without contact).
    patch_points : (n, 2, 4, 3) float64, metres
        Each patch's extreme points (along the pad diagonals ``+y+z, +y-z, -y+z, -y-z``;
        repeated when the patch is a line or a point), on the object's surface.
    patch_normals : (n, 2, 4, 3) float64
        Unit contact normals at the extreme points, pointing into the object.
    patch_corners : (n, 2) int64
        Distinct extreme points per patch: 1 (a point), 2 (a line), 3 or 4 (an area).
    grid : PadGrid
        The pad points the rays started from.
    """

    collides: np.ndarray
    contact: np.ndarray
    widths: np.ndarray
    travel: np.ndarray
    first_touch: np.ndarray
    first_normals: np.ndarray
    patch: np.ndarray
    patch_sizes: np.ndarray
    patch_points: np.ndarray
    patch_normals: np.ndarray
    patch_corners: np.ndarray
    grid: PadGrid

    def __len__(self) -> int:
        return len(self.collides)


def as_poses(poses: object, name: str = "poses") -> np.ndarray:
    """``poses`` as ``(n, 4, 4)`` float64 rigid transforms (a single ``(4, 4)`` gives n=1;
    a :class:`~meshgrasp.grasps.Grasps` gives its ``poses``, as
    :func:`meshgrasp.physics.simulate_grasps` takes it): :func:`meshgrasp.frames.check_poses`.

    Raises
    ------
    ValueError
        Naming ``name`` and the first bad pose: not finite, a wrong shape, a last row
        other than ``0 0 0 1``, or a rotation that is not orthonormal with determinant +1.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.gripper.jaws import as_poses
    >>> as_poses(np.eye(4)).shape
    (1, 4, 4)
    >>> as_poses(np.diag([1.0, 1.0, -1.0, 1.0]))
    Traceback (most recent call last):
    ...
    ValueError: poses must be rigid transforms: pose 0: rotation is a reflection ...
    """
    if isinstance(poses, Grasps):
        return check_poses(poses.poses, f"{name}.poses")
    return check_poses(poses, name)


def close_jaws(obj: GraspObject, gripper: ParallelJawGripper, poses: object, *,
               pad: str | tuple[float, float] = "finger", pad_spacing: float = PAD_SPACING,
               patch_tolerance: float = PATCH_TOLERANCE,
               settled_normals: str = "facet", check_collision: bool = True) -> JawClosure:
    """Close the gripper's jaws on the object from each pose.

    Parameters
    ----------
    obj : GraspObject
        The object (its mesh is ray-cast, its collision geometry checks the open gripper).
    gripper : ParallelJawGripper
        The gripper; its finger boxes give the pads (see :func:`pad_grid`).
    poses : (n, 4, 4) or (4, 4) float64, or Grasps
        Object-from-gripper transforms, metres, in the frame of ``gripper.boxes()`` (the
        gripper's base frame: ``+z`` approaches, ``x`` closes); a ``Grasps`` gives its
        ``poses``.
    pad : "finger", "point" or (width, length)
        The pad region (see :func:`pad_grid`); ``"point"`` reduces the jaws to the single
        closing line through the grasp centre.
    pad_spacing : float, metres
        Pad grid resolution (> 0).
    patch_tolerance : float, metres
        Pad points within this distance of a finger's first touch form its patch (>= 0);
        default :data:`PATCH_TOLERANCE` (the settled pad), :data:`PAD_COMPLIANCE` for the
        strict first-touch patch.
    settled_normals : {"facet", "pad"}
        Contact normal at patch points the pad reaches only by settling (hit farther than
        :data:`PAD_COMPLIANCE` beyond the first touch): ``"facet"`` (default) the hit
        facet's, as the pad that turned onto it presses it; ``"pad"`` the closing
        direction, the optimistic bound where the object turns flush on both pads (a
        wedge then needs no friction: :mod:`meshgrasp.sampling.negatives` uses it only to reject
        candidates that might hold).
    check_collision : bool
        Check the open gripper against the object first (default). False closes the jaws
        from every pose, as point fingers that pass through the object would (``collides``
        is then all False): Dex-Net's closing, which checks no gripper geometry
        (:func:`meshgrasp.evaluate.robust.robust_quality` with ``collisions="score"``).

    Returns
    -------
    JawClosure

    Examples
    --------
    A 5 cm wide box, the grasp centre at its centre, the jaws closing along ``x``:

    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, close_jaws, load_object
    >>> from meshgrasp.gripper.parallel_jaw import base_poses
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.06)))
    >>> gripper = ParallelJawGripper()
    >>> jaws = close_jaws(box, gripper, base_poses(np.eye(4), gripper.tcp_offset))
    >>> jaws.collides, jaws.contact, jaws.widths
    (array([False]), array([ True]), array([0.05]))
    """
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject
    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    check_instance("gripper", gripper, ParallelJawGripper)
    poses = as_poses(poses)
    tol = check_positive("patch_tolerance", patch_tolerance, allow_zero=True, unit="metres")
    if settled_normals not in ("facet", "pad"):
        raise ValueError(f"settled_normals must be 'facet' or 'pad', got {settled_normals!r}")
    grid = pad_grid(gripper, pad_spacing, pad)
    n, g = len(poses), len(grid)
    collides = (np.asarray(obj.collision.in_collision(gripper.body(), poses), dtype=bool)
                if n and check_collision else np.zeros(n, dtype=bool))
    free = np.flatnonzero(~collides)
    dist, normals, facets, hits = _cast_pads(obj, grid, poses[free])
    first = dist.min(axis=2)  # (m, 2)
    widths_free = grid.span - first.sum(axis=1)
    # touching at min_width counts; within round-off of it too (a fingertip that starts
    # inside the object meets the other on the same facet, width 0 only to round-off)
    touched = np.isfinite(first).all(axis=1) & (
        widths_free >= grid.min_width - WIDTH_ROUND_OFF * grid.span)
    widths_free = np.maximum(widths_free, grid.min_width)
    patch_free = touched[:, None, None] & (dist <= first[..., None] + tol)
    # A point the pad reaches only by settling (beyond the rubber's compression) is one
    # the pad turned onto: it presses that facet, so the normal is the facet's.
    if settled_normals == "facet":
        settled = (dist > first[..., None] + PAD_COMPLIANCE)[..., None]
        normals = np.where(settled, facets, normals)

    out_contact = np.zeros(n, dtype=bool)
    out_contact[free] = touched
    widths = np.full(n, np.nan)
    travel = np.full((n, 2), np.nan)
    first_touch = np.full((n, 2, 3), np.nan)
    first_normals = np.full((n, 2, 3), np.nan)
    patch = np.zeros((n, 2, g), dtype=bool)
    patch_points = np.full((n, 2, 4, 3), np.nan)
    patch_normals = np.full((n, 2, 4, 3), np.nan)
    corners = np.zeros((n, 2), dtype=np.int64)

    rows = free[touched]
    t_idx = np.flatnonzero(touched)
    if len(rows):
        widths[rows] = widths_free[touched]
        travel[rows] = first[touched]
        pm = patch_free[touched]
        patch[rows] = pm
        d, nrm, pts = dist[touched], normals[touched], hits[touched]
        ii, ff = np.arange(len(t_idx))[:, None], np.arange(2)[None, :]
        k = np.argmin(d, axis=2)
        first_touch[rows] = pts[ii, ff, k]
        first_normals[rows] = nrm[ii, ff, k]
        proj = grid.uv @ _EXTREME_DIRECTIONS.T  # (g, 4)
        score = np.where(pm[..., None], proj[None, None], -np.inf)  # (t, 2, g, 4)
        ext = np.argmax(score, axis=2)  # (t, 2, 4)
        patch_points[rows] = pts[ii[..., None], ff[..., None], ext]
        patch_normals[rows] = nrm[ii[..., None], ff[..., None], ext]
        srt = np.sort(ext, axis=2)
        corners[rows] = 1 + np.count_nonzero(np.diff(srt, axis=2), axis=2)
    patch_sizes = patch.sum(axis=2).astype(np.int64)
    return JawClosure(collides=collides, contact=out_contact, widths=widths, travel=travel,
                      first_touch=first_touch, first_normals=first_normals, patch=patch,
                      patch_sizes=patch_sizes, patch_points=patch_points,
                      patch_normals=patch_normals, patch_corners=corners, grid=grid)


def _cast_pads(obj: GraspObject, grid: PadGrid, poses: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cast every pad ray of every pose in one call.

    Returns
    -------
    dist : (m, 2, g) float64, metres
        Hit distance from the open pad (inf: no hit within the opening).
    normals : (m, 2, g, 3) float64
        Contact normal (unit, into the object; the pad's closing direction except at
        border points whose facet recedes into the pad: the facet's, facing the finger).
    facets : (m, 2, g, 3) float64
        The hit facet's normal, unit, facing the finger (zero where no hit).
    points : (m, 2, g, 3) float64, metres
        The hits, recomputed in float64 on the hit facet's plane (embree is float32).
    """
    m, g = len(poses), len(grid)
    dist = np.full((m, 2, g), np.inf)
    normals = np.zeros((m, 2, g, 3))
    facets = np.zeros((m, 2, g, 3))
    points = np.zeros((m, 2, g, 3))
    if m == 0:
        return dist, normals, facets, points
    rot, trans = poses[:, :3, :3], poses[:, :3, 3]
    rot_t = np.transpose(rot, (0, 2, 1))
    # (m, 2g, 3) = pad points @ R^T + t; the directions are +-x: R's first column
    flat_o = (np.matmul(grid.points.reshape(1, 2 * g, 3), rot_t)
              + trans[:, None, :]).reshape(-1, 3)
    x_axis = rot[:, :, 0]
    d_grid = np.empty((m, 2, g, 3))
    d_grid[:, 0] = x_axis[:, None, :]
    d_grid[:, 1] = -x_axis[:, None, :]
    flat_d = d_grid.reshape(-1, 3)
    tri, ray, t, out = first_hits(obj.mesh, flat_o, flat_d)
    if len(tri) == 0:
        return dist, normals, facets, points
    o, d = flat_o[ray], flat_d[ray]
    along = np.einsum("ij,ij->i", d, out)
    # A facet edge-on to the ray is never the touching feature; a hit past the other
    # finger's open pad is outside the gripper. A hit a hair behind the pad (float64
    # recompute of a float32 hit) is the pad touching: the open gripper would collide.
    keep = np.isfinite(t) & (along != 0.0) & (t <= grid.span)
    ray, t, out, d, o = ray[keep], np.maximum(t[keep], 0.0), out[keep], d[keep], o[keep]
    facing = np.where((np.einsum("ij,ij->i", d, out) > 0.0)[:, None], out, -out)
    pose_i, rest = np.divmod(ray, 2 * g)
    finger, point = np.divmod(rest, g)
    # Facet normal only at a border pad point whose facet recedes towards the pad's
    # interior (the pad's edge presses on the facet); elsewhere the pad decides.
    local = np.matmul(facing[:, None, :], rot[pose_i])[:, 0]  # R^T n, gripper frame
    recede = np.stack([-local[:, 1], local[:, 1], -local[:, 2], local[:, 2]], axis=1) > 0.0
    use_facet = np.any(grid.border[point] & recede, axis=1)
    nrm = np.where(use_facet[:, None], facing, d)
    dist[pose_i, finger, point] = t
    normals[pose_i, finger, point] = nrm
    facets[pose_i, finger, point] = facing
    points[pose_i, finger, point] = o + t[:, None] * d
    return dist, normals, facets, points
