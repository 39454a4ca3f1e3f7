"""Mesh repair: turn a validated triangle soup into one outer surface without internal faces.

Grasp sampling takes contacts on the surface and tests the solid with "inside" queries, so a
mesh must be one closed outward surface: a face inside the solid gives contacts no finger
could touch, and an inconsistent winding turns normals (and friction cones) inward.
:func:`repair_mesh` is the pipeline, run by :func:`meshgrasp.objects.load_object`; each step
that changes the mesh names itself in the returned ``repairs``:

1. **Merge seams** (``"merged_vertices"``, ``"dropped_degenerate_faces"``,
   ``"dropped_duplicate_faces"``). Only the geometry is kept; vertices that files split at
   UV seams or for per-face normals are merged by position, so a closed surface is seen as
   closed, and zero-area faces go (a sliver thinner than trimesh's merge tolerance whose
   corners stayed apart stays when dropping it would open a closed surface). Repeated
   faces (the same three vertices in either winding) give an edge three or four faces
   and would split one body into pieces: one copy is kept, and none when an edge of it
   has two other faces (the wall two closed bodies share, inside their union).
2. **Find the pieces** of a mesh that is not one closed body. Concatenated convex hulls
   (VHACD output, PyBullet's random URDF objects) keep their own vertices even where they
   touch, so the connected components over the source's vertex *indices* are tried first
   (edge adjacency breaks on duplicate and degenerate faces; a mesh with
   ``_MAX_PIECES`` or more components is taken for UV islands of one surface and skipped),
   then the edge-connected bodies of the merged mesh.
3. **Make each piece a solid.** A convex piece (within ``tolerances.CONVEX_PIECE_TOL``)
   is replaced by its convex hull: the same solid, always a valid manifold, which also
   closes a convex piece with missing or degenerate faces (``"closed_open_pieces"``) when
   its area covers ``tolerances.OPEN_PIECE_MIN_COVERAGE`` of the hull's. A closed
   non-convex piece is used as it is; an open non-convex piece bounds no solid. Pieces
   whose bounding boxes are apart by more than the probe width are left exactly as they
   are.
4. **Unite** the solids with manifold3d in double precision (``"united_pieces"``;
   trimesh's boolean engine rounds to float32). Manifold's own vertex indexing is kept:
   where bodies touch only along an edge or at a vertex it keeps separate vertices, and
   merging them by position would make that edge non-manifold (the random URDF objects
   that stayed open). A union that is not closed, or whose volume is not between the
   largest piece's and the sum, counts as failed. A union with slivers by trimesh's
   absolute tolerances (a height under ``tol.merge``, or no normal), as where pieces a
   hair out of line meet, is simplified by manifold3d, moving its surfaces by less than
   ``tolerances.UNION_SLIVER_TOL`` of the extent: slivers let rays through, and trimesh
   drops them when the mesh is loaded again, which opened it. Enclosed cavities of the
   union are filled: no finger reaches their walls.
5. **Close slits** (``"closed_gaps"``). VHACD pieces meant to share a face sit a little
   apart; the union keeps the slit's two walls, internal faces a hair apart. Before the
   union the faces are probed ``tolerances.INTERNAL_FACE_PROBE`` (relative to the largest
   extent) along their normals: where a face looks onto another piece without touching
   it, the convex pieces are grown by half the probe width (a Minkowski sum with a small
   icosahedron, at most 1.26 times that: moving the facets instead shot sharp corners out
   by up to 2e-3 of the extent) and united once. Where faces only touch, the plain union
   is checked for walls manifold kept apart, and grown and united again if it has any.
6. **Fall back to removing internal faces** (``"removed_internal_faces"``, a warning)
   when some pieces bound no solid or the union fails: the parts of faces inside other
   pieces are cut away (exactly, by the facet planes of convex pieces). The mesh is then
   open where pieces meet, but never silently left with internal faces.
7. **Fix the winding** (``"fixed_winding"``): duplicate faces a union or cut left are
   dropped and the winding made consistent and outward (a closed mesh with negative
   volume is inverted).

**Fast path.** Most meshes, and nearly all large scans, are already clean: closed, wound
consistently and outward, one body or several bodies apart. After step 1 such a mesh is
recognised from one sort of its directed edges (each must appear once, opposite its
twin), the connected bodies across those edges and each body's signed volume (above
``tolerances.CLEAN_BODY_MIN_VOLUME`` of its extent cubed, so round-off cannot decide its
sign); several bodies must also have been left alone by step 1 and lie apart by more
than the probe width. Steps 2-7 would change nothing there, so they are skipped; the
volume and centre of mass found on the way are handed to
:func:`meshgrasp.objects.load_object`, which then needs no mass properties of its own.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

logger = logging.getLogger(__name__)

#: Most pieces a mesh may have for repair_mesh to try uniting them (VHACD gives tens).
_MAX_PIECES = 256

#: Faces per block in per-face passes over large meshes (bounds the (block, 3, 3)
#: temporaries to a few MB).
_FACE_BLOCK = 1 << 16


def repair_mesh(vertices: np.ndarray,
                faces: np.ndarray) -> tuple[trimesh.Trimesh, tuple[str, ...]]:
    """Merge seams, drop degenerate faces, unite overlapping pieces, fix the winding.

    Parameters
    ----------
    vertices : (n, 3) float64, metres
        Vertex positions, finite wherever a face uses them (not modified).
    faces : (f, 3) int64
        Triangles as indices into ``vertices``, in range, with positive total area (not
        modified). :func:`meshgrasp.objects.load_object` checks both before calling this.

    Returns
    -------
    mesh : trimesh.Trimesh
        The repaired surface, a new mesh: closed and outward when the input bounds a
        solid, otherwise open (with a warning logged when pieces could not be united).
    repairs : tuple of str
        The steps that changed the mesh, in order (names as in the module docstring);
        empty for a clean mesh.

    Raises
    ------
    ValueError
        When no face is left after merging duplicate vertices, or uniting the pieces left
        faces too small for trimesh (:func:`check_face_sizes`).
    """
    mesh, repairs, _ = _repair_mesh(vertices, faces)
    return mesh, repairs


@dataclasses.dataclass(frozen=True)
class _CleanSolid:
    """What the fast path (:func:`_clean_solid`) found about a clean closed mesh."""

    volume: float  # m^3, > 0
    center_of_mass: np.ndarray  # (3,) float64, metres: the volume centroid
    bodies: int  # connected bodies (across edges)


def _repair_mesh(vertices: np.ndarray, faces: np.ndarray
                 ) -> tuple[trimesh.Trimesh, tuple[str, ...], _CleanSolid | None]:
    """:func:`repair_mesh`, plus the fast path's findings (None when it did not apply)."""
    import trimesh

    repairs: list[str] = []
    mesh = _merged(vertices, faces, repairs)
    clean = _clean_solid(mesh, several_bodies=not repairs)
    if clean is not None:
        return mesh, tuple(repairs), clean
    if not (mesh.is_watertight and mesh.body_count == 1):
        mesh = _unite_bodies(mesh, vertices, faces, repairs)
        # a union or a cut makes new faces, small ones where pieces meet
        check_face_sizes(np.linalg.norm(mesh.triangles_cross, axis=1),
                         float(np.ptp(mesh.vertices, axis=0).max()), "after uniting its pieces")
        unique = mesh.unique_faces()
        if not unique.all():  # a cut can leave repeats again (_merged dropped the rest)
            if "dropped_duplicate_faces" not in repairs:
                repairs.append("dropped_duplicate_faces")
            mesh.update_faces(unique)
    mesh.remove_unreferenced_vertices()
    before = mesh.faces.copy()
    trimesh.repair.fix_normals(mesh, multibody=True)
    if mesh.is_watertight and mesh.volume < 0:
        mesh.invert()
    if mesh.faces.shape != before.shape or not np.array_equal(mesh.faces, before):
        repairs.append("fixed_winding")
    return mesh, tuple(repairs), None


def _clean_solid(mesh: trimesh.Trimesh, several_bodies: bool) -> _CleanSolid | None:
    """The fast path's test: whether steps 2-7 of :func:`repair_mesh` would leave the
    merged ``mesh`` exactly as it is, and if so its volume and centre of mass.

    True when every face has three distinct corners, every directed edge appears once and
    its reverse once (closed, 2-manifold at edges, consistently wound: trimesh's
    ``is_watertight`` and ``is_winding_consistent``), every body connected across edges
    has a volume above ``CLEAN_BODY_MIN_VOLUME`` times its largest extent cubed (outward,
    and not by round-off), and, for several bodies, ``several_bodies`` (step 1 changed
    nothing, so the source's pieces are these bodies) and no two bodies' bounding boxes
    within the probe width of each other (no union to do). A duplicate face cannot pass:
    with its twin it would be a closed body of zero volume. Seeds trimesh's cached
    ``is_watertight`` and ``is_winding_consistent`` of ``mesh`` when true.
    """
    from meshgrasp.tolerances import CLEAN_BODY_MIN_VOLUME

    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(faces) < 4 or np.any((faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2])
                                | (faces[:, 2] == faces[:, 0])):
        return None
    found = _edge_bodies(faces, len(vertices))
    if found is None:
        return None
    count, labels = found
    if count > 1 and not several_bodies:
        return None
    bounds = _body_bounds(vertices, faces, labels, count)
    origin = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))  # keeps round-off small
    volume6 = np.zeros(count)
    moment = np.zeros(3)
    for start in range(0, len(faces), _FACE_BLOCK):
        block = slice(start, start + _FACE_BLOCK)
        tri = vertices[faces[block]] - origin
        # six times each tetrahedron (origin, a, b, c)'s signed volume: a . (b x c)
        det = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))
        volume6 += np.bincount(labels[block], weights=det, minlength=count)
        moment += det @ tri.sum(axis=1)  # its centroid is (a + b + c) / 4
    extent = np.ptp(bounds, axis=1).max(axis=1)
    if not np.all(volume6 / 6.0 > CLEAN_BODY_MIN_VOLUME * extent**3):
        return None
    if count > 1 and _boxes_overlap(bounds, _probe_step(mesh)):
        return None
    total = float(volume6.sum())
    mesh._cache["is_watertight"] = True  # what trimesh would find, found already
    mesh._cache["is_winding_consistent"] = True
    return _CleanSolid(volume=total / 6.0, center_of_mass=origin + moment / (4.0 * total),
                       bodies=int(count))


def _edge_bodies(faces: np.ndarray, count: int) -> tuple[int, np.ndarray] | None:
    """(number of bodies, (f,) body of each face) across shared edges, or None unless each
    directed edge appears exactly once and its reverse exactly once (``count`` vertices):
    every edge in exactly two faces, which run it in opposite directions."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    src = faces.ravel()
    dst = faces[:, [1, 2, 0]].ravel()  # edge k runs src[k] -> dst[k]; face k // 3
    forward = src < dst
    key = np.minimum(src, dst) * count + np.maximum(src, dst)  # the undirected edge
    order = np.argsort(key)
    key = key[order]
    # Closed and 2-manifold at edges: every edge exactly twice, so the sorted keys pair up.
    if len(key) % 2 or not np.array_equal(key[0::2], key[1::2]) \
            or np.any(key[1:-1:2] == key[2::2]):
        return None
    forward = forward[order]
    if np.any(forward[0::2] == forward[1::2]):
        return None  # the two faces of an edge run it the same way: inconsistent winding
    del key, forward
    n = len(faces)
    across = np.empty(3 * n, dtype=np.int64)  # the face across each edge
    across[order[0::2]] = order[1::2] // 3
    across[order[1::2]] = order[0::2] // 3
    graph = csr_matrix((np.ones(3 * n), across, np.arange(0, 3 * n + 1, 3)),
                       shape=(n, n))
    bodies, labels = connected_components(graph, directed=False)
    return int(bodies), labels


def _body_bounds(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray,
                 count: int) -> np.ndarray:
    """(count, 2, 3) bounding box of each body's vertices, metres."""
    if count == 1:
        return np.stack([vertices.min(axis=0), vertices.max(axis=0)])[None]
    body = np.full(len(vertices), -1, dtype=np.int64)  # -1: unused, sorted out first
    body[faces.ravel()] = np.repeat(labels, 3)
    order = np.argsort(body, kind="stable")
    starts = np.searchsorted(body[order], np.arange(count))
    points = vertices[order]
    return np.stack([np.minimum.reduceat(points, starts), np.maximum.reduceat(points, starts)],
                    axis=1)


def check_face_sizes(cross: np.ndarray, size: float, when: str) -> None:
    """Raise ValueError when faces that trimesh gives no normal carry more than
    ``tolerances.NORMALLESS_AREA_MAX`` of the area: rays and inside tests pass through them.

    trimesh's threshold is absolute (an edge cross product under its ``tol.zero``, 1e-13:
    triangles under 5e-14 m^2), so finely tessellated micrometre meshes hit it.

    Parameters
    ----------
    cross : (f,) float64, m^2
        Norms of the faces' edge cross products (twice their areas), in metres.
    size : float, metres
        The mesh's largest extent, for the message.
    when : str
        When the faces were measured (``"after scale=1"``), for the message.
    """
    from trimesh.constants import tol

    from meshgrasp.tolerances import NORMALLESS_AREA_MAX

    normalless = (cross > 0) & (cross <= tol.zero)
    share = float(cross[normalless].sum() / cross.sum())
    if share > NORMALLESS_AREA_MAX:
        raise ValueError(
            f"the mesh's triangles are too small: {int(normalless.sum())} of its {len(cross)} "
            f"faces ({100 * share:.3g} % of its area) are under {0.5 * tol.zero:.2g} m^2 "
            f"{when}, where trimesh gives a face no normal and rays pass through it (the "
            f"mesh is {size:.3g} m across); if its units are not metres, give the scale "
            "that converts them")


def _merged(vertices: np.ndarray, faces: np.ndarray,
            repairs: list[str] | None = None) -> trimesh.Trimesh:
    """Geometry only, vertices merged by position (so UV seams close), no degenerate or
    repeated faces (module docstring, step 1)."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    count = len(mesh.vertices)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    if repairs is not None and len(mesh.vertices) < count:
        repairs.append("merged_vertices")
    keep = _nondegenerate(mesh)
    if not keep.all():
        # A sliver thinner than trimesh's merge tolerance whose corners stayed apart is
        # still part of the surface: dropping it would open a closed mesh (a union of
        # pieces a hair out of line has such slivers, and loading it again opened it).
        f = np.asarray(mesh.faces)
        collapsed = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
        if (~keep & ~collapsed).any() and trimesh.Trimesh(
                mesh.vertices, f[~collapsed], process=False).is_watertight:
            keep = ~collapsed
    if not keep.all():
        if repairs is not None:
            repairs.append("dropped_degenerate_faces")
        mesh.update_faces(keep)
    # A repeated face (same vertices, either winding) gives its edges three or four faces,
    # which splits one body into many "pieces" that bound no solid.
    if not mesh.unique_faces().all():
        if repairs is not None:
            repairs.append("dropped_duplicate_faces")
        mesh.update_faces(_once(np.asarray(mesh.faces)))
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        from trimesh.constants import tol

        size = float(np.ptp(vertices[np.unique(faces)], axis=0).max())
        raise ValueError("the mesh has no surface area after merging duplicate vertices "
                         f"(trimesh merges vertices closer than {tol.merge:g} m and drops "
                         f"faces thinner than that; the mesh is {size:.3g} m across)")
    return mesh


def _once(faces: np.ndarray) -> np.ndarray:
    """(f,) bool: the faces to keep of ``faces (f, 3)`` with repeated faces (the same three
    vertices, either winding). One copy of each is kept, and it goes too when one of its
    edges has two other faces besides it: then the copies were the wall between two
    closed bodies that share it (which is inside their union), or the fin left where a
    sliver's vertices were merged, not a face of the surface."""
    key = np.sort(faces, axis=1)
    _, first, inverse, counts = np.unique(key, axis=0, return_index=True,
                                          return_inverse=True, return_counts=True)
    keep = np.zeros(len(faces), dtype=bool)
    keep[first] = True
    repeated = counts[inverse.ravel()] > 1
    kept = np.flatnonzero(keep)
    edges = np.sort(faces[kept][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, edge_of, edge_count = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    crowded = (edge_count[edge_of.ravel()].reshape(-1, 3) > 2).any(axis=1)
    keep[kept[crowded & repeated[kept]]] = False
    return keep


def _nondegenerate(mesh: trimesh.Trimesh) -> np.ndarray:
    """(f,) bool: ``mesh.nondegenerate_faces()``, computed in blocks of faces so that no
    (f, 3, 3) array of triangles is made or cached (a large scan's would be twice its size)."""
    from trimesh.constants import tol
    from trimesh.triangles import nondegenerate

    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    return np.concatenate([nondegenerate(vertices[faces[i:i + _FACE_BLOCK]], height=tol.merge)
                           for i in range(0, len(faces), _FACE_BLOCK)] or [np.zeros(0, bool)])


@dataclasses.dataclass(frozen=True)
class _Solid:
    """A closed piece ready for the union: its mesh, and its halfspaces when convex."""

    mesh: trimesh.Trimesh
    planes: np.ndarray | None  # (m, 4) outward unit normals and offsets; None: not convex
    closed_by_hull: bool  # an open piece whose hull stands in for it


def _hull(points: np.ndarray) -> tuple[trimesh.Trimesh, np.ndarray] | None:
    """Convex hull of points as an outward closed mesh and its (m, 4) facet planes
    ``n . x + d <= 0``; None when the points span no volume."""
    import trimesh
    from scipy.spatial import ConvexHull

    try:
        hull = ConvexHull(points)
    except Exception:  # qhull raises on flat or too few points
        return None
    if not hull.volume > 0:
        return None
    planes = np.asarray(hull.equations, dtype=np.float64)
    simplices = np.array(hull.simplices, dtype=np.int64)
    tri = points[simplices]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", cross, planes[:, :3]) < 0  # qhull's order is arbitrary
    simplices[flip] = simplices[flip][:, ::-1]
    used, inverse = np.unique(simplices, return_inverse=True)
    mesh = trimesh.Trimesh(points[used], inverse.reshape(-1, 3), process=False)
    return mesh, planes


def _solid_piece(piece: trimesh.Trimesh) -> _Solid | None:
    """The solid a piece bounds, or None when it bounds none.

    A convex piece (every vertex and face centroid within ``CONVEX_PIECE_TOL`` of its
    hull's boundary) is replaced by its hull, closed or not, if its area covers
    ``OPEN_PIECE_MIN_COVERAGE`` of the hull's; a closed non-convex piece is kept exact;
    an open non-convex piece bounds nothing.
    """
    from meshgrasp.tolerances import CONVEX_PIECE_TOL, OPEN_PIECE_MIN_COVERAGE

    vertices = np.asarray(piece.vertices, dtype=np.float64)
    found = _hull(vertices)
    if found is not None:
        hull, planes = found
        points = np.vstack([vertices, piece.triangles_center])
        # how deep inside the hull each point lies (0 on its boundary)
        depth = -(points @ planes[:, :3].T + planes[:, 3]).max(axis=1)
        size = float(np.ptp(hull.vertices, axis=0).max())
        if depth.max() <= CONVEX_PIECE_TOL * size:
            closed = bool(piece.is_watertight)
            if closed or piece.area >= OPEN_PIECE_MIN_COVERAGE * hull.area:
                return _Solid(hull, planes, not closed)
    if piece.is_watertight and abs(piece.volume) > 0:
        if piece.volume < 0:
            piece = piece.copy()
            piece.invert()
        return _Solid(piece, None, False)
    return None


def _grown(solid: _Solid, step: float) -> _Solid:
    """A convex solid grown by at least ``step`` (metres) in every direction and at most
    ``1.26 * step``: the hull of its vertices plus a small icosahedron (a Minkowski sum,
    so sharp corners do not shoot out as they would if the facets were moved). A
    non-convex solid is returned unchanged."""
    import trimesh

    if solid.planes is None:
        return solid
    ico = trimesh.creation.icosahedron()
    directions = ico.vertices / np.linalg.norm(ico.vertices, axis=1, keepdims=True)
    # the icosahedron's inradius over its circumradius (0.795): its support in any direction
    inradius = float(np.abs(np.einsum("ij,ij->i", ico.face_normals,
                                      directions[ico.faces[:, 0]])).min())
    points = (solid.mesh.vertices[:, None, :]
              + (step / inradius) * directions[None]).reshape(-1, 3)
    found = _hull(points)
    if found is None:
        return solid
    return _Solid(found[0], found[1], solid.closed_by_hull)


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

    def candidates() -> Iterator[list[trimesh.Trimesh]]:
        # Many index components are UV islands of one open surface, not pieces: skip those.
        if 0 < labels.max() < _MAX_PIECES:
            groups = (faces[labels == k] for k in range(labels.max() + 1))
            yield [_merged(vertices, f) for f in groups if _has_area(vertices, f)]
        yield list(mesh.split(only_watertight=False))

    # Pieces closer than this are united: VHACD pieces meant to touch lie a little apart.
    step = _probe_step(mesh)
    solids: list[_Solid | None] = []
    pieces: list[trimesh.Trimesh] = []
    for found in candidates():
        if len(found) < 2:
            continue
        pieces, solids = found, [_solid_piece(p) for p in found]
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
    logger.info("united %d overlapping pieces into %d bodies", len(solid_list),
                united.body_count)
    return united


def _any_overlap(pieces: list[trimesh.Trimesh], slack: float) -> bool:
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
            hit = np.asarray(s.mesh.contains(points[todo]), dtype=bool)
        inside[todo[hit]] = True
    return inside


def _probe_step(mesh: trimesh.Trimesh) -> float:
    """``INTERNAL_FACE_PROBE`` times the mesh's largest extent, metres."""
    from meshgrasp.tolerances import INTERNAL_FACE_PROBE

    return INTERNAL_FACE_PROBE * float(np.ptp(mesh.vertices, axis=0).max())


def _probe_points(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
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
    (``1e-9 * step``) outside the other pieces but within ``step`` of one, facing it (the
    wall of a slit, internal once the pieces are united); ``"contact"`` when faces only
    touch or cross other pieces; ``"apart"`` otherwise.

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
        if not _inside_solids(points[facing], others, margin=1e-9 * step).all():
            return "slits"
    return result


def _internal_faces(mesh: trimesh.Trimesh, solids: list[_Solid]) -> np.ndarray:
    """(f,) bool: faces of ``mesh`` with solid on both sides somewhere (internal walls).

    Probed ``INTERNAL_FACE_PROBE`` (relative to the mesh's largest extent) on either side
    of four points of each face (its centroid and the midpoints between the centroid and
    each corner) along the face normal, so the winding does not matter and a face only
    partly inside is found too.
    """
    step = _probe_step(mesh)
    points, n = _probe_points(mesh)
    both = _inside_solids(points + step * n, solids)
    both[both] = _inside_solids(points[both] - step * n[both], solids)
    return np.asarray(both.reshape(-1, 4).any(axis=1), dtype=bool)


def _remove_internal_faces(pieces: list[trimesh.Trimesh], solids: list[_Solid | None],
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
                keep = ~np.asarray(solid.mesh.contains(vertices[faces].mean(axis=1)), bool)
                faces = faces[keep]
        if len(faces):
            out.append(trimesh.Trimesh(vertices, faces, process=False))
    if not out:  # cannot happen for bounded pieces; keep a surface regardless
        out = list(pieces)
    offsets = np.cumsum([0] + [len(m.vertices) for m in out[:-1]])
    mesh = trimesh.Trimesh(np.vstack([m.vertices for m in out]),
                           np.vstack([m.faces + o for m, o in zip(out, offsets, strict=True)]),
                           process=False)
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    logger.warning("could not unite the mesh's overlapping pieces (%s); cut away the parts "
                   "of faces inside other pieces instead (the mesh is open where pieces "
                   "meet)", reason)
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


def _has_area(vertices: np.ndarray, faces: np.ndarray) -> bool:
    tri = vertices[faces]
    return bool(np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                               axis=1).sum() > 0)


def _manifold_union(pieces: list[trimesh.Trimesh]) -> trimesh.Trimesh:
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
    united = trimesh.Trimesh(np.array(out_mesh.vert_properties[:, :3], dtype=np.float64),
                             np.array(out_mesh.tri_verts, dtype=np.int64), process=False)
    if len(united.faces) == 0 or not united.is_watertight:
        raise RuntimeError("the union is not a closed mesh")
    volumes = [s.volume() for s in solids]
    if not max(volumes) * (1 - 1e-6) <= out.volume() <= sum(volumes) * (1 + 1e-6):
        raise RuntimeError(f"the union's volume {out.volume():.3g} is outside "
                           f"[{max(volumes):.3g}, {sum(volumes):.3g}]")
    united = _without_cavities(united)
    if _has_slivers(united):
        united = _without_slivers(united)
    return united


def _without_cavities(united: trimesh.Trimesh) -> trimesh.Trimesh:
    """The union without the walls of enclosed cavities (components of negative volume):
    no finger reaches them, and winding fixes would turn them into solids inside the
    body. The cavity is filled: the centre of mass is the filled solid's."""
    import trimesh

    faces = np.asarray(united.faces)
    labels = trimesh.graph.connected_component_labels(united.face_adjacency,
                                                      node_count=len(faces))
    tri = np.asarray(united.triangles)
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = np.bincount(labels, weights=signed)
    if (volume > 0).all():
        return united
    logger.info("filled %d enclosed cavities of the union", int((volume <= 0).sum()))
    mesh = trimesh.Trimesh(united.vertices, faces[volume[labels] > 0], process=False)
    mesh.remove_unreferenced_vertices()
    return mesh


def _has_slivers(mesh: trimesh.Trimesh) -> bool:
    """Whether some face is a sliver by trimesh's absolute tolerances: a height under
    ``tol.merge`` (trimesh drops it when the mesh is loaded again, opening the surface) or
    an edge cross product under ``tol.zero`` (trimesh gives it no normal: rays pass)."""
    from trimesh.constants import tol

    return bool(not mesh.nondegenerate_faces(height=tol.merge).all()
                or (np.linalg.norm(mesh.triangles_cross, axis=1) <= tol.zero).any())


def _without_slivers(united: trimesh.Trimesh) -> trimesh.Trimesh:
    """The union simplified by manifold3d (still a closed manifold, surfaces moved by less
    than ``tolerances.UNION_SLIVER_TOL`` of the extent, and at least trimesh's
    ``tol.merge``), which collapses the slivers where nearly coplanar or grown pieces
    meet; the least simplification that removes them is kept, the union as it was when
    simplifying opens it.

    The union is read into a fresh manifold: one that remembers the pieces it came from
    keeps the edges between their faces, slivers included.
    """
    import manifold3d
    import trimesh
    from trimesh.constants import tol

    from meshgrasp.tolerances import UNION_SLIVER_TOL

    solid = manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(united.vertices, dtype=np.float64),
        tri_verts=np.ascontiguousarray(united.faces, dtype=np.uint64)))
    if solid.status() != manifold3d.Error.NoError:
        return united
    extent = float(np.ptp(united.vertices, axis=0).max())
    for factor in (0.01, 0.1, 1.0):
        out = solid.simplify(max(tol.merge, factor * UNION_SLIVER_TOL * extent)).to_mesh64()
        mesh = trimesh.Trimesh(np.array(out.vert_properties[:, :3], dtype=np.float64),
                               np.array(out.tri_verts, dtype=np.int64), process=False)
        if len(mesh.faces) == 0 or not mesh.is_watertight:
            break
        united = mesh
        if not _has_slivers(mesh):
            break
    return united
