"""A contact sheet: a grid of a dataset's objects with their grasps, as one PNG, headless.

Each jaw grasp is drawn in its gripper's own shape, the gripper its grasp file records:
the outlines (12 edges each) of the boxes fcl checks, closed to the grasp's width (pads,
palm and links: :func:`hand_outlines`); a gripper built from meshes, whose boxes are not
its shape, is drawn as its fork. Contact sets are drawn as their linked contacts.

Rendered with matplotlib's 3-D axes on its Agg canvas (no display, no GPU, no viewer
process; matplotlib is in the ``bench`` and ``test`` extras: ``pip install
'meshgrasp[sheet]'``). rerun's headless viewer can screenshot one recording but takes
seconds per picture and needs Mesa's Vulkan driver; a sheet of dozens of thumbnails wants a
plain offscreen renderer. matplotlib sorts whole polygons (painter's algorithm), which is
right enough for thumbnails; large meshes are reduced by vertex clustering first
(:func:`cluster_vertices`) to keep it fast.
"""

from __future__ import annotations

import io
import math
import os
import pathlib
from typing import Any

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp._files import write_bytes
from meshgrasp.grasps import Grasps
from meshgrasp.viz.colors import OBJECT_COLOR
from meshgrasp.viz.datasets import DatasetObject, dataset_objects, no_objects_error, read_object
from meshgrasp.viz.geometry import (
    bounding_sphere,
    box_edges,
    drawn_indices,
    fork_points,
    gripper_boxes,
    posed,
    set_links,
)

__all__ = ["cluster_vertices", "contact_sheet", "hand_outlines"]

#: Faces above which a thumbnail's mesh is reduced by vertex clustering.
SHEET_MAX_FACES = 4000

#: Half the side of a thumbnail's box, in radii of the object's bounding sphere.
SHEET_ZOOM = 1.5

#: Elevation and azimuth of the thumbnails' camera, degrees (the rerun view's direction).
_ELEVATION, _AZIMUTH = 25.0, -52.0

#: Line widths of the thumbnails' pads and of the rest of the hand (palm, links), points.
PAD_LINE_WIDTH, HAND_LINE_WIDTH = 0.6, 0.3

#: Opacity of the rest of the hand's outlines (the pads are opaque): a crowd of hands
#: larger than the object stays readable.
HAND_ALPHA = 0.3

#: Light direction for the thumbnails' flat shading (unit vector, object frame).
_LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])


def cluster_vertices(vertices: np.ndarray, faces: np.ndarray, cells: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """A coarser mesh by vertex clustering: vertices in one cell of a ``cells``-per-side
    grid over the bounding box merge at their mean; faces that collapse are dropped.

    Parameters
    ----------
    vertices : (v, 3) float64
    faces : (f, 3) int
    cells : int
        Grid cells along the longest side (>= 1).

    Returns
    -------
    vertices : (v', 3) float64
    faces : (f', 3) int64

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp.viz.sheet import cluster_vertices
    >>> sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    >>> vertices, faces = cluster_vertices(sphere.vertices, sphere.faces, 8)
    >>> len(sphere.faces), len(faces)
    (1280, 450)
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    lo = v.min(axis=0)
    size = float(np.max(v.max(axis=0) - lo))
    step = size / cells if size > 0 else 1.0
    key = np.floor((v - lo) / step).astype(np.int64)
    _, cluster, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.reshape(-1)
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, cluster, v)
    merged /= counts[:, None]
    g = cluster[f]
    g = g[(g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])]
    _, first = np.unique(np.sort(g, axis=1), axis=0, return_index=True)
    return merged, g[np.sort(first)]


def hand_outlines(gripper: Any, poses: np.ndarray, widths: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """The outline of each grasp's hand in the object frame, as a sheet draws it.

    The edges of the gripper's boxes (:func:`~meshgrasp.viz.geometry.gripper_boxes`: the
    two fingers, whose inner faces are the pads, the palm, then both sides of each link)
    closed to each grasp's width and moved by its pose.

    Parameters
    ----------
    gripper : ParallelJawGripper
    poses : (n, 4, 4) float
        Object-from-base poses.
    widths : (n,) float, metres

    Returns
    -------
    segments : (n * m * 12, 2, 3) float64, metres
        Grasp by grasp, box by box, 12 edges per box; None for a gripper that is not made
        of boxes (one built from meshes).
    pads : (n * m * 12,) bool
        Whether a segment is a finger's (the first two boxes of each grasp).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.gripper import preset
    >>> from meshgrasp.viz.sheet import hand_outlines
    >>> segments, pads = hand_outlines(preset("robotiq-2f140"), np.eye(4)[None], [0.05])
    >>> segments.shape, int(pads.sum())  # 11 boxes: 2 fingers, palm, 4 links on each side
    ((132, 2, 3), 24)
    """
    boxes = gripper_boxes(gripper, widths)
    if boxes is None:
        return None
    extents, transforms = boxes
    n, m = transforms.shape[:2]
    edges = box_edges(extents, transforms).reshape(n, m * 24, 3)  # base frame
    segments = posed(np.asarray(poses, dtype=np.float64), edges).reshape(-1, 2, 3)
    pads = np.tile(np.repeat(np.arange(m) < 2, 12), n)
    return segments, pads


def _shaded(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f, 4) float RGBA of each face: the object colour, flat Lambert shading, two-sided."""
    tri = vertices[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    light = 0.35 + 0.65 * np.abs(normal @ _LIGHT)
    rgb = np.asarray(OBJECT_COLOR[:3], dtype=np.float64) / 255.0
    return np.column_stack([np.clip(light[:, None] * rgb, 0, 1), np.ones(len(faces))])


def _draw(ax: Any, obj: DatasetObject, max_grasps: int | None, best: bool) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    v = np.asarray(obj.mesh.vertices, dtype=np.float64)
    f = np.asarray(obj.mesh.faces, dtype=np.int64)
    if len(f) > SHEET_MAX_FACES:
        v, f = cluster_vertices(v, f, 48)
    g = obj.grasps
    pick = drawn_indices(len(g), max_grasps, best=best)
    colors = obj.scale.colors()[pick] / 255.0
    line_widths: Any = PAD_LINE_WIDTH
    hands = None
    if isinstance(g, Grasps) and obj.gripper is not None:
        p = np.asarray(g.poses, dtype=np.float64)[pick]
        hands = hand_outlines(obj.gripper, p, g.widths[pick])
    if hands is not None:
        segments, pads = hands
        seg_colors = np.repeat(colors, len(pads) // max(len(pick), 1), axis=0)
        seg_colors[~pads, 3] = HAND_ALPHA
        line_widths = np.where(pads, PAD_LINE_WIDTH, HAND_LINE_WIDTH)
    elif isinstance(g, Grasps) and obj.gripper is not None:
        stems, forks = fork_points(obj.gripper, g.widths[pick])
        s, k = posed(p, stems), posed(p, forks)
        segments = np.concatenate([s[:, [0, -1]], k[:, 0:2], k[:, 1:3], k[:, 2:4]], axis=0)
        seg_colors = np.tile(colors, (4, 1))
    else:
        links = set_links(np.asarray(g.contacts, dtype=np.float64)[pick])
        segments = np.concatenate([links[:, j:j + 2] for j in range(links.shape[1] - 1)])
        per = len(links) // max(len(pick), 1)
        seg_colors = np.tile(np.repeat(colors, per, axis=0), (links.shape[1] - 1, 1))
    # Framed on the object (the hands reach past it and are cut at the cell's edge): a
    # thumbnail is read by its object first.
    centre, radius = bounding_sphere(v)
    ax.add_collection3d(Poly3DCollection(v[f], facecolors=_shaded(v, f), linewidths=0))
    if len(segments):
        ax.add_collection3d(Line3DCollection(segments, colors=seg_colors,
                                                   linewidths=line_widths))
    r = SHEET_ZOOM * (radius if radius > 0 else 1.0)
    for c, setter in zip(centre, (ax.set_xlim, ax.set_ylim, ax.set_zlim), strict=True):
        setter(c - r, c + r)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.view_init(elev=_ELEVATION, azim=_AZIMUTH)
    ax.set_axis_off()
    n = len(g)
    fc = float(np.mean(g.force_closure)) if n else 0.0
    ax.set_title(f"{obj.key}\n{n} grasps, {100 * fc:.0f} % closure", fontsize=8, pad=0)


def contact_sheet(folder: str | os.PathLike, path: str | os.PathLike, *,
                  max_grasps: int | None = 30, best: bool = False, color_by: str = "epsilon",
                  max_objects: int | None = 48, columns: int | None = None,
                  cell_inches: float = 2.4, dpi: int = 110,
                  mesh_root: str | os.PathLike | None = None) -> dict[str, Any]:
    """Render a grid of a dataset's objects with their grasps to a PNG file.

    Each grasp is drawn as the outline of its gripper's hand (:func:`hand_outlines`), the
    gripper its grasp file records, closed to the grasp's width; see the module docstring.

    Parameters
    ----------
    folder : path-like
        A dataset folder written by :func:`meshgrasp.generate`.
    path : path-like
        The ``.png`` to write (its folder must exist).
    max_grasps : int, optional
        Grasps drawn per object (all when None), spread over its ranking unless ``best``.
    best : bool
        Draw each object's best ``max_grasps``.
    color_by : str
        The colour metric (:func:`~meshgrasp.viz.scales.color_scale`), per object.
    max_objects : int, optional
        The first ``max_objects`` objects in key order (all when None).
    columns : int, optional
        Grid columns (default about the square root of the count, at most 8).
    cell_inches : float
        Side of one thumbnail, inches.
    dpi : int
        Pixels per inch.
    mesh_root : path-like, optional
        The folder the files' object paths are relative to, when the dataset's own mesh
        roots do not resolve here.

    Returns
    -------
    dict
        ``path``, ``objects`` (drawn) and ``skipped`` (list of ``(key, error)``).

    Examples
    --------
    ``contact_sheet(data, "sheet.png")`` on the folder that
    :func:`~meshgrasp.dataset.example_dataset` writes returns ``{"path": ..., "objects": 1,
    "skipped": []}`` (drawn by ``test_the_contact_sheet_of_the_example_dataset_is_a_png``,
    a slow test: matplotlib takes half a second to import). Every argument is checked
    before a file is read or matplotlib imported:

    >>> from meshgrasp.viz.sheet import contact_sheet
    >>> contact_sheet("data", "sheet.jpg")
    Traceback (most recent call last):
    ...
    ValueError: path must name a .png file, got 'sheet.jpg'
    """
    path = pathlib.Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"path must name a .png file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise ValueError(f"path: folder {str(path.parent)!r} does not exist")
    if max_objects is not None:
        max_objects = check_int("max_objects", max_objects, minimum=1)
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    if columns is not None:
        columns = check_int("columns", columns, minimum=1)
    cell_inches = check_positive("cell_inches", cell_inches)
    dpi = check_int("dpi", dpi, minimum=10)
    entries = dataset_objects(folder)[:max_objects]
    if not entries:
        raise no_objects_error(folder)
    objects, skipped = [], []
    for key, file in entries:
        try:
            objects.append(read_object(key, file, color_by=color_by, mesh_root=mesh_root))
        except (OSError, ValueError, KeyError) as exc:
            skipped.append((key, f"{type(exc).__name__}: {exc}"))
    if not objects:
        raise ValueError(f"source: no object of {folder} could be read ({skipped[0][1]})")
    try:  # after every check: a refusal needs no matplotlib (0.5 s to import)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - matplotlib is in the extras
        raise ImportError("the contact sheet needs matplotlib: pip install "
                          "'meshgrasp[sheet]'") from exc
    cols = columns or min(8, math.ceil(math.sqrt(len(objects))))
    rows = math.ceil(len(objects) / cols)
    legend = 0.45
    fig = Figure(figsize=(cols * cell_inches, rows * cell_inches + legend), dpi=dpi)
    FigureCanvasAgg(fig)
    bottom = legend / (rows * cell_inches + legend)
    for i, obj in enumerate(objects):
        r, c = divmod(i, cols)
        height = (1.0 - bottom) / rows
        ax = fig.add_axes((c / cols, 1.0 - (r + 1) * height, 1.0 / cols, height * 0.86),
                          projection="3d")
        _draw(ax, obj, max_grasps, best)
    drawn = "all" if max_grasps is None else (f"best {max_grasps}" if best else
                                              f"{max_grasps} spread over the ranking")
    fig.text(0.01, bottom * 0.55, f"Grasps per object: {drawn}. Colour: "
             f"{objects[0].scale.key_text()},", fontsize=7)
    fig.text(0.01, bottom * 0.15, "over each object's grasps.", fontsize=7)
    buffer = io.BytesIO()  # in memory, then one atomic write: no partial PNG
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white")
    write_bytes(path, buffer.getvalue())
    return {"path": path, "objects": len(objects), "skipped": skipped}
