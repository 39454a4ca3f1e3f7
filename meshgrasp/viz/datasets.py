"""A whole dataset in one recording: an ``object`` timeline that steps through its objects.

At step ``i`` of the ``object`` timeline the 3D view holds object i's mesh and its drawn
grasps (forks, or linked contacts for contact sets) coloured by one metric over all of that
object's grasps; the plot holds per-object scores (grasps, force-closure fraction, best
epsilon) over the whole timeline, and the summary names the object and its legend.

Each object is drawn under ``world/scene`` with a transform that centres it and scales its
bounding sphere (object and forks) to radius 1, so that one default camera frames every
object, small or large (hover shows the object's own metres).

Entity layout::

    world/scene                   Transform3D per object: (x - centre) / radius
    world/scene/object/mesh       the object's mesh
    world/scene/grasps/forks      its drawn forks (jaw grasps)
    world/scene/grasps/contacts   their contacts
    world/scene/contact_sets/...  points and links (contact sets)
    legend/bar, legend/labels     the object's colour bar and its range (per object)
    scores/...                    grasps, force closure (fraction), best epsilon
    summary                       the object's key, counts and legend
"""

from __future__ import annotations

import dataclasses
import logging
import os
import pathlib
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_int
from meshgrasp.dataset import list_grasp_files, resolve_mesh
from meshgrasp.formats.graspfile import read_grasp_file, read_qualities
from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.viz.colors import (
    FORK_WIDTH,
    LINK_WIDTH,
    OBJECT_COLOR,
    STEM_WIDTH,
    crowd_alpha,
)
from meshgrasp.viz.geometry import (
    bounding_sphere,
    drawn_indices,
    fork_points,
    fork_strips,
    links_per_set,
    posed,
    set_links,
)
from meshgrasp.viz.recording import rerun_sdk, stream
from meshgrasp.viz.scales import ColorScale, best_first_order, color_scale
from meshgrasp.viz.scene import EYE_DIRECTION, EYE_DISTANCE, legend_view, time_panel
from meshgrasp.viz.writers import log_legend

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb
    import trimesh

__all__ = ["OBJECT_TIMELINE", "DatasetObject", "find_mesh", "gripper_of", "read_object",
           "dataset_objects", "no_objects_error", "log_dataset", "dataset_blueprint"]

logger = logging.getLogger(__name__)

#: The timeline along which a dataset's objects are stepped, in key order.
OBJECT_TIMELINE = "object"


@dataclasses.dataclass(frozen=True, eq=False)
class DatasetObject:
    """One object of a dataset, read for drawing (:func:`read_object`; its example reads
    one).

    Attributes
    ----------
    key : str
    mesh : trimesh.Trimesh
        In metres (the stored scale applied).
    grasps : Grasps or ContactSets
        Sorted best first.
    gripper : ParallelJawGripper or None
    scale : ColorScale
        The colour metric over all of its grasps, in the order of ``grasps``.
    """

    key: str
    mesh: trimesh.Trimesh
    grasps: Grasps | ContactSets
    gripper: ParallelJawGripper | None
    scale: ColorScale


def find_mesh(stored: str, grasp_file: str | os.PathLike,
              override: str | os.PathLike | None = None, *,
              mesh_root: str | os.PathLike | None = None) -> pathlib.Path:
    """The mesh of a grasp file: ``override`` when given, else its stored path resolved by
    :func:`meshgrasp.dataset.resolve_mesh` (its search order, its error).

    Raises
    ------
    FileNotFoundError
        When no candidate is a file (the message names them and says to pass the mesh).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.viz.datasets import find_mesh
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     (root / "box.obj").touch()
    ...     found = find_mesh("box.obj", root / "box.h5")  # beside the grasp file
    ...     same = found == root / "box.obj"
    >>> same
    True
    """
    if override is not None:
        return pathlib.Path(override)
    return resolve_mesh(stored, grasp_file, mesh_root=mesh_root)


def gripper_of(stored: dict[str, Any]) -> ParallelJawGripper | None:
    """The gripper stored in a grasp file (``GraspFile.gripper``), None for contact sets.

    Examples
    --------
    >>> from meshgrasp.viz.datasets import gripper_of
    >>> gripper_of({"type": "none"}) is None  # contact sets
    True
    >>> gripper_of({"type": "parallel_jaw", "max_width": 0.085, "tcp_offset": 0.13}).max_width
    0.085
    """
    if stored.get("type") == "none":
        return None
    geometry = stored.get("geometry") or {}
    if geometry:
        return ParallelJawGripper.from_dict(geometry)
    return ParallelJawGripper(max_width=stored.get("max_width", ParallelJawGripper.max_width),
                              tcp_offset=stored.get("tcp_offset", 0.0))


def read_object(key: str, path: str | os.PathLike, *, color_by: str = "epsilon",
                mesh: str | os.PathLike | None = None,
                mesh_root: str | os.PathLike | None = None) -> DatasetObject:
    """Read one dataset object for drawing: its grasps, gripper, mesh and colour scale.

    The mesh is read with trimesh as stored (no repair, no convex decomposition: fast),
    scaled to metres by the file's ``object/scale``.

    Examples
    --------
    >>> import tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.viz.datasets import dataset_objects, read_object
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     data = example_dataset(tmp, count=10)
    ...     (key, path), = dataset_objects(data)
    ...     obj = read_object(key, path)
    ...     binary = read_object(key, path, color_by="force_closure").scale.binary
    >>> obj.key, len(obj.grasps), obj.scale.name, obj.gripper.max_width, binary
    ('box', 10, 'epsilon', 0.08, True)
    >>> bool((obj.grasps.epsilon[:-1] >= obj.grasps.epsilon[1:]).all())  # best first
    True
    >>> obj.mesh.extents.round(3).tolist()  # metres
    [0.05, 0.04, 0.1]
    """
    import trimesh

    gf = read_grasp_file(path)
    order = best_first_order(gf.grasps.epsilon)
    grasps = gf.grasps[order]
    metrics, sources = ({}, {}) if color_by in ("epsilon", "force_closure") else \
        read_qualities(path)
    scale = color_scale(color_by, epsilon=gf.grasps.epsilon,
                        force_closure=gf.grasps.force_closure, metrics=metrics,
                        sources=sources).take(order)
    mesh_path = pathlib.Path(mesh) if mesh is not None else resolve_mesh(
        gf.object_info.get("file", ""), path, mesh_root=mesh_root)
    m = trimesh.load(mesh_path, force="mesh", process=False)
    if not isinstance(m, trimesh.Trimesh):
        raise ValueError(f"object {key}: {mesh_path} holds no triangle mesh")
    m.apply_scale(float(gf.object_info.get("scale", 1.0)))
    return DatasetObject(key, m, grasps, gripper_of(gf.gripper), scale)


def dataset_objects(folder: str | os.PathLike) -> list[tuple[str, pathlib.Path]]:
    """``(key, grasp file)`` of every finished object of a dataset folder, in key order;
    a folder without a manifest, of grasp files copied together, gives its ``.h5`` files:
    :func:`meshgrasp.dataset.list_grasp_files` (its rules).

    Examples
    --------
    >>> import tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.viz.datasets import dataset_objects
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     boxes = {"tall": (0.05, 0.04, 0.1), "flat": (0.05, 0.04, 0.03)}
    ...     data = example_dataset(tmp, boxes=boxes)
    ...     found = [(key, path.name) for key, path in dataset_objects(data)]
    >>> found
    [('flat', 'flat.h5'), ('tall', 'tall.h5')]
    """
    return list_grasp_files(folder)


def no_objects_error(folder: str | os.PathLike) -> ValueError:
    """The error for a SOURCE folder without a finished object's grasp file; a folder that
    is no dataset (no ``manifest.json``: a folder of meshes, say) is told how to make one.

    Examples
    --------
    >>> from meshgrasp.viz.datasets import no_objects_error
    >>> str(no_objects_error("meshes"))  # doctest: +ELLIPSIS
    'source: meshes has no finished objects: ... meshgrasp generate meshes --out DIR, ...'
    """
    if (pathlib.Path(folder) / "manifest.json").is_file():
        return ValueError(f"source: the dataset {folder} has no finished objects")
    return ValueError(f"source: {folder} has no finished objects: it holds no manifest.json "
                      f"and no grasp files (a folder of meshes? make a dataset of them with "
                      f"meshgrasp generate {folder} --out DIR, or view one mesh)")


def _drawn_points(obj: DatasetObject, pick: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Strips to draw (forks, or set links), the points to frame, and the contacts."""
    g = obj.grasps
    contacts = np.asarray(g.contacts, dtype=np.float64)[pick]
    if isinstance(g, Grasps) and obj.gripper is not None:
        p = np.asarray(g.poses, dtype=np.float64)[pick]
        stems, forks = fork_points(obj.gripper, g.widths[pick])
        s, f = posed(p, stems), posed(p, forks)
        strips = fork_strips(s, f)
        frame = np.concatenate([s.reshape(-1, 3), f.reshape(-1, 3)])
    else:
        strips = set_links(contacts)
        frame = contacts.reshape(-1, 3)
    return strips, frame, contacts


def log_dataset(folder: str | os.PathLike, *, max_grasps: int | None = 50, best: bool = False,
                color_by: str = "epsilon", recording: rr.RecordingStream | None = None,
                blueprint: bool = True, mesh_root: str | os.PathLike | None = None
                ) -> dict[str, Any]:
    """Log every object of a dataset on the ``object`` timeline (see the module docstring).

    An object that cannot be read (a missing mesh, a broken file) is skipped with a
    warning and listed in the result; the others are logged.

    Parameters
    ----------
    folder : path-like
        A dataset folder written by :func:`meshgrasp.generate`.
    max_grasps : int, optional
        Grasps drawn per object (all when None): spread over its ranking unless ``best``.
    best : bool
        Draw each object's best ``max_grasps``.
    color_by : str
        The colour metric (:func:`~meshgrasp.viz.scales.color_scale`), over each object's
        grasps.
    recording : rerun.RecordingStream, optional
    blueprint : bool
        Send :func:`dataset_blueprint`.
    mesh_root : path-like, optional
        The folder the files' object paths are relative to, when the dataset's own mesh
        roots do not resolve here (a dataset moved without its meshes).

    Returns
    -------
    dict
        ``objects`` (logged), ``skipped`` (list of ``(key, error)``), ``seconds`` (total)
        and ``seconds_per_object``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.viz import entity_paths, open_recording
    >>> from meshgrasp.viz.datasets import log_dataset
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     data = example_dataset(root / "data", count=10)
    ...     with open_recording(save=root / "data.rrd") as rec:
    ...         done = log_dataset(data, recording=rec)
    ...     paths = set(entity_paths(root / "data.rrd"))
    >>> done["objects"], done["skipped"]
    (1, [])
    >>> {"/world/scene/object/mesh", "/world/scene/grasps/forks", "/summary"} <= paths
    True
    """
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    rerun = rerun_sdk()
    rec = stream(recording)
    t0 = time.perf_counter()
    entries = dataset_objects(folder)
    if not entries:
        raise no_objects_error(folder)
    rec.log("world", rerun.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("world/scene/contact_sets/links", rerun.LineStrips3D.from_fields(
        radii=rerun.Radius.ui_points(LINK_WIDTH)), static=True)
    steps, counts, fractions, bests = [], [], [], []
    skipped: list[tuple[str, str]] = []
    title = ""
    for i, (key, path) in enumerate(entries):
        try:
            obj = read_object(key, path, color_by=color_by, mesh_root=mesh_root)
        except (OSError, ValueError, KeyError) as exc:
            logger.warning("skipping %s: %s", key, exc)
            skipped.append((key, f"{type(exc).__name__}: {exc}"))
            continue
        rec.set_time(OBJECT_TIMELINE, sequence=i)
        _log_one(rerun, rec, obj, max_grasps=max_grasps, best=best)
        log_legend(obj.scale, recording=rec, static=False)
        title = title or obj.scale.title()
        g = obj.grasps
        n = len(g)
        steps.append(i)
        counts.append(n)
        fractions.append(float(np.mean(g.force_closure)) if n else 0.0)
        bests.append(float(np.max(g.epsilon)) if n else 0.0)
    rec.reset_time()
    if blueprint:
        rec.send_blueprint(dataset_blueprint(len(entries), legend=title), make_active=True,
                           make_default=True)
    if steps:
        index = [rerun.TimeColumn(OBJECT_TIMELINE, sequence=np.asarray(steps))]
        for name, values, color in (("grasps", counts, (150, 150, 150)),
                                    ("force_closure_fraction", fractions, (44, 160, 44)),
                                    ("best_epsilon", bests, (255, 190, 60))):
            rec.log(f"scores/{name}", rerun.SeriesLines(names=name, colors=color),
                    static=True)
            rec.send_columns(f"scores/{name}", indexes=index, columns=rerun.Scalars.columns(
                scalars=np.asarray(values, dtype=np.float64)))
    seconds = time.perf_counter() - t0
    return {"objects": len(steps), "skipped": skipped, "seconds": seconds,
            "seconds_per_object": seconds / max(len(entries), 1)}


def _log_one(rerun: Any, rec: Any, obj: DatasetObject, *, max_grasps: int | None,
             best: bool) -> None:
    """Object ``obj`` at the current ``object`` step (not static: the next one replaces
    it)."""
    g = obj.grasps
    pick = drawn_indices(len(g), max_grasps, best=best)
    strips, frame, contacts = _drawn_points(obj, pick)
    vertices = np.asarray(obj.mesh.vertices, dtype=np.float64)
    centre, radius = bounding_sphere(np.concatenate([vertices, frame]))
    radius = radius if radius > 0 else 1.0
    rec.log("world/scene", rerun.Transform3D(translation=-centre / radius,
                                             scale=1.0 / radius))
    rec.log("world/scene/object/mesh", rerun.Mesh3D(
        vertex_positions=vertices.astype(np.float32),
        triangle_indices=np.asarray(obj.mesh.faces, dtype=np.uint32),
        vertex_normals=np.asarray(obj.mesh.vertex_normals, dtype=np.float32),
        albedo_factor=OBJECT_COLOR))
    colors = obj.scale.colors()[pick]
    faded = colors.copy()
    faded[:, 3] = crowd_alpha(len(pick))
    k = contacts.shape[1] if contacts.ndim == 3 else 2
    point_radius = 0.01 * radius
    if isinstance(g, Grasps):
        rec.log("world/scene/grasps/forks", rerun.LineStrips3D(
            strips, colors=np.repeat(faded, 2, axis=0),
            radii=rerun.Radius.ui_points(np.tile([STEM_WIDTH, FORK_WIDTH], len(pick)))))
        rec.log("world/scene/grasps/contacts", rerun.Points3D(
            contacts.reshape(-1, 3), colors=np.repeat(colors, k, axis=0), radii=point_radius))
    else:
        rec.log("world/scene/contact_sets/links", rerun.LineStrips3D(
            strips, colors=np.repeat(faded, links_per_set(k), axis=0)))
        rec.log("world/scene/contact_sets/points", rerun.Points3D(
            contacts.reshape(-1, 3), colors=np.repeat(colors, k, axis=0), radii=point_radius))
    n = len(g)
    fc = int(np.sum(g.force_closure))
    drawn = len(pick)
    text = "\n".join([
        f"# {obj.key}", "",
        f"- grasps: {n}; force closure: {fc} ({100.0 * fc / n if n else 0.0:.1f} %)",
        f"- best epsilon: {float(np.max(g.epsilon)) if n else 0.0:.4g}",
        f"- drawn: {drawn}" + ("" if drawn == n else
                               (" best" if best else " spread over the ranking")),
        "", f"**Colour**: {obj.scale.legend()}."])
    rec.log("summary", rerun.TextDocument(text, media_type=rerun.MediaType.MARKDOWN))


def dataset_blueprint(num_objects: int, legend: str | None = None) -> rrb.Blueprint:
    """The dataset layout: the 3D view (every object scaled to the unit sphere); the
    legend (titled ``legend``; none when None), the summary and the per-object scores;
    the time panel on the ``object`` timeline.

    Examples
    --------
    >>> from meshgrasp.viz.datasets import dataset_blueprint
    >>> type(dataset_blueprint(3, legend="epsilon")).__name__
    'Blueprint'
    """
    import rerun.blueprint as rrb

    rerun = rerun_sdk()
    eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital,
                            position=EYE_DISTANCE * EYE_DIRECTION
                            / np.linalg.norm(EYE_DIRECTION),
                            look_target=(0.0, 0.0, 0.0), eye_up=(0.0, 0.0, 1.0))
    plot = rrb.TimeSeriesView(
        origin="scores", name="per object", contents=["scores/force_closure_fraction"],
        axis_x=rrb.TimeAxis(view_range=rerun.TimeRange(
            start=rerun.TimeRangeBoundary.absolute(seq=0),
            end=rerun.TimeRangeBoundary.absolute(seq=max(num_objects - 1, 1)))),
        axis_y=rrb.ScalarAxis(range=(0.0, 1.05)))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="dataset", eye_controls=eye),
            rrb.Vertical(*([legend_view(legend)] if legend else []),
                         rrb.TextDocumentView(origin="summary", name="object"), plot,
                         row_shares=[0.35, 1, 1] if legend else [1, 1]),
            column_shares=[3, 1]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        time_panel(rrb, OBJECT_TIMELINE))
