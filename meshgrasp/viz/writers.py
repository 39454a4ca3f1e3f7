"""The basic ``log_*`` writers: world frame, object, contacts, fork markers, legend.

Every writer takes ``recording=`` (a ``rerun.RecordingStream`` or an
:class:`~meshgrasp.viz.recording.OpenRecording`; rerun's global one when omitted) and logs
under the entity paths listed in :mod:`meshgrasp.viz`. Jaw grasps and contact sets have
their own modules (:mod:`~meshgrasp.viz.jaw_grasps`, :mod:`~meshgrasp.viz.contact_sets`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive
from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.gripper.parallel_jaw import fork_marker
from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    CONE_COLOR,
    CONTACT_COLOR,
    EDGE_COLOR,
    OBJECT_COLOR,
    PART_PALETTE,
)
from meshgrasp.viz.geometry import cone_edge_segments, cone_meshes
from meshgrasp.viz.recording import rerun_sdk, stream
from meshgrasp.viz.scales import ColorScale

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import trimesh

    from meshgrasp.mesh.objects import GraspObject

__all__ = [
    "LEGEND_BAR", "check_grasps", "mesh3d", "log_world", "log_object", "log_contacts",
    "log_fork_markers", "log_selected_contacts", "log_legend",
]

#: Width and height, pixels, of the legend's colour bar.
LEGEND_BAR = (256, 14)


def mesh3d(rerun: Any, mesh: trimesh.Trimesh, color: Any = None) -> Any:
    """A ``rerun.Mesh3D`` of a trimesh (float32 vertices and normals, one albedo).

    Examples
    --------
    >>> import rerun as rr
    >>> import trimesh
    >>> from meshgrasp.viz.writers import mesh3d
    >>> m = mesh3d(rr, trimesh.creation.box(extents=(0.05, 0.04, 0.1)), (190, 190, 200, 255))
    >>> type(m).__name__, len(m.vertex_positions), len(m.triangle_indices)
    ('Mesh3D', 8, 12)
    """
    return rerun.Mesh3D(vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                        triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                        vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                        albedo_factor=color)


def log_world(*, recording: rr.RecordingStream | None = None, entity: str = "world") -> None:
    """Declare the world frame once: right-handed, metres, ``+z`` up (static).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.viz import entity_paths, log_world, open_recording
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "world.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_world(recording=rec)
    ...     found = entity_paths(path, "/world")
    >>> found
    ['/world']
    """
    rerun = rerun_sdk()
    stream(recording).log(entity, rerun.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def log_object(obj: GraspObject, *, recording: rr.RecordingStream | None = None,
               entity: str = "world/object", color: Any = OBJECT_COLOR) -> None:
    """Log an object: its mesh, convex parts, centre of mass and axes (all static).

    Parameters
    ----------
    obj : GraspObject
        As returned by :func:`meshgrasp.load_object`.
    recording : rerun.RecordingStream, optional
    entity : str
        Root entity path; children are ``mesh``, ``parts/part_NNN``, ``center_of_mass``.
    color : (4,) uint8 RGBA
        The mesh's colour (see-through when its alpha is below 255).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.viz import entity_paths, log_object, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "box.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_object(box, recording=rec)
    ...     found = entity_paths(path, "/world")
    >>> found  # doctest: +NORMALIZE_WHITESPACE
    ['/world/object', '/world/object/center_of_mass', '/world/object/mesh',
     '/world/object/parts/part_000']
    """
    rerun = rerun_sdk()
    rec = stream(recording)
    length = float(obj.characteristic_length)
    rec.log(entity, rerun.TransformAxes3D(axis_length=0.5 * length), static=True)
    rec.log(f"{entity}/mesh", mesh3d(rerun, obj.mesh, color), static=True)
    for i, part in enumerate(obj.parts):
        rgb = PART_PALETTE[i % len(PART_PALETTE)]
        rec.log(f"{entity}/parts/part_{i:03d}", mesh3d(rerun, part, (*rgb, 110)),
                static=True)
    rec.log(f"{entity}/center_of_mass",
            rerun.Points3D([obj.center_of_mass], radii=0.02 * length,
                           colors=[(20, 20, 20)], labels=["centre of mass"],
                           show_labels=False), static=True)


def log_contacts(points: Any, normals: Any, *, friction: float | None = None,
                 num_edges: int | None = None, length: float = 0.02,
                 recording: rr.RecordingStream | None = None,
                 entity: str = "world/contacts") -> None:
    """Log contact points, inward normals and friction cones (static).

    Parameters
    ----------
    points : (k, 3) float, metres
    normals : (k, 3) float
        Unit normals pointing INTO the object; drawn as arrows that end at the contact.
    friction : float, optional
        Coulomb coefficient mu; when given, the true cones (half-angle atan(mu)) are drawn
        as translucent meshes at ``entity/cones``.
    num_edges : int, optional
        With ``friction``: also draw the linearized cone's edges (``entity/cone_edges``).
    length : float, metres
        Arrow length and cone height.
    recording : rerun.RecordingStream, optional
    entity : str

    Examples
    --------
    Two opposite contacts on a 5 cm box, with their friction cones and the cones' 8 edges:

    >>> import pathlib, tempfile
    >>> from meshgrasp.viz import entity_paths, log_contacts, open_recording
    >>> points = [[0.025, 0.0, 0.0], [-0.025, 0.0, 0.0]]
    >>> normals = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]  # into the object
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "contacts.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_contacts(points, normals, friction=0.5, num_edges=8, recording=rec)
    ...     found = entity_paths(path, "/world")
    >>> found  # doctest: +NORMALIZE_WHITESPACE
    ['/world/contacts/cone_edges', '/world/contacts/cones', '/world/contacts/normals',
     '/world/contacts/points']
    """
    p = as_float_array("points", points, ndim=(2,), last=(3,))
    n = as_float_array("normals", normals, ndim=(2,), last=(3,))
    if p.shape != n.shape:
        raise ValueError(f"points and normals must have the same shape, got {p.shape} "
                         f"and {n.shape}")
    length = check_positive("length", length)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if num_edges is not None:
        num_edges = check_int("num_edges", num_edges, minimum=3)
    norms = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norms == 0):
        raise ValueError("normals must be non-zero")
    n = n / norms
    _log_contact_geometry(rerun_sdk(), stream(recording), entity, p, n, friction=friction,
                          num_edges=num_edges, length=length, static=True)


def _log_contact_geometry(rerun: Any, rec: Any, entity: str, p: np.ndarray, n: np.ndarray,
                          *, friction: float | None, num_edges: int | None, length: float,
                          static: bool) -> None:
    rec.log(f"{entity}/points", rerun.Points3D(p, radii=0.08 * length, colors=CONTACT_COLOR),
            static=static)
    rec.log(f"{entity}/normals",
            rerun.Arrows3D(origins=p - length * n, vectors=length * n, colors=CONTACT_COLOR,
                           radii=0.03 * length), static=static)
    if friction is not None:
        vertices, triangles = cone_meshes(p, n, friction, length)
        rec.log(f"{entity}/cones",
                rerun.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                             albedo_factor=CONE_COLOR), static=static)
        if num_edges is not None:
            rec.log(f"{entity}/cone_edges",
                    rerun.LineStrips3D(cone_edge_segments(p, n, friction, length, num_edges),
                                       colors=EDGE_COLOR, radii=0.01 * length),
                    static=static)


def check_grasps(grasps: Any, *, sets: bool = False) -> None:
    """Raise ``ValueError`` unless ``grasps`` is a Grasps (or, with ``sets``, a
    ContactSets).

    Examples
    --------
    >>> from meshgrasp import Grasps
    >>> from meshgrasp.viz.writers import check_grasps
    >>> check_grasps(Grasps.empty())
    >>> check_grasps([])
    Traceback (most recent call last):
    ...
    ValueError: grasps must be a meshgrasp.Grasps, got list
    """
    kinds = (Grasps, ContactSets) if sets else (Grasps,)
    if not isinstance(grasps, kinds):
        names = " or ".join(f"meshgrasp.{k.__name__}" for k in kinds)
        raise ValueError(f"grasps must be a {names}, got {type(grasps).__name__}")



def log_fork_markers(poses: Any, gripper: Any, *, colors: Any = None,
                     width: float = AXIS_WIDTH, recording: rr.RecordingStream | None = None,
                     entity: str = "world/markers") -> None:
    """Log ACRONYM-style fork markers (:func:`meshgrasp.gripper.parallel_jaw.fork_marker`) at
    object-from-gripper-base ``poses``: one ``LineStrips3D`` batch, 2 strips per pose
    (the stem, and the crossbar with both fingers as one U), static.

    Parameters
    ----------
    poses : (n, 4, 4) float64
        Object-from-gripper-base transforms (``Grasps.poses``, ``grasps/transforms``).
    gripper : ParallelJawGripper
    colors : (n, 4) uint8, optional
        One RGBA colour per pose.
    width : float
        Line width, UI points.
    recording : rr.RecordingStream, optional
    entity : str

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import rerun as rr
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.viz import log_fork_markers, open_recording
    >>> poses = np.stack([np.eye(4), np.eye(4)])
    >>> poses[1, :3, 3] = (0.0, 0.1, 0.0)  # a second fork 10 cm along y
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "forks.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_fork_markers(poses, ParallelJawGripper(), recording=rec)
    ...     store = rr.chunk.RrdReader(path).stream().collect()
    ...     (chunk,) = [c for c in store.stream() if str(c.entity_path) == "/world/markers"]
    ...     strips = chunk.to_record_batch().column("LineStrips3D:strips").to_pylist()[0]
    >>> len(strips)  # two strips per pose: the stem, and the fingers with the crossbar
    4
    """
    rerun = rerun_sdk()
    rec = stream(recording)
    p = as_float_array("poses", poses, ndim=(3,))
    if p.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (n, 4, 4), got {p.shape}")
    seg = fork_marker(gripper)
    stem = seg[0]
    fork = np.stack([seg[2, 1], seg[2, 0], seg[3, 0], seg[3, 1]])  # finger, bar, finger
    local = [stem, fork]
    strips = [np.einsum("nij,kj->nki", p[:, :3, :3], pts) + p[:, None, :3, 3] for pts in local]
    flat = [s for i in range(len(p)) for s in (strips[0][i], strips[1][i])]
    kwargs: dict[str, Any] = {"radii": rerun.Radius.ui_points(width)}
    if colors is not None:
        kwargs["colors"] = np.repeat(np.asarray(colors, dtype=np.uint8), 2, axis=0)
    rec.log(entity, rerun.LineStrips3D(flat, **kwargs), static=True)


def log_selected_contacts(rerun: Any, rec: Any, base: str, index: list[Any],
                           contacts: np.ndarray, normals: np.ndarray, *,
                           friction: float | None, length: float) -> None:
    """Grasp i's k contacts, normals and cones as row i of columns on the grasp timeline.

    Examples
    --------
    Used by the writers of jaw grasps and contact sets; ``rerun`` is the module and ``rec``
    a stream:

    >>> import numpy as np
    >>> import rerun as rr
    >>> from meshgrasp.viz import open_recording
    >>> from meshgrasp.viz.writers import log_selected_contacts
    >>> contacts = np.array([[[0.025, 0.0, 0.0], [-0.025, 0.0, 0.0]]])  # one grasp, 2 contacts
    >>> with open_recording() as rec:  # in memory
    ...     log_selected_contacts(rr, rec, "world/selected_contacts",
    ...                           [rr.TimeColumn("grasp", sequence=[0])], contacts,
    ...                           -contacts / 0.025, friction=0.5, length=0.02)
    """
    count, k = contacts.shape[:2]
    p = contacts.reshape(-1, 3)
    n = normals.reshape(-1, 3)
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    per_row = np.full(count, k)
    rec.send_columns(f"{base}/points", indexes=index,
                     columns=rerun.Points3D.columns(positions=p).partition(per_row))
    rec.log(f"{base}/points", rerun.Points3D.from_fields(radii=0.1 * length,
                                                         colors=CONTACT_COLOR), static=True)
    rec.send_columns(f"{base}/normals", indexes=index,
                     columns=rerun.Arrows3D.columns(origins=p - length * n,
                                                    vectors=length * n).partition(per_row))
    rec.log(f"{base}/normals", rerun.Arrows3D.from_fields(colors=CONTACT_COLOR,
                                                          radii=0.03 * length), static=True)
    if friction is not None:
        vertices, triangles = cone_meshes(p, n, friction, length)
        per_v, per_t = k * (len(vertices) // len(p)), k * (len(triangles) // len(p))
        # Triangle indices are per row: row i indexes its own vertices from 0.
        local = triangles.reshape(count, per_t, 3) - (np.arange(count) * per_v)[:, None, None]
        cols = [*rerun.Mesh3D.columns(vertex_positions=vertices).partition(
                    np.full(count, per_v)),
                *rerun.Mesh3D.columns(triangle_indices=local.reshape(-1, 3).astype(
                    np.uint32)).partition(np.full(count, per_t))]
        rec.send_columns(f"{base}/cones", indexes=index, columns=cols)
        rec.log(f"{base}/cones", rerun.Mesh3D.from_fields(albedo_factor=CONE_COLOR),
                static=True)


def log_legend(scale: ColorScale, *, recording: rr.RecordingStream | None = None,
               entity: str = "legend", static: bool = True) -> None:
    """Log a colour scale's legend: its colour bar as an image (``legend/bar``), the range
    at its ends and the red meaning as labels (``legend/labels``), and the one-line text
    (``legend/text``, a TextDocument), static unless ``static=False`` (then at the
    recording's current time, e.g. one object of a dataset).

    Parameters
    ----------
    scale : ColorScale
    recording : rr.RecordingStream, optional
    entity : str
    static : bool

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.viz import color_scale, entity_paths, log_legend, open_recording
    >>> scale = color_scale("epsilon", epsilon=[0.0, 0.02, 0.04],
    ...                     force_closure=[False, True, True])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "legend.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_legend(scale, recording=rec)
    ...     found = entity_paths(path, "/legend")
    >>> found
    ['/legend/bar', '/legend/labels', '/legend/text']
    """
    rerun = rerun_sdk()
    rec = stream(recording)
    bar = scale.colorbar(*LEGEND_BAR)
    h, w = bar.shape[:2]
    rec.log(f"{entity}/bar", rerun.Image(bar), static=static)
    below, above = h * 1.9, -h * 0.9
    if scale.binary:
        labels, xy = ["yes", scale.red_meaning or "no"], [(w * 0.25, below), (w * 0.75, below)]
    else:
        top = w * (7 / 8 if scale.red_meaning else 1.0)
        labels, xy = [f"{scale.lo:.3g}", f"{scale.hi:.3g}"], [(0.0, below), (top, below)]
        if scale.red_meaning:  # above the red end, clear of the range's labels
            labels.append("red")  # what red means: the panel's title and legend/text
            xy.append((w * 15 / 16, above))
    rec.log(f"{entity}/labels",
            rerun.Points2D(np.asarray(xy, dtype=np.float64), radii=0.5,
                           colors=[(230, 230, 230)], labels=labels, show_labels=True),
            static=static)
    rec.log(f"{entity}/text", rerun.TextDocument(scale.legend()), static=static)
