"""Mesh repair: turn a validated triangle soup into one outer surface without internal faces.

Grasp sampling takes contacts on the surface and tests the solid with "inside" queries, so a
mesh must be one closed outward surface: a face inside the solid gives contacts no finger
could touch, and an inconsistent winding turns normals (and friction cones) inward.
:func:`repair_mesh` is the pipeline, run by :func:`meshgrasp.mesh.objects.load_object`; each step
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
:func:`meshgrasp.mesh.objects.load_object`, which then needs no mass properties of its own.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from meshgrasp import tolerances
from meshgrasp.mesh._seams import _FACE_BLOCK, _merged
from meshgrasp.mesh._union import _boxes_overlap, _probe_step, _unite_bodies, _watertight

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

__all__ = ["repair_mesh", "repair_with_findings", "check_face_sizes"]

def repair_mesh(vertices: np.ndarray,
                faces: np.ndarray) -> tuple[trimesh.Trimesh, tuple[str, ...]]:
    """Merge seams, drop degenerate faces, unite overlapping pieces, fix the winding.

    Parameters
    ----------
    vertices : (n, 3) float64, metres
        Vertex positions, finite wherever a face uses them (not modified).
    faces : (f, 3) int64
        Triangles as indices into ``vertices``, in range, with positive total area (not
        modified). :func:`meshgrasp.mesh.objects.load_object` checks both before calling this.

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
    mesh, repairs, _ = repair_with_findings(vertices, faces)
    return mesh, repairs


@dataclasses.dataclass(frozen=True)
class _CleanSolid:
    """What the fast path (:func:`_clean_solid`) found about a clean closed mesh."""

    volume: float  # m^3, > 0
    center_of_mass: np.ndarray  # (3,) float64, metres: the volume centroid
    bodies: int  # connected bodies (across edges)


def repair_with_findings(vertices: np.ndarray, faces: np.ndarray
                          ) -> tuple[trimesh.Trimesh, tuple[str, ...], _CleanSolid | None]:
    """:func:`repair_mesh`, plus the fast path's findings (None when it did not apply)."""
    import trimesh

    repairs: list[str] = []
    mesh = _merged(vertices, faces, repairs)
    clean = _clean_solid(mesh, several_bodies=not repairs)
    if clean is not None:
        return mesh, tuple(repairs), clean
    # trimesh's is_watertight, without building its edge caches
    if not (_watertight(np.asarray(mesh.faces, dtype=np.int64), len(mesh.vertices))
            and mesh.body_count == 1):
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
    # trimesh's mass properties (which fix_normals and volume read) divide by the volume,
    # 0 for a flat closed body: no warning, the sign test below does the right thing
    # a union's output mostly is wound outward already: then the fix would change nothing
    if not _wound_outward(mesh):
        with np.errstate(invalid="ignore", divide="ignore"):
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
    has a volume above ``tolerances.CLEAN_BODY_MIN_VOLUME`` times its largest extent cubed (outward,
    and not by round-off), and, for several bodies, ``several_bodies`` (step 1 changed
    nothing, so the source's pieces are these bodies) and no two bodies' bounding boxes
    within the probe width of each other (no union to do). A duplicate face cannot pass:
    with its twin it would be a closed body of zero volume. Seeds trimesh's cached
    ``is_watertight`` and ``is_winding_consistent`` of ``mesh`` when true.
    """
    found = _closed_bodies(mesh)
    if found is None:
        return None
    vertices, faces, count, labels = found
    if count > 1 and not several_bodies:
        return None
    bounds = _body_bounds(vertices, faces, labels, count)
    origin = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))  # keeps round-off small
    volume6, moment = _body_volumes6(vertices, faces, labels, count, origin)
    if not _clearly_outward(volume6, bounds):
        return None
    if count > 1 and _boxes_overlap(bounds, _probe_step(mesh)):
        return None
    total = float(volume6.sum())
    mesh._cache["is_watertight"] = True  # what trimesh would find, found already
    mesh._cache["is_winding_consistent"] = True
    return _CleanSolid(volume=total / 6.0, center_of_mass=origin + moment / (4.0 * total),
                       bodies=int(count))


def _body_volumes6(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, count: int,
                   origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(count,) six times each body's signed volume, m^3, and the (3,) sum over all faces of
    six times each tetrahedron (``origin``, a, b, c)'s volume times its corners' sum (the
    first moment, up to a factor 4), both about ``origin`` (metres; near the middle keeps
    round-off small)."""
    volume6 = np.zeros(count)
    moment = np.zeros(3)
    for start in range(0, len(faces), _FACE_BLOCK):
        block = slice(start, start + _FACE_BLOCK)
        tri = vertices[faces[block]] - origin
        # six times each tetrahedron (origin, a, b, c)'s signed volume: a . (b x c)
        det = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))
        volume6 += np.bincount(labels[block], weights=det, minlength=count)
        moment += det @ tri.sum(axis=1)  # its centroid is (a + b + c) / 4
    return volume6, moment


def _clearly_outward(volume6: np.ndarray, bounds: np.ndarray) -> bool:
    """Whether every body's volume (``volume6 / 6``, m^3) is above
    ``tolerances.CLEAN_BODY_MIN_VOLUME`` times its largest extent (``bounds (k, 2, 3)``)
    cubed: outward, and not by round-off."""
    extent = np.ptp(bounds, axis=1).max(axis=1)
    return bool(np.all(volume6 / 6.0 > tolerances.CLEAN_BODY_MIN_VOLUME * extent**3))


def _wound_outward(mesh: trimesh.Trimesh) -> bool:
    """Whether ``trimesh.repair.fix_normals(mesh, multibody=True)`` and the inversion test
    after it would leave ``mesh`` as it is, found without them (step 7's known result).

    True when every face has three distinct corners, every directed edge appears once and
    its reverse once (so trimesh finds the mesh watertight and consistently wound: its
    winding fix returns at once) and every body connected across edges (trimesh's
    ``face_adjacency`` components, the bodies its inversion fix flips) is clearly outward
    (:func:`_clearly_outward`), so none is flipped and the whole has a positive volume.
    Seeds trimesh's cached ``is_watertight`` and ``is_winding_consistent`` when true.
    """
    found = _closed_bodies(mesh)
    if found is None:
        return False
    vertices, faces, count, labels = found
    origin = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    volume6, _ = _body_volumes6(vertices, faces, labels, count, origin)
    if not _clearly_outward(volume6, _body_bounds(vertices, faces, labels, count)):
        return False
    mesh._cache["is_watertight"] = True  # what trimesh would find, found already
    mesh._cache["is_winding_consistent"] = True
    return True


def _closed_bodies(mesh: trimesh.Trimesh
                   ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray] | None:
    """The common start of the fast path's tests (:func:`_clean_solid`,
    :func:`_wound_outward`): ``(vertices (n, 3) float64, faces (f, 3) int64, number of
    bodies, (f,) body of each face)``, or None unless there are four faces or more, each
    with three distinct corners, and every directed edge appears once and its reverse once
    (:func:`_edge_bodies`)."""
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(faces) < 4 or np.any((faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2])
                                | (faces[:, 2] == faces[:, 0])):
        return None
    found = _edge_bodies(faces, len(vertices))
    if found is None:
        return None
    return (vertices, faces, *found)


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

    normalless = (cross > 0) & (cross <= tol.zero)
    share = float(cross[normalless].sum() / cross.sum())
    if share > tolerances.NORMALLESS_AREA_MAX:
        raise ValueError(
            f"the mesh's triangles are too small: {int(normalless.sum())} of its {len(cross)} "
            f"faces ({100 * share:.3g} % of its area) are under {0.5 * tol.zero:.2g} m^2 "
            f"{when}, where trimesh gives a face no normal and rays pass through it (the "
            f"mesh is {size:.3g} m across); if its units are not metres, give the scale "
            "that converts them")
