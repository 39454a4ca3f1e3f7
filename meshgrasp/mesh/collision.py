"""Collision checks between a rigid object and a gripper body, with python-fcl.

The object's surface is one fcl BVH, built once on the first query (not at load: it takes
about a second per 300k faces); its convex parts are fcl convex shapes.
A gripper body is a few fcl pieces (boxes, convex hulls, or a mesh BVH) in its own frame.
``ObjectCollision.in_collision(body, poses)`` answers, for many poses at once, whether the
body touches or penetrates the object, including when the body lies entirely inside the
object or encloses it (which a surface-against-surface test misses).

How "solid" is decided (``ObjectCollision(..., solid=...)``):

``"contains"`` (the default for a watertight mesh) is exact for any shape, convex or not:
a piece that does not cross the object's surface is either entirely inside, entirely
outside, or encloses the object; one reference point of the piece tested against the
object (ray parity, ``trimesh.Trimesh.contains``) and one vertex of each connected body of
the object tested against the piece decide which.

``"parts"`` (the fallback for an open mesh, whose inside is undefined) tests each piece
against the convex parts as solids. Without a decomposition the only part is the convex
hull, which is conservative: a body in a concavity of the object (between a mug's handle
and its wall) counts as a collision. With ``decompose=True`` the parts follow the object.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from meshgrasp._checks import as_float_array
from meshgrasp.tolerances import POSE_ORTHONORMAL_TOL

__all__ = ["BodyPiece", "GripperBody", "body_from_boxes", "body_from_mesh", "ObjectCollision"]

logger = logging.getLogger(__name__)


def _fcl() -> Any:
    import fcl

    return fcl


def _bvh(vertices: np.ndarray, faces: np.ndarray) -> Any:
    fcl = _fcl()
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int32))
    model.endModel()
    return model


def _convex(mesh: Any) -> Any:
    """fcl.Convex of a convex trimesh (its vertices and triangles)."""
    fcl = _fcl()
    faces = np.asarray(mesh.faces, dtype=np.int64)
    flat = np.column_stack([np.full(len(faces), 3), faces]).ravel()
    return fcl.Convex(np.asarray(mesh.vertices, dtype=np.float64), len(faces), flat.tolist())


@dataclasses.dataclass(frozen=True, eq=False)
class BodyPiece:
    """One fcl-ready piece of a gripper body.

    Attributes
    ----------
    kind : {"box", "convex", "mesh"}
        Box and convex pieces are solids for fcl; a mesh piece is a surface (BVH).
    shape : (3,) float64 or trimesh.Trimesh
        Box extents (metres), or the convex hull / surface mesh in the piece frame.
    transform : (4, 4) float64
        Body-from-piece transform.
    lower, upper : (3,) float64, metres
        Axis-aligned bounds of the piece in the piece frame.
    reference : (3,) float64
        A point inside the piece (piece frame), used for the inside-the-object test.
    halfspaces : (f, 4) float64 or None
        ``a . x + b <= 0`` inside, for box and convex pieces (piece frame).

    Notes
    -----
    ``geometry`` (the fcl object) is built on first use and left out of pickles, so
    bodies travel to worker processes.
    """

    kind: str
    shape: Any
    transform: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    reference: np.ndarray
    halfspaces: np.ndarray | None = None

    @functools.cached_property
    def geometry(self) -> Any:
        """The fcl collision geometry (``fcl.Box``, ``fcl.Convex`` or ``fcl.BVHModel``)."""
        if self.kind == "box":
            return _fcl().Box(*np.asarray(self.shape, dtype=float))
        if self.kind == "convex":
            return _convex(self.shape)
        return _bvh(self.shape.vertices, self.shape.faces)

    @property
    def mesh(self) -> Any:
        """The surface of a mesh piece (None for boxes and convex pieces)."""
        return self.shape if self.kind == "mesh" else None

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "geometry"}


@dataclasses.dataclass(frozen=True, eq=False)
class GripperBody:
    """A rigid body made of fcl-ready pieces, in its own frame.

    Build one with :func:`body_from_boxes` or :func:`body_from_mesh`. A body holds no
    poses: :meth:`ObjectCollision.in_collision` places it.

    Attributes
    ----------
    pieces : tuple of BodyPiece
    """

    pieces: tuple[BodyPiece, ...]

    def __len__(self) -> int:
        return len(self.pieces)


def body_from_boxes(extents: Any, transforms: Any) -> GripperBody:
    """A body made of boxes (fast fcl primitives, solids).

    Parameters
    ----------
    extents : (m, 3) float64, metres
        Full side lengths of each box.
    transforms : (m, 4, 4) float64
        Body-from-box transforms (box centred at its frame's origin).

    Returns
    -------
    GripperBody

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.mesh.collision import body_from_boxes
    >>> body = body_from_boxes([[0.02, 0.02, 0.02]], np.eye(4)[None])  # one 2 cm cube
    >>> len(body.pieces)
    1
    """
    ext = as_float_array("extents", extents, ndim=(2,), last=(3,))
    tfs = as_float_array("transforms", transforms, ndim=(3,))
    if tfs.shape[1:] != (4, 4) or len(tfs) != len(ext):
        raise ValueError(f"transforms must have shape ({len(ext)}, 4, 4), got {tfs.shape}")
    if len(ext) == 0:
        raise ValueError("extents must describe at least one box, got 0")
    if np.any(ext <= 0):
        raise ValueError("extents must be > 0 (full side lengths in metres)")
    pieces = []
    for e, tf in zip(ext, tfs, strict=True):
        half = e / 2.0
        planes = np.zeros((6, 4))
        planes[:3, :3] = np.eye(3)
        planes[3:, :3] = -np.eye(3)
        planes[:, 3] = -np.concatenate([half, half])
        pieces.append(BodyPiece(kind="box", shape=e.copy(), transform=tf.copy(),
                                lower=-half, upper=half.copy(), reference=np.zeros(3),
                                halfspaces=planes))
    return GripperBody(tuple(pieces))


def body_from_mesh(mesh: Any, *, convex: bool | None = None) -> GripperBody:
    """A body from a mesh in the body frame, one piece per connected component.

    A component that is convex (or every component when ``convex=True``) becomes an fcl
    convex solid of its hull; a non-convex or flat one (``convex=False`` forces this)
    keeps its surface as a BVH, and its enclosure of the object is tested with ray parity
    (when that surface is closed).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Gripper geometry in metres, body frame.
    convex : bool or None
        None: decide per component (its volume within 1 % of its hull's).

    Returns
    -------
    GripperBody

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp.mesh.collision import body_from_mesh
    >>> len(body_from_mesh(trimesh.creation.icosphere(radius=0.01)).pieces)
    1
    """
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh):
        raise ValueError(f"mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    if len(mesh.faces) == 0:
        raise ValueError("mesh has no faces")
    as_float_array("mesh.vertices", mesh.vertices)
    components = mesh.split(only_watertight=False) if mesh.body_count > 1 else [mesh]
    pieces = []
    for comp in components:
        try:
            hull = comp.convex_hull
        except Exception:  # qhull fails on a flat component: keep its surface
            hull = None
        if hull is None or not hull.volume > 0:
            is_convex = False
        elif convex is None:
            is_convex = bool(comp.is_watertight
                             and abs(comp.volume - hull.volume) <= 0.01 * hull.volume)
        else:
            is_convex = convex
        lo, hi = comp.bounds
        if is_convex and hull is not None:
            normals = hull.face_normals
            offsets = -np.einsum("ij,ij->i", normals, hull.triangles[:, 0])
            planes = np.column_stack([normals, offsets])
            pieces.append(BodyPiece(kind="convex", shape=hull, transform=np.eye(4),
                                    lower=lo.copy(), upper=hi.copy(),
                                    reference=hull.vertices.mean(axis=0), halfspaces=planes))
        else:
            pieces.append(BodyPiece(kind="mesh", shape=comp, transform=np.eye(4),
                                    lower=lo.copy(), upper=hi.copy(),
                                    reference=np.asarray(comp.vertices[0], dtype=float)))
    return GripperBody(tuple(pieces))


def _aabbs(poses: np.ndarray, lower: np.ndarray,
           upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World AABBs (n, 3), (n, 3), metres, of a local box [lower, upper] at each pose."""
    centre = (lower + upper) / 2.0
    half = (upper - lower) / 2.0
    c = poses[:, :3, :3] @ centre + poses[:, :3, 3]
    h = np.abs(poses[:, :3, :3]) @ half
    return c - h, c + h


class ObjectCollision:
    """python-fcl geometry of an object: surface BVH and convex parts, built on first use.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The object's surface (metres, object frame).
    parts : sequence of trimesh.Trimesh
        Convex parts (the convex hull when not decomposed); may be empty.
    solid : {"auto", "contains", "parts"}
        How bodies entirely inside the object, or enclosing it, are found (module
        docstring). "auto": "contains" for a watertight mesh, else "parts".

    Notes
    -----
    Not thread-safe: queries move the body's fcl objects. Use one instance per thread.
    The fcl geometry is built by the first :meth:`in_collision`, not here.

    Examples
    --------
    A 2 cm cube inside a 10 cm box collides (a body within the solid counts); 50 cm away it
    does not:

    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp.mesh.collision import ObjectCollision, body_from_boxes
    >>> box = ObjectCollision(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
    >>> cube = body_from_boxes([[0.02, 0.02, 0.02]], np.eye(4)[None])
    >>> away = np.eye(4)
    >>> away[0, 3] = 0.5
    >>> box.in_collision(cube, np.stack([np.eye(4), away]))
    array([ True, False])
    """

    def __init__(self, mesh: Any, parts: Sequence[Any] = (), *, solid: str = "auto"):
        fcl = _fcl()
        if solid not in ("auto", "contains", "parts"):
            raise ValueError(f"solid must be 'auto', 'contains' or 'parts', got {solid!r}")
        if solid == "auto":
            solid = "contains" if mesh.is_watertight else "parts"
        if solid == "contains" and not mesh.is_watertight:
            raise ValueError("solid='contains' needs a watertight mesh")
        self.mesh = mesh
        self.solid = solid
        self.parts = tuple(parts)
        self._lower, self._upper = (np.asarray(b, dtype=float) for b in mesh.bounds)
        self._part_bounds = (np.array([p.bounds for p in self.parts]) if self.parts
                             else np.zeros((0, 2, 3)))
        self._request = fcl.CollisionRequest()

    @functools.cached_property
    def _surface(self) -> Any:
        """fcl BVH of the surface, built on the first query (about 1 s per 300k faces)."""
        fcl = _fcl()
        return fcl.CollisionObject(_bvh(self.mesh.vertices, self.mesh.faces), fcl.Transform())

    @functools.cached_property
    def _body_vertices(self) -> np.ndarray:
        """One vertex per connected body of the object, found on first use: a piece that
        does not cross the surface encloses that body exactly when it contains this vertex."""
        return _one_vertex_per_body(self.mesh)

    @functools.cached_property
    def _parts(self) -> list[Any]:
        """fcl convex objects of the parts, built on first use (only "parts" needs them)."""
        fcl = _fcl()
        return [fcl.CollisionObject(_convex(p), fcl.Transform()) for p in self.parts]

    def __getstate__(self) -> dict[str, Any]:
        # fcl objects do not pickle: rebuild them from the meshes on the other side.
        return {"mesh": self.mesh, "parts": self.parts, "solid": self.solid}

    def __setstate__(self, state: dict[str, Any]) -> None:
        ObjectCollision.__init__(self, state["mesh"], state["parts"], solid=state["solid"])

    def __repr__(self) -> str:
        return (f"ObjectCollision({len(self.mesh.faces)} faces, {len(self.parts)} parts, "
                f"solid={self.solid!r})")

    def in_collision(self, body: GripperBody, poses: Any) -> np.ndarray:
        """Whether ``body`` at each pose touches, penetrates, encloses or sits inside the object.

        Parameters
        ----------
        body : GripperBody
            The body to place, described in its own frame.
        poses : (n, 4, 4) float64 or (4, 4)
            Object-from-body transforms (metres).

        Returns
        -------
        (n,) bool
            ``(1,)`` for a single ``(4, 4)`` pose.

        Notes
        -----
        Per pose, the object is moved into the body's frame (one fcl transform, however
        many pieces the body has) and each piece whose world AABB meets the object's is
        tested against the surface BVH, the largest piece first; a vectorised AABB test
        skips the rest.
        """
        body, poses = self._checked(body, poses)
        return self._hits(body, poses, None)

    def collision_prefix(self, body: GripperBody, poses: Any, free: int) -> np.ndarray:
        """:meth:`in_collision` of the shortest prefix of ``poses`` that holds ``free``
        collision-free poses (all of ``poses`` when they hold fewer).

        The poses are checked in order and the check stops at the ``free``-th free pose:
        each checked pose gets exactly the answer :meth:`in_collision` gives it, so
        ``collision_prefix(body, poses, k)`` equals ``in_collision(body, poses)[:len(...)]``
        (tested), at the cost of the prefix only.

        Parameters
        ----------
        body, poses
            As for :meth:`in_collision`.
        free : int
            Collision-free poses wanted, >= 0 (0 checks nothing).

        Returns
        -------
        (k,) bool
            True where the pose collides; ``k <= n`` is the number of poses checked.

        Examples
        --------
        >>> import numpy as np
        >>> import trimesh
        >>> from meshgrasp.mesh.collision import ObjectCollision, body_from_boxes
        >>> box = ObjectCollision(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
        >>> cube = body_from_boxes([[0.02, 0.02, 0.02]], np.eye(4)[None])
        >>> poses = np.tile(np.eye(4), (4, 1, 1))
        >>> poses[1:, 0, 3] = 0.5  # the last three are 50 cm away: free
        >>> box.collision_prefix(cube, poses, 2)
        array([ True, False, False])
        """
        if isinstance(free, bool) or not isinstance(free, (int, np.integer)) or free < 0:
            raise ValueError(f"free must be an int >= 0, got {free!r}")
        body, poses = self._checked(body, poses)
        return self._hits(body, poses, int(free))

    def _checked(self, body: Any, poses: Any) -> tuple[GripperBody, np.ndarray]:
        if not isinstance(body, GripperBody):
            raise ValueError(f"body must be a GripperBody, got {type(body).__name__}")
        poses = as_float_array("poses", poses, ndim=(2, 3))
        if poses.ndim == 2:
            poses = poses[None]
        if poses.shape[1:] != (4, 4):
            raise ValueError(f"poses must have shape (n, 4, 4), got {poses.shape}")
        rot = poses[:, :3, :3]
        err = np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max(initial=0.0)
        if err > POSE_ORTHONORMAL_TOL or np.any(np.linalg.det(rot) < 0):
            raise ValueError("poses must be rigid transforms (orthonormal rotation, det +1); "
                             f"largest deviation of R^T R from I is {err:.3g}")
        return body, poses

    def _hits(self, body: GripperBody, poses: np.ndarray, need: int | None) -> np.ndarray:
        """Collisions of the checked poses: all of them (``need`` None), or the shortest
        prefix holding ``need`` free poses.

        Poses are run through fcl in order; with ``need``, each time the poses fcl left
        free since the last solid test are enough, the solid test (``"contains"``) decides
        them, and the check stops once ``need`` poses are free.
        """
        n = len(poses)
        hit = np.zeros(n, dtype=bool)
        if n == 0 or need == 0:
            return hit[:0] if need == 0 else hit
        fcl = _fcl()
        m = len(body.pieces)
        piece_poses = [poses @ piece.transform for piece in body.pieces]
        near = np.zeros((n, m), dtype=bool)
        bounds = []
        for j, (piece, world) in enumerate(zip(body.pieces, piece_poses, strict=True)):
            lo, hi = _aabbs(world, piece.lower, piece.upper)
            bounds.append((lo, hi))
            near[:, j] = np.all(lo <= self._upper, axis=1) & np.all(hi >= self._lower, axis=1)
        use_parts = self.solid == "parts" and len(self._parts) > 0
        if use_parts:
            pb = self._part_bounds
            # (n, m, p): piece j at pose i overlaps part k's AABB
            part_near = np.stack(
                [np.all(lo[:, None] <= pb[None, :, 1], axis=2)
                 & np.all(hi[:, None] >= pb[None, :, 0], axis=2) for lo, hi in bounds], axis=1)
        # The object in the body frame: inverse poses, computed for all poses at once.
        rot_inv = np.ascontiguousarray(np.transpose(poses[:, :3, :3], (0, 2, 1)))
        trans_inv = -np.einsum("nij,nj->ni", rot_inv, poses[:, :3, 3])
        pieces = [fcl.CollisionObject(p.geometry, fcl.Transform(p.transform[:3, :3],
                                                                 p.transform[:3, 3]))
                  for p in body.pieces]
        surface = self._surface
        collide = fcl.collide
        request = self._request
        result = fcl.CollisionResult()  # one for every call: only the returned count is read
        # The largest piece first (most often the one that collides): any order gives
        # the same answer, the first collision found ends the pose.
        order = sorted(range(m), key=lambda j: -float(np.prod(body.pieces[j].upper
                                                                - body.pieces[j].lower)))
        solid = self.solid == "contains"
        # Python lists: cheaper to index in this per-pose loop than numpy scalars.
        near_rows: list[list[bool]] = near.tolist()
        near_any: list[bool] = np.any(near, axis=1).tolist()
        want = n if need is None else need  # free poses still wanted
        pending = 0  # poses fcl left free since the last solid test
        decided = 0  # poses before this one have their final answer
        for i in range(n):
            if near_any[i]:
                surface.setRotation(rot_inv[i])
                surface.setTranslation(trans_inv[i])
                row = near_rows[i]
                for j in order:
                    if row[j] and collide(pieces[j], surface, request, result) > 0:
                        hit[i] = True
                        break
                if not hit[i] and use_parts:
                    for k in np.flatnonzero(part_near[i].any(axis=0)):
                        part = self._parts[k]
                        part.setRotation(rot_inv[i])
                        part.setTranslation(trans_inv[i])
                        if any(part_near[i, j, k] and collide(pieces[j], part, request,
                                                              result) > 0
                               for j in range(m)):
                            hit[i] = True
                            break
                result.contacts.clear()
            if hit[i]:
                continue
            pending += 1
            if need is not None and pending >= want:
                if solid:
                    self._solid_contains(body, piece_poses, hit, decided, i + 1)
                    free = int(np.count_nonzero(~hit[decided:i + 1]))
                else:
                    free = pending
                want -= free
                pending = 0
                decided = i + 1
                if want <= 0:
                    return hit[:decided]
        if solid and decided < n:
            self._solid_contains(body, piece_poses, hit, decided, n)
        return hit

    def _solid_contains(self, body: GripperBody, piece_poses: list[np.ndarray],
                        hit: np.ndarray, start: int, stop: int) -> None:
        """Mark poses ``start:stop`` whose pieces (not crossing the surface) are inside
        the object or enclose one of its bodies.

        Every piece's reference point goes to one parity test; the poses none of them
        puts inside get the enclosure test of every piece.
        """
        todo = start + np.flatnonzero(~hit[start:stop])
        if len(todo) == 0:
            return
        worlds = [world[todo] for world in piece_poses]
        refs = [w[:, :3, :3] @ piece.reference + w[:, :3, 3]
                for piece, w in zip(body.pieces, worlds, strict=True)]
        inside = self.mesh.contains(np.concatenate(refs)).reshape(len(refs), -1).any(axis=0)
        hit[todo[inside]] = True
        keep = np.flatnonzero(~inside)
        if len(keep) == 0:
            return
        todo = todo[keep]
        enclosed = np.zeros(len(todo), dtype=bool)
        for piece, world in zip(body.pieces, worlds, strict=True):
            w = world[keep]
            # object vertices in the piece frame: R^T (v - t)
            local = np.einsum("nji,nkj->nki", w[:, :3, :3],
                              self._body_vertices[None] - w[:, None, :3, 3])
            if piece.halfspaces is not None:
                a, b = piece.halfspaces[:, :3], piece.halfspaces[:, 3]
                enclosed |= np.all(local @ a.T + b <= 0, axis=2).any(axis=1)
            elif piece.mesh is not None and piece.mesh.is_watertight:
                flat = piece.mesh.contains(local.reshape(-1, 3))
                enclosed |= flat.reshape(len(todo), -1).any(axis=1)
        hit[todo[enclosed]] = True


def _one_vertex_per_body(mesh: Any) -> np.ndarray:
    """(b, 3): one vertex of each connected body of ``mesh`` (faces joined by shared
    edges): the first vertex of the face that trimesh's face components list first."""
    import trimesh

    if len(mesh.faces) == 0:
        return np.zeros((0, 3))
    labels = _closed_face_labels(mesh)
    if labels is None:  # some edge not shared by exactly two faces: trimesh's adjacency
        groups = trimesh.graph.connected_components(mesh.face_adjacency, nodes=np.arange(
            len(mesh.faces)), min_len=1)
        firsts = [mesh.faces[g[0], 0] for g in groups]
        return np.asarray(mesh.vertices[firsts], dtype=float)
    # trimesh.grouping.group's order (an argsort of the labels): the same face per body
    order = labels.argsort()
    ranked = labels[order]
    starts = np.append(0, np.flatnonzero(ranked[1:] != ranked[:-1]) + 1)
    return np.asarray(mesh.vertices[mesh.faces[order[starts], 0]], dtype=float)


def _closed_face_labels(mesh: Any) -> np.ndarray | None:
    """Connected-component labels ``(f,)`` of the faces of a mesh whose every edge is
    shared by exactly two faces (a closed mesh), the labels
    ``trimesh.graph.connected_component_labels`` gives on ``mesh.face_adjacency``
    (tested): the adjacency is read from one sort of the edges. None for any other mesh.
    """
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import connected_components

    # trimesh's edges: face i's (v0, v1), (v1, v2), (v2, v0) at rows 3i, 3i + 1, 3i + 2
    faces = np.asarray(mesh.faces, dtype=np.int64)
    turned = faces[:, [1, 2, 0]]
    key = (np.minimum(faces, turned) * max(1, len(mesh.vertices))
           + np.maximum(faces, turned)).ravel()
    order = np.argsort(key, kind="stable")
    ranked = key[order]
    if (len(ranked) % 2 or np.any(ranked[0::2] != ranked[1::2])
            or np.any(ranked[2::2] == ranked[1:-1:2])):
        return None
    pairs = (order // 3).reshape(-1, 2)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    count = len(mesh.faces)
    # float data: the dtype csgraph works in (a bool matrix is converted first)
    graph = csr_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    return connected_components(graph, directed=False)[1]
