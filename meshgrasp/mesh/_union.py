"""Steps 2-6 of :mod:`meshgrasp.mesh.repair`: find the pieces of a mesh that is not one closed
body, make each a solid, unite them with manifold3d, close the slits between them, and
fall back to removing internal faces (the steps are described in :mod:`meshgrasp.mesh.repair`).
Private: used by the repair pipeline only.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp import tolerances
from meshgrasp.mesh._seams import _merged_pieces

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

logger = logging.getLogger("meshgrasp.mesh.repair")


#: Most pieces a mesh may have for repair_mesh to try uniting them (VHACD gives tens).
_MAX_PIECES = 256


@dataclasses.dataclass(frozen=True, eq=False)
class _Shell:
    """A triangle surface as arrays, with what the union reads of it computed as trimesh
    computes it for a ``trimesh.Trimesh`` of the same arrays (the same values, bit for
    bit), without making one: the union makes two per piece.

    Attributes
    ----------
    vertices : (n, 3) float64
        Positions, metres.
    faces : (f, 3) int64
        Triangles as indices into ``vertices``.
    bounds : (2, 3) float64
        The box of the vertices the faces use, metres (trimesh's ``bounds``).
    """

    vertices: np.ndarray
    faces: np.ndarray
    bounds: np.ndarray

    @classmethod
    def of(cls, vertices: np.ndarray, faces: np.ndarray) -> _Shell:
        """The shell of arrays whose every vertex some face uses (a hull's)."""
        return cls(vertices, faces, np.array([vertices.min(axis=0), vertices.max(axis=0)]))

    @classmethod
    def of_mesh(cls, mesh: trimesh.Trimesh) -> _Shell:
        """The shell of a mesh's vertices and faces, with its bounds."""
        return cls(np.asarray(mesh.vertices, dtype=np.float64),
                   np.asarray(mesh.faces, dtype=np.int64), np.asarray(mesh.bounds))

    @functools.cached_property
    def triangles(self) -> np.ndarray:
        """(f, 3, 3) float64 corner positions, metres (trimesh's ``triangles``)."""
        return self.vertices[self.faces]

    @functools.cached_property
    def _cross(self) -> np.ndarray:
        from trimesh.triangles import cross

        return np.asarray(cross(self.triangles))

    @functools.cached_property
    def face_normals(self) -> np.ndarray:
        """(f, 3) float64 unit normals, zero where a face has none (trimesh's
        ``face_normals``)."""
        from trimesh.triangles import normals

        unit, valid = normals(triangles=self.triangles, crosses=self._cross)
        if valid.all():
            return np.asarray(unit)
        padded = np.zeros((len(self.faces), 3), dtype=np.float64)
        padded[valid] = unit
        return padded

    @property
    def area(self) -> float:
        """Surface area, m^2 (trimesh's ``area``)."""
        from trimesh.triangles import area

        return float(area(crosses=self._cross).sum())

    def to_trimesh(self) -> trimesh.Trimesh:
        """A ``trimesh.Trimesh`` of the arrays (not processed)."""
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False)


@dataclasses.dataclass(frozen=True)
class _Solid:
    """A closed piece ready for the union: its surface, its halfspaces when convex, and
    the piece itself when not (for its inside test)."""

    mesh: _Shell
    planes: np.ndarray | None  # (m, 4) outward unit normals and offsets; None: not convex
    closed_by_hull: bool  # an open piece whose hull stands in for it
    body: trimesh.Trimesh | None = None  # the piece, when not convex


#: The coordinates after each (cyclically) and the ones after those: a cross product's
#: index pattern.
_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])


def _hull(points: np.ndarray) -> tuple[_Shell, np.ndarray] | None:
    """Convex hull of points as an outward closed surface (over the points it uses, in
    increasing order) and its (m, 4) facet planes ``n . x + d <= 0``; None when the points
    span no volume."""
    from meshgrasp.statics.hull import qhull

    hull = qhull(points, every=True)  # checked; None on flat or too few points (never raises)
    if hull is None or not hull.volume > 0:
        return None
    planes = np.asarray(hull.equations, dtype=np.float64)
    simplices = np.asarray(hull.simplices, dtype=np.int64)
    tri = points[simplices]
    a, b = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    # a x b written out, component i = a[i+1] b[i+2] - a[i+2] b[i+1] (np.cross's own
    # arithmetic, without its per-call axis handling)
    cross = a[:, _NEXT] * b[:, _AFTER] - a[:, _AFTER] * b[:, _NEXT]
    flip = np.einsum("ij,ij->i", cross, planes[:, :3]) < 0  # qhull's order is arbitrary
    simplices = np.where(flip[:, None], simplices[:, ::-1], simplices)
    # the used points in increasing order and the faces renumbered over them (np.unique's
    # result, without its sort)
    used_mask = np.zeros(len(points), dtype=bool)
    used_mask[simplices] = True
    used = np.flatnonzero(used_mask)
    number = np.cumsum(used_mask) - 1
    return _Shell.of(points[used], number[simplices]), planes


def _solid_piece(piece: _Shell, closed: bool | None = None) -> _Solid | None:
    """The solid a piece bounds, or None when it bounds none.

    A convex piece (every vertex and face centroid within ``tolerances.CONVEX_PIECE_TOL`` of its
    hull's boundary) is replaced by its hull, closed or not, if its area covers
    ``tolerances.OPEN_PIECE_MIN_COVERAGE`` of the hull's; a closed non-convex piece is kept exact;
    an open non-convex piece bounds nothing. ``closed``: the piece's :func:`_watertight`,
    when known (:func:`_closed_each`).
    """
    vertices = np.asarray(piece.vertices, dtype=np.float64)
    faces = np.asarray(piece.faces, dtype=np.int64)
    if closed is None:
        closed = _watertight(faces, len(vertices))  # trimesh's is_watertight, no caches
    found = _hull(vertices)
    if found is not None:
        hull, planes = found
        points = np.vstack([vertices, vertices[faces].mean(axis=1)])  # and face centroids
        # how deep inside the hull each point lies (0 on its boundary)
        depth = -(points @ planes[:, :3].T + planes[:, 3]).max(axis=1)
        size = float(np.ptp(hull.vertices, axis=0).max())
        if depth.max() <= tolerances.CONVEX_PIECE_TOL * size:
            if closed or piece.area >= tolerances.OPEN_PIECE_MIN_COVERAGE * hull.area:
                return _Solid(hull, planes, not closed)
    if closed:
        body = piece.to_trimesh()
        # trimesh's mass properties divide by the volume, which is 0 for a flat piece
        with np.errstate(invalid="ignore", divide="ignore"):
            volume = float(body.volume)
        if volume != 0.0:
            if volume < 0:
                body.invert()
            return _Solid(_Shell.of_mesh(body), None, False, body)
    return None


def _grown(solid: _Solid, step: float) -> _Solid:
    """A convex solid grown by at least ``step`` (metres) in every direction and at most
    ``1.26 * step``: the hull of its vertices plus a small icosahedron (a Minkowski sum,
    so sharp corners do not shoot out as they would if the facets were moved). A
    non-convex solid is returned unchanged."""
    if solid.planes is None:
        return solid
    directions, inradius = _icosahedron()
    points = (solid.mesh.vertices[:, None, :]
              + (step / inradius) * directions[None]).reshape(-1, 3)
    found = _hull(points)
    if found is None:
        return solid
    return _Solid(found[0], found[1], solid.closed_by_hull)


@functools.lru_cache(maxsize=1)
def _icosahedron() -> tuple[np.ndarray, float]:
    """The unit icosahedron's (12, 3) vertex directions (read-only) and its inradius over
    its circumradius (0.795: its support in any direction), made once per process."""
    import trimesh

    ico = trimesh.creation.icosahedron()
    directions = ico.vertices / np.linalg.norm(ico.vertices, axis=1, keepdims=True)
    inradius = float(np.abs(np.einsum("ij,ij->i", ico.face_normals,
                                      directions[ico.faces[:, 0]])).min())
    directions = np.array(directions, dtype=np.float64)
    directions.flags.writeable = False
    return directions, inradius


def _unite_bodies(mesh: trimesh.Trimesh, vertices: np.ndarray, faces: np.ndarray,
                  repairs: list[str]) -> trimesh.Trimesh:
    """Boolean union of the mesh's pieces when some of them overlap or touch.

    The pieces are looked for two ways: the connected components of the source's own
    vertex indices (concatenated VHACD hulls keep their own vertices, even where they
    touch), then the edge-connected bodies of the merged mesh. The first way that gives
    several pieces that each bound a solid (:func:`_solid_piece`) is used, and the solids
    are united with manifold3d. When no way gives only solids, or the union fails, the parts
    of faces inside other pieces are cut away instead (``"removed_internal_faces"``, a warning):
    the mesh is then open, never left with internal faces.
    """
    labels = _index_components(faces, len(vertices))

    def candidates() -> Iterator[list[_Shell]]:
        # Many index components are UV islands of one open surface, not pieces: skip those.
        if 0 < labels.max() < _MAX_PIECES:
            yield [_Shell.of(v, f) for v, f in _merged_pieces(vertices, faces, labels)]
        yield [_Shell.of_mesh(p) for p in mesh.split(only_watertight=False)]

    # Pieces closer than this are united: VHACD pieces meant to touch lie a little apart.
    step = _probe_step(mesh)
    solids: list[_Solid | None] = []
    pieces: list[_Shell] = []
    for found in candidates():
        if len(found) < 2:
            continue
        pieces = found
        solids = [_solid_piece(p, c) for p, c in zip(found, _closed_each(found), strict=True)]
        if all(s is not None for s in solids):
            break
    else:
        if len(pieces) < 2:
            return mesh  # one open or non-manifold body: kept, with a warning by the caller
        # Pieces that bound no solid (open patches) cannot be united; what lies inside
        # the pieces that do is cut away.
        if all(s is None for s in solids):
            return mesh
        missing = sum(s is None for s in solids)
        return _remove_internal_faces(pieces, solids, step, repairs,
                                      f"{missing} of its {len(solids)} pieces bound no solid")
    solid_list = [s for s in solids if s is not None]
    if not _any_overlap([s.mesh for s in solid_list], step):
        return mesh
    try:
        # Slits narrower than ``step`` between pieces have internal walls: grow the convex
        # pieces by half of it (micrometres on a hand-sized object) before the union.
        near = _near_faces(solid_list, step)
        united = None
        if near != "slits":
            united = _manifold_union([s.mesh for s in solid_list])
            if near == "contact" and _internal_faces(united, solid_list).any():
                united = None  # faces within a hair of each other that manifold kept apart
        if united is None:
            united = _manifold_union([_grown(s, 0.5 * step).mesh for s in solid_list])
            repairs.append("closed_gaps")
    except Exception as exc:  # manifold3d missing or failing
        return _remove_internal_faces(pieces, solids, step, repairs, f"the union failed: {exc}")
    if any(s.closed_by_hull for s in solid_list):
        repairs.append("closed_open_pieces")
    repairs.append("united_pieces")
    if logger.isEnabledFor(logging.INFO):  # the count is a graph search: only when read
        logger.info("united %d overlapping pieces into %d bodies", len(solid_list),
                    united.body_count)
    return united


def _any_overlap(pieces: list[_Shell], slack: float) -> bool:
    """Whether any two pieces' bounding boxes overlap or lie within ``slack`` (metres)."""
    return _boxes_overlap(np.array([p.bounds for p in pieces]), slack)


def _boxes_overlap(bounds: np.ndarray, slack: float) -> bool:
    """Whether any two of the (k, 2, 3) boxes overlap or lie within ``slack`` (metres)."""
    lo, hi = bounds[:, 0] - slack, bounds[:, 1] + slack
    for start in range(0, len(lo), 256):  # rows in blocks: thousands of bodies stay small
        rows = slice(start, start + 256)
        overlap = np.all((lo[rows, None] <= hi[None]) & (hi[rows, None] >= lo[None]), axis=2)
        overlap[np.arange(overlap.shape[0]), np.arange(start, start + overlap.shape[0])] = False
        if overlap.any():
            return True
    return False


def _inside_solids(points: np.ndarray, solids: list[_Solid],
                   margin: float = 0.0) -> np.ndarray:
    """(n,) bool: points strictly inside at least one solid (convex solids grown by
    ``margin`` metres)."""
    inside = np.zeros(len(points), dtype=bool)
    for s in solids:
        lo, hi = s.mesh.bounds
        todo = np.flatnonzero(~inside & np.all((points > lo - margin)
                                               & (points < hi + margin), axis=1))
        if len(todo) == 0:
            continue
        if s.planes is not None:
            hit = (points[todo] @ s.planes[:, :3].T + s.planes[:, 3]).max(axis=1) < margin
        else:
            assert s.body is not None  # a solid that is not convex keeps its piece
            hit = np.asarray(s.body.contains(points[todo]), dtype=bool)
        inside[todo[hit]] = True
    return inside


def _probe_step(mesh: trimesh.Trimesh) -> float:
    """``tolerances.INTERNAL_FACE_PROBE`` times the mesh's largest extent, metres."""
    return tolerances.INTERNAL_FACE_PROBE * float(np.ptp(mesh.vertices, axis=0).max())


def _probe_points(mesh: trimesh.Trimesh | _Shell) -> tuple[np.ndarray, np.ndarray]:
    """(4 f, 3) probe points, metres, and their faces' unit normals: per face, its centroid
    and the midpoints between the centroid and each corner (so a face only partly facing
    or inside a solid is found too)."""
    tri = np.asarray(mesh.triangles, dtype=np.float64)
    centre = tri.mean(axis=1, keepdims=True)
    points = np.concatenate([centre, 0.5 * (centre + tri)], axis=1).reshape(-1, 3)
    normals = np.repeat(np.asarray(mesh.face_normals, dtype=np.float64), 4, axis=0)
    return points, normals


def _near_faces(solids: list[_Solid], step: float) -> str:
    """How the pieces' faces meet: ``"slits"`` when a face lies more than a hair
    (``tolerances.SLIT_PROBE_MARGIN * step``) outside the other pieces but within ``step``
    of one, facing it (the wall of a slit, internal once the pieces are united);
    ``"contact"`` when faces only touch or cross other pieces; ``"apart"`` otherwise.

    Probed at four points of each face (its centroid and the midpoints between the centroid
    and each corner), ``step`` (metres) along the outward normal.
    """
    result = "apart"
    for i, solid in enumerate(solids):
        lo, hi = solid.mesh.bounds
        others = [o for j, o in enumerate(solids) if j != i
                  and np.all(o.mesh.bounds[0] - step <= hi)
                  and np.all(o.mesh.bounds[1] + step >= lo)]
        if not others:
            continue
        points, normals = _probe_points(solid.mesh)
        facing = _inside_solids(points + step * normals, others)
        if not facing.any():
            continue
        result = "contact"
        margin = tolerances.SLIT_PROBE_MARGIN * step
        if not _inside_solids(points[facing], others, margin=margin).all():
            return "slits"
    return result


def _internal_faces(mesh: trimesh.Trimesh, solids: list[_Solid]) -> np.ndarray:
    """(f,) bool: faces of ``mesh`` with solid on both sides somewhere (internal walls).

    Probed ``tolerances.INTERNAL_FACE_PROBE`` (relative to the mesh's largest extent) on either side
    of four points of each face (its centroid and the midpoints between the centroid and
    each corner) along the face normal, so the winding does not matter and a face only
    partly inside is found too.
    """
    step = _probe_step(mesh)
    points, n = _probe_points(mesh)
    both = _inside_solids(points + step * n, solids)
    both[both] = _inside_solids(points[both] - step * n[both], solids)
    return np.asarray(both.reshape(-1, 4).any(axis=1), dtype=bool)


def _remove_internal_faces(pieces: list[_Shell], solids: list[_Solid | None],
                           step: float, repairs: list[str], reason: str) -> trimesh.Trimesh:
    """The pieces' surfaces without what lies inside another piece's solid, with a warning.

    Each piece's triangles are cut exactly by every other convex solid's facet planes
    (moved out by ``step / 2``, so faces where pieces touch go too) and the parts inside are
    dropped; against a non-convex solid, triangles whose centroid lies inside are dropped.
    The result is open where pieces meet.
    """
    import trimesh

    half = 0.5 * step
    out = []
    for i, piece in enumerate(pieces):
        vertices = np.asarray(piece.vertices, dtype=np.float64)
        faces = np.asarray(piece.faces, dtype=np.int64)
        lo, hi = piece.bounds
        for j, solid in enumerate(solids):
            if j == i or solid is None or len(faces) == 0:
                continue
            s_lo, s_hi = solid.mesh.bounds
            if np.any(s_lo - half > hi) or np.any(s_hi + half < lo):
                continue
            if solid.planes is not None:
                vertices, faces = _cut_away_convex(vertices, faces, solid.planes, half)
            else:
                assert solid.body is not None  # a solid that is not convex keeps its piece
                keep = ~np.asarray(solid.body.contains(vertices[faces].mean(axis=1)), bool)
                faces = faces[keep]
        if len(faces):
            out.append((vertices, faces))
    if not out:  # cannot happen for bounded pieces; keep a surface regardless
        out = [(p.vertices, p.faces) for p in pieces]
    offsets = np.cumsum([0] + [len(v) for v, _ in out[:-1]])
    mesh = trimesh.Trimesh(np.vstack([v for v, _ in out]),
                           np.vstack([f + o for (_, f), o in zip(out, offsets, strict=True)]),
                           process=False)
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    logger.warning("could not unite the mesh's pieces (%s); cut away the parts of faces "
                   "inside other pieces instead (the mesh is open where pieces meet)", reason)
    repairs.append("removed_internal_faces")
    return mesh


def _cut_away_convex(vertices: np.ndarray, faces: np.ndarray, planes: np.ndarray,
                     margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Triangles minus the convex solid ``n . x + d <= margin`` (every facet), split exactly.

    Peels the triangles plane by plane: what lies outside a plane is kept, what lies
    inside goes on to the next plane; what is inside all of them is inside the solid.
    """
    from trimesh.intersections import slice_faces_plane

    kept_v, kept_f, offset = [], [], 0
    planes = np.unique(np.round(planes, 12), axis=0)
    for normal, d in zip(planes[:, :3], planes[:, 3], strict=True):
        if len(faces) == 0:
            break
        origin = -(d - margin) * normal  # a point on the moved plane
        side = (vertices[faces] - origin) @ normal
        if np.all(side <= 0):
            continue  # every triangle inside this plane: nothing to keep here
        if np.all(side >= 0):
            kept_v.append(vertices)
            kept_f.append(faces + offset)
            offset += len(vertices)
            faces = faces[:0]
            break
        v_out, f_out = slice_faces_plane(vertices, faces, normal, origin)[:2]
        if len(f_out):
            kept_v.append(v_out)
            kept_f.append(np.asarray(f_out, dtype=np.int64) + offset)
            offset += len(v_out)
        vertices, faces = slice_faces_plane(vertices, faces, -normal, origin)[:2]
        vertices = np.asarray(vertices, dtype=np.float64)
        faces = np.asarray(faces, dtype=np.int64)
    if not kept_f:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.vstack(kept_v), np.vstack(kept_f)


def _index_components(faces: np.ndarray, count: int) -> np.ndarray:
    """(f,) int: the face's connected component over shared vertex indices (robust to
    duplicate and degenerate faces, which break edge adjacency)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = faces[:, [0, 1, 2]].ravel()
    cols = faces[:, [1, 2, 0]].ravel()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(count, count))
    _, vertex_labels = connected_components(graph, directed=False)
    # renumber the components that have faces as 0..k-1
    _, labels = np.unique(vertex_labels[faces[:, 0]], return_inverse=True)
    return labels.ravel()


def _manifold_union(pieces: list[_Shell]) -> trimesh.Trimesh:
    """Union of closed, outward meshes with manifold3d in double precision (trimesh's
    engine rounds to float32). Raises RuntimeError when manifold rejects a piece or the
    result is not a closed mesh whose volume lies between the largest piece's and the sum.

    The result keeps manifold's own vertex indexing: where united bodies touch only along
    an edge or at a vertex, manifold keeps separate vertices so the surface stays
    2-manifold; merging them by position would make those edges non-manifold.
    """
    import manifold3d
    import trimesh

    solids = []
    for p in pieces:
        solid = manifold3d.Manifold(manifold3d.Mesh64(
            vert_properties=np.ascontiguousarray(p.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(p.faces, dtype=np.uint64)))
        if solid.status() != manifold3d.Error.NoError:
            raise RuntimeError(f"manifold3d rejected a piece: {solid.status()}")
        solids.append(solid)
    out = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    if out.status() != manifold3d.Error.NoError:
        raise RuntimeError(f"manifold3d union failed: {out.status()}")
    out_mesh = out.to_mesh64()
    vertices = np.array(out_mesh.vert_properties[:, :3], dtype=np.float64)
    faces = np.array(out_mesh.tri_verts, dtype=np.int64)
    labels = _closed_labels(faces, len(vertices))
    if labels is None:
        raise RuntimeError("the union is not a closed mesh")
    volumes = [s.volume() for s in solids]
    slack = tolerances.UNION_VOLUME_SLACK
    if not max(volumes) * (1 - slack) <= out.volume() <= sum(volumes) * (1 + slack):
        raise RuntimeError(f"the union's volume {out.volume():.3g} is outside "
                           f"[{max(volumes):.3g}, {sum(volumes):.3g}]")
    vertices, faces = _without_cavities(vertices, faces, labels)
    if _has_slivers(vertices, faces):
        vertices, faces = _without_slivers(vertices, faces)
    return trimesh.Trimesh(vertices, faces, process=False)


def _watertight(faces: np.ndarray, count: int) -> bool:
    """trimesh's ``is_watertight`` of a mesh with ``faces (f, 3)`` over ``count`` vertices,
    without building its edge caches: some face, and every undirected edge (a face's
    corner pair, collapsed ones included) in exactly two faces."""
    if len(faces) == 0:
        return False
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    key = np.sort(edges.min(axis=1) * count + edges.max(axis=1))
    # every key exactly twice: the sorted keys pair up, and no pair equals the next
    return bool(np.array_equal(key[0::2], key[1::2]) and not np.any(key[1:-1:2] == key[2::2]))


def _closed_each(pieces: list[_Shell]) -> list[bool]:
    """:func:`_watertight` of each piece, from one sort of all their edges (numbered
    apart: no two pieces share a vertex index)."""
    if not pieces:
        return []
    counts = np.array([len(p.vertices) for p in pieces], dtype=np.int64)
    sizes = np.array([len(p.faces) for p in pieces], dtype=np.int64)
    offsets = np.cumsum(counts) - counts
    faces = np.vstack([np.asarray(p.faces, dtype=np.int64).reshape(-1, 3) + o
                       for p, o in zip(pieces, offsets, strict=True)])
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    key = edges.min(axis=1) * int(counts.sum()) + edges.max(axis=1)
    order = np.argsort(key)
    key = key[order]
    owner = np.repeat(np.arange(len(pieces)), 3 * sizes)[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    uses = np.diff(np.r_[starts, len(key)])
    open_ = np.zeros(len(pieces), dtype=bool)
    open_[owner[starts[uses != 2]]] = True  # some edge not in exactly two faces
    return [bool(c) for c in (sizes > 0) & ~open_]


def _closed_labels(faces: np.ndarray, count: int) -> np.ndarray | None:
    """(f,) int: each face's body across shared edges when the surface of ``faces (f, 3)``
    over ``count`` vertices is closed (:func:`_watertight`: every edge in exactly two
    faces), else None. The partition is trimesh's ``connected_component_labels`` over its
    ``face_adjacency`` there."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(faces) == 0:
        return None
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    key = edges.min(axis=1) * count + edges.max(axis=1)
    order = np.argsort(key)
    key = key[order]
    if not (np.array_equal(key[0::2], key[1::2]) and not np.any(key[1:-1:2] == key[2::2])):
        return None
    n = len(faces)
    a, b = order[0::2] // 3, order[1::2] // 3  # the two faces of each edge
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    return np.asarray(connected_components(graph, directed=False)[1])


def _without_cavities(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The closed union ``(vertices (n, 3), faces (f, 3) int64)`` without the walls of
    enclosed cavities (components of negative volume; ``labels (f,)``: each face's,
    :func:`_closed_labels`): no finger reaches them, and winding fixes would turn them
    into solids inside the body. The cavity is filled: the centre of mass is the filled
    solid's. Unused vertices go, the others keep their order."""
    tri = vertices[faces]
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = np.bincount(labels, weights=signed)  # each body's faces summed in their order
    if (volume > 0).all():
        return vertices, faces
    logger.info("filled %d enclosed cavities of the union", int((volume <= 0).sum()))
    return _only_used(vertices, faces[volume[labels] > 0])


def _only_used(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vertices some face uses, in their order, and the faces renumbered over them
    (trimesh's ``remove_unreferenced_vertices``)."""
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if used.all():
        return vertices, faces
    number = np.zeros(len(vertices), dtype=np.int64)
    number[used] = np.arange(int(used.sum()))
    return vertices[used], number[faces]


def _has_slivers(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether some face is a sliver by trimesh's absolute tolerances: a height under
    ``tol.merge`` (trimesh drops it when the mesh is loaded again, opening the surface) or
    an edge cross product under ``tol.zero`` (trimesh gives it no normal: rays pass).
    Computed as trimesh's ``nondegenerate_faces(height=tol.merge)`` and
    ``triangles_cross`` compute them."""
    from trimesh.constants import tol

    tri = vertices[faces]
    edge = tri[:, 1:, :] - tri[:, :2, :]  # trimesh's cross: (b - a) x (c - b)
    crosses = np.cross(edge[:, 0], edge[:, 1])
    if (np.linalg.norm(crosses, axis=1) <= tol.zero).any():
        return True
    # trimesh's extents: the heights over the edges ab and ac, 0 where an edge is
    # tol.merge or shorter; a face is degenerate where one is not above tol.merge
    twice_area = (np.sqrt((crosses**2).sum(axis=1)) / 2.0) * 2
    length_a = ((tri[:, 1] - tri[:, 0]) ** 2).sum(axis=1) ** 0.5
    length_b = ((tri[:, 2] - tri[:, 0]) ** 2).sum(axis=1) ** 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = ((length_a > tol.merge) & (length_b > tol.merge)
              & (twice_area / length_a > tol.merge) & (twice_area / length_b > tol.merge))
    return not bool(ok.all())


def _without_slivers(vertices: np.ndarray, faces: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The union ``(vertices (n, 3), faces (f, 3) int64)`` simplified by manifold3d (still
    a closed manifold, surfaces moved by less than ``tolerances.UNION_SLIVER_TOL`` of the
    extent, and at least trimesh's ``tol.merge``), which collapses the slivers where nearly
    coplanar or grown pieces meet; the least simplification that removes them is kept, the
    union as it was when simplifying opens it.

    The union is read into a fresh manifold: one that remembers the pieces it came from
    keeps the edges between their faces, slivers included.
    """
    import manifold3d
    from trimesh.constants import tol

    solid = manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
        tri_verts=np.ascontiguousarray(faces, dtype=np.uint64)))
    if solid.status() != manifold3d.Error.NoError:
        return vertices, faces
    extent = float(np.ptp(vertices, axis=0).max())
    for factor in (0.01, 0.1, 1.0):
        step = max(tol.merge, factor * tolerances.UNION_SLIVER_TOL * extent)
        out = _precise_to(solid, step / extent).simplify(step).to_mesh64()
        v = np.array(out.vert_properties[:, :3], dtype=np.float64)
        f = np.array(out.tri_verts, dtype=np.int64)
        if not _watertight(f, len(v)):
            break
        vertices, faces = v, f
        if not _has_slivers(v, f):
            break
    return vertices, faces


def _precise_to(solid: Any, relative: float) -> Any:
    """``solid`` with manifold3d's relative precision set to ``relative`` (of its extent).

    manifold3d 4 gives a manifold read from ``Mesh64`` the finest precision and bounds
    ``simplify``'s tolerance below by it only: edges whose collapse moves the surface by
    less than the tolerance but more than the precision are kept, slivers included. Before
    4 (no ``with_precision``) ``simplify`` itself collapsed them.
    """
    with_precision = getattr(solid, "with_precision", None)
    return solid if with_precision is None else with_precision(relative)
