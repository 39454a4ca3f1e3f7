"""Step 1 of :mod:`meshgrasp.mesh.repair`: one surface from a triangle soup (seams merged, no
degenerate or repeated faces). Private: shared by the repair pipeline and the union of
pieces (:mod:`meshgrasp.mesh._union`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

#: Faces per block in per-face passes over large meshes (bounds the (block, 3, 3)
#: temporaries to a few MB).
_FACE_BLOCK = 1 << 16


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
    return _nondegenerate_triangles(np.asarray(mesh.vertices, dtype=np.float64),
                                    np.asarray(mesh.faces, dtype=np.int64))


def _merged_pieces(vertices: np.ndarray, faces: np.ndarray,
                   labels: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The ``(vertices (n, 3) float64, faces (f, 3) int64)`` of
    ``[_merged(vertices, faces[labels == k]) for k in ...]`` over the pieces with some
    area, found in one pass: the same arrays, vertex for vertex and face for face, each
    vertex used by a face, without a ``trimesh.Trimesh`` per piece.

    ``labels (f,)`` numbers the faces' components over shared vertex indices ``0..k-1``
    (each used), so no vertex is shared by two pieces: trimesh's merge of one piece (the
    first vertex of each position rounded to ``tol.merge``'s digits, kept in index order)
    is the merge of all of them by (piece, position). A piece whose merge would drop a
    degenerate or repeated face goes through :func:`_merged` itself.
    """
    from trimesh import util
    from trimesh.constants import tol

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    count = int(labels.max()) + 1
    order = np.argsort(labels, kind="stable")  # each piece's faces in their own order
    starts = np.searchsorted(labels[order], np.arange(count))
    tri = vertices[faces]
    norms = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    # a sum of lengths is positive exactly when one is (NaN stays NaN either way)
    has_area = np.add.reduceat(norms[order], starts) > 0
    # the merge: the first vertex of each (piece, rounded position) stands for the others
    piece_of = np.full(len(vertices), -1, dtype=np.int64)
    piece_of[faces] = labels[:, None]
    used = np.flatnonzero(piece_of >= 0)
    digits = util.decimal_to_digits(tol.merge)
    rounded = (vertices[used] * (10**digits)).round().astype(np.int64)
    # a stable sort by (piece, x, y, z): each group's first is its lowest index
    by_row = np.lexsort((rounded[:, 2], rounded[:, 1], rounded[:, 0], piece_of[used]))
    rows = np.column_stack([piece_of[used], rounded])[by_row]
    new = np.r_[True, (rows[1:] != rows[:-1]).any(axis=1)]
    first = by_row[new]  # into used: the first vertex of each group
    stands_for = np.zeros(len(vertices), dtype=np.int64)
    stands_for[used[by_row]] = used[first[np.cumsum(new) - 1]]
    kept = np.zeros(len(vertices), dtype=bool)
    kept[used[first]] = True
    kept_ids = np.flatnonzero(kept)  # increasing
    kept_order = kept_ids[np.argsort(piece_of[kept_ids], kind="stable")]
    kept_starts = np.searchsorted(piece_of[kept_order], np.arange(count + 1))
    local = np.zeros(len(vertices), dtype=np.int64)
    local[kept_order] = np.arange(len(kept_order)) - kept_starts[piece_of[kept_order]]
    merged = stands_for[faces]
    # pieces the merge would leave with a degenerate or a repeated face: the slow way
    odd = np.zeros(count, dtype=bool)
    odd[labels[~_nondegenerate_triangles(vertices, merged)]] = True
    key = np.sort(merged, axis=1)
    by_face = np.lexsort((key[:, 2], key[:, 1], key[:, 0]))
    again = (key[by_face[1:]] == key[by_face[:-1]]).all(axis=1)  # a face and the next
    odd[labels[by_face[1:][again]]] = True  # (a repeat lies in its first's piece)
    pieces = []
    bounds = np.append(starts, len(faces))
    for k in np.flatnonzero(has_area):
        own = order[bounds[k]:bounds[k + 1]]
        if odd[k]:
            mesh = _merged(vertices, faces[own])
            pieces.append((np.asarray(mesh.vertices, dtype=np.float64),
                           np.asarray(mesh.faces, dtype=np.int64)))
            continue
        pieces.append((vertices[kept_order[kept_starts[k]:kept_starts[k + 1]]],
                       local[merged[own]]))
    return pieces


def _nondegenerate_triangles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f,) bool: trimesh's ``nondegenerate`` (height ``tol.merge``) of each face, in blocks
    of faces (:func:`_nondegenerate`)."""
    from trimesh.constants import tol
    from trimesh.triangles import nondegenerate

    return np.concatenate([nondegenerate(vertices[faces[i:i + _FACE_BLOCK]], height=tol.merge)
                           for i in range(0, len(faces), _FACE_BLOCK)] or [np.zeros(0, bool)])
