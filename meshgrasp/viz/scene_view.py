"""A tabletop scene in rerun: the table, the posed objects, grasps coloured by their label,
and each camera with its frustum, depth image, segmentation and point cloud.

Entities (all static):

- ``world``: the world frame (``+z`` up) and the segmentation's annotation context
  (:func:`segmentation_context`: the background, the table, the objects by name).
- ``world/support``: the table's mesh; ``world/objects/obj_NNN``: each object's pose
  (``Transform3D``) with its mesh at ``.../mesh``.
- ``world/grasps``: fork markers at the world-from-gripper-base poses, their fingers
  closed to each grasp's width (through its contacts, as the object view draws them;
  :func:`meshgrasp.viz.geometry.fork_points`) or, without widths, the open hand's
  (:func:`meshgrasp.viz.writers.log_fork_markers`), green where the label holds and red
  where it fails (boolean labels), or along viridis (numeric labels).
- ``world/cameras/cam_NNN``: the camera's pose (OpenCV axes, ``Transform3D``);
  ``.../image``: its ``Pinhole`` (the frustum); ``.../image/depth`` its ``DepthImage``
  (metres) and ``.../image/segmentation`` its ``SegmentationImage`` (half see-through
  over the depth in the camera's panel);
  ``.../points``: its point cloud (``pc_cam``, camera frame) as ``Points3D`` coloured by
  the instance each point sees.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int
from meshgrasp.frames import check_poses
from meshgrasp.scene.render import BACKGROUND_ID, FIRST_OBJECT_ID, SUPPORT_ID, View
from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    FAILURE_COLOR,
    OBJECT_COLOR,
    PART_PALETTE,
    SUCCESS_COLOR,
    colormap,
)
from meshgrasp.viz.geometry import bounding_sphere, fork_points, fork_strips, posed
from meshgrasp.viz.recording import rerun_sdk, stream
from meshgrasp.viz.scene import EYE_DIRECTION, EYE_DISTANCE, time_panel
from meshgrasp.viz.writers import log_fork_markers, log_world, mesh3d

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb
    import trimesh

__all__ = ["log_scene", "log_scene_file", "is_scene_file", "scene_blueprint",
           "segmentation_context", "label_colors", "SUPPORT_COLOR", "MAX_POINTS",
           "SEGMENTATION_OPACITY"]

logger = logging.getLogger(__name__)

#: The table's colour.
SUPPORT_COLOR = (170, 150, 120, 255)
#: Instance colours of the objects in segmentations and point clouds: the part palette
#: without its green, which marks a grasp that holds.
INSTANCE_PALETTE = np.delete(PART_PALETTE, 2, axis=0)
#: Most points drawn of one view's point cloud (every k-th point, row-major).
MAX_POINTS = 50_000
#: Opacity of the segmentation over the depth image in a camera's panel.
SEGMENTATION_OPACITY = 0.5
#: Radius of a drawn point, UI points.
POINT_RADIUS = 1.5


def segmentation_context(num_objects: int, names: Sequence[str] | None = None) -> Any:
    """The ``AnnotationContext`` of a scene's segmentation ids: 0 background (black),
    1 table, ``2 + i`` object ``i`` (its name, an instance colour).

    Examples
    --------
    >>> from meshgrasp.viz.scene_view import segmentation_context
    >>> type(segmentation_context(2, ["mug", "box"])).__name__
    'AnnotationContext'
    """
    num_objects = check_int("num_objects", num_objects, minimum=0)
    if names is not None and len(names) != num_objects:
        raise ValueError(f"names must give one name per object: {num_objects} objects, "
                         f"{len(names)} names")
    rerun = rerun_sdk()
    classes: list[tuple[int, str, tuple[int, ...]]] = [
        (BACKGROUND_ID, "background", (0, 0, 0)), (SUPPORT_ID, "table", SUPPORT_COLOR[:3])]
    for i in range(num_objects):
        name = names[i] if names is not None else f"object {i}"
        rgb = INSTANCE_PALETTE[i % len(INSTANCE_PALETTE)]
        classes.append((FIRST_OBJECT_ID + i, str(name), tuple(int(c) for c in rgb)))
    return rerun.AnnotationContext([rerun.AnnotationInfo(id=i, label=label, color=color)
                                    for i, label, color in classes])


def label_colors(labels: Any) -> np.ndarray:
    """``(n, 4)`` uint8 RGBA of grasp labels: boolean labels green (holds) and red
    (fails); numeric ones along viridis over their range (NaN grey).

    Examples
    --------
    >>> from meshgrasp.viz.scene_view import label_colors
    >>> label_colors([True, False]).tolist()
    [[44, 160, 44, 255], [214, 39, 40, 255]]
    """
    arr = np.asarray(labels)
    if arr.ndim != 1:
        raise ValueError(f"labels must be a (n,) array, got shape {arr.shape}")
    if arr.dtype == bool:
        return np.where(arr[:, None], np.array(SUCCESS_COLOR, np.uint8),
                        np.array(FAILURE_COLOR, np.uint8)).astype(np.uint8)
    values = np.asarray(arr, dtype=np.float64)
    finite = np.isfinite(values)
    out = np.tile(np.array([150, 150, 150, 255], np.uint8), (len(values), 1))
    if finite.any():
        lo, hi = float(values[finite].min()), float(values[finite].max())
        span = hi - lo if hi > lo else 1.0
        out[finite] = colormap((values[finite] - lo) / span)
    return out


def log_scene(support: trimesh.Trimesh | None, objects: Sequence[trimesh.Trimesh],
              object_poses: Any, *, views: Sequence[View] = (), grasps: Any = None,
              labels: Any = None, gripper: Any = None, widths: Any = None,
              names: Sequence[str] | None = None, max_points: int = MAX_POINTS,
              recording: rr.RecordingStream | None = None, blueprint: bool = True) -> None:
    """Log a scene and what its cameras see (module docstring for the entities).

    Parameters
    ----------
    support : trimesh.Trimesh or None
        The table, in the world frame (None: no table).
    objects : sequence of trimesh.Trimesh
        Each object's mesh in its own frame.
    object_poses : (k, 4, 4) array_like
        World-from-object rigid transforms, metres.
    views : sequence of View
        Rendered views (:func:`meshgrasp.scene.render.render_view`).
    grasps : (n, 4, 4) array_like, optional
        World-from-gripper-base poses of the scene's grasps (drawn with ``gripper``).
    labels : (n,) bool or float, optional
        Each grasp's label (default: every grasp green).
    gripper : ParallelJawGripper, optional
        Required with ``grasps``.
    widths : (n,) array_like, metres, optional
        Each grasp's opening: its fork's fingers are drawn closed to it (clipped to the
        gripper's range). None: every fork fully open.
    names : sequence of str, optional
        The objects' names (segmentation labels).
    max_points : int
        Most points drawn per view (a deterministic stride through the cloud).
    recording : rerun.RecordingStream, optional
    blueprint : bool
        Send :func:`scene_blueprint` (made the default and active one).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np, rerun as rr, trimesh
    >>> from meshgrasp.scene.camera import Intrinsics, hemisphere_cameras
    >>> from meshgrasp.scene.render import RenderScene, render_views
    >>> from meshgrasp.viz import open_recording
    >>> from meshgrasp.viz.scene_view import log_scene
    >>> table = trimesh.creation.box(extents=(0.6, 0.6, 0.02))
    >>> _ = table.apply_translation((0, 0, -0.01))
    >>> box = trimesh.creation.box(extents=(0.05, 0.05, 0.1))
    >>> poses = np.eye(4)[None].copy(); poses[0, 2, 3] = 0.05
    >>> scene = RenderScene([table, box], [1, 2], [np.eye(4), poses[0]])
    >>> cameras = hemisphere_cameras(2, intrinsics=Intrinsics.from_fov(64, 48), rng=0)
    >>> views = render_views(scene, cameras)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "scene.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_scene(table, [box], poses, views=views, recording=rec)
    ...     chunks = rr.chunk.RrdReader(path).stream().collect().stream()
    ...     paths = {str(c.entity_path) for c in chunks}
    >>> sorted(p for p in paths if p.startswith("/world/cameras/cam_000"))
    ... # doctest: +NORMALIZE_WHITESPACE
    ['/world/cameras/cam_000', '/world/cameras/cam_000/image',
     '/world/cameras/cam_000/image/depth', '/world/cameras/cam_000/image/segmentation',
     '/world/cameras/cam_000/points']
    """
    import trimesh

    rerun = rerun_sdk()
    rec = stream(recording)
    objects = list(objects)
    poses = check_poses(object_poses, "object_poses") if len(objects) else np.zeros((0, 4, 4))
    if len(poses) != len(objects):
        raise ValueError(f"object_poses must give one pose per object: {len(objects)} "
                         f"objects, {len(poses)} poses")
    for i, mesh in enumerate(objects):
        if not isinstance(mesh, trimesh.Trimesh):
            raise ValueError(f"objects[{i}] must be a trimesh.Trimesh, got "
                             f"{type(mesh).__name__}")
    if support is not None and not isinstance(support, trimesh.Trimesh):
        raise ValueError(f"support must be a trimesh.Trimesh or None, got "
                         f"{type(support).__name__}")
    views = list(views)
    for i, view in enumerate(views):
        if not isinstance(view, View):
            raise ValueError(f"views[{i}] must be a View, got {type(view).__name__}")
    max_points = check_int("max_points", max_points, minimum=0)
    grasp_poses = None
    if grasps is not None:
        if gripper is None:
            raise ValueError("gripper is required to draw grasps")
        grasp_poses = check_poses(grasps, "grasps")
        if labels is not None and np.shape(labels) != (len(grasp_poses),):
            raise ValueError(f"labels must give one label per grasp: {len(grasp_poses)} "
                             f"grasps, labels of shape {np.shape(labels)}")
        if widths is not None:
            widths = as_float_array("widths", widths, ndim=(1,))
            if widths.shape != (len(grasp_poses),):
                raise ValueError(f"widths must give one width per grasp: "
                                 f"{len(grasp_poses)} grasps, widths of shape "
                                 f"{widths.shape}")
    context = segmentation_context(len(objects), names)

    if blueprint:
        center, radius = _frame(support, objects, poses)
        rec.send_blueprint(scene_blueprint(len(views), center, radius),
                           make_active=True, make_default=True)
    log_world(recording=rec)
    rec.log("world", context, static=True)
    if support is not None:
        rec.log("world/support", mesh3d(rerun, support, SUPPORT_COLOR), static=True)
    for i, (mesh, pose) in enumerate(zip(objects, poses, strict=True)):
        path = f"world/objects/obj_{i:03d}"
        rec.log(path, rerun.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]),
                static=True)
        rec.log(f"{path}/mesh", mesh3d(rerun, mesh, OBJECT_COLOR), static=True)
    if grasp_poses is not None and len(grasp_poses):
        colors = label_colors(np.ones(len(grasp_poses), dtype=bool) if labels is None
                              else labels)
        if widths is None:
            log_fork_markers(grasp_poses, gripper, colors=colors, recording=rec,
                             entity="world/grasps")
        else:
            stems, forks = fork_points(gripper, widths)
            strips = fork_strips(posed(grasp_poses, stems), posed(grasp_poses, forks))
            rec.log("world/grasps", rerun.LineStrips3D(
                strips, colors=np.repeat(colors, 2, axis=0),
                radii=rerun.Radius.ui_points(AXIS_WIDTH)), static=True)
    for k, view in enumerate(views):
        _log_view(rerun, rec, f"world/cameras/cam_{k:03d}", view, max_points)


def log_scene_file(path: str | os.PathLike, *, mesh_root: str | os.PathLike | None = None,
                   max_points: int = MAX_POINTS, recording: rr.RecordingStream | None = None,
                   blueprint: bool = True) -> dict[str, int]:
    """:func:`log_scene` of a scene file (``scenes/NNNNNN.h5`` of ``meshgrasp scene``,
    :func:`meshgrasp.scene.files.read_scene_h5`): its support, its objects (their meshes
    found as :func:`meshgrasp.dataset.resolve_mesh` finds a grasp file's, loaded at their
    stored scale), its kept grasps coloured by their success label and closed to their
    widths, and its views.

    Returns
    -------
    dict
        ``{"objects", "grasps", "views"}``: how many of each were logged.

    Raises
    ------
    FileNotFoundError
        No such file, or an object's mesh is not found (pass ``mesh_root``).
    ValueError
        Not a scene file.
    """
    from meshgrasp.dataset import resolve_mesh
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.scene.files import read_scene_h5

    stored = read_scene_h5(path)
    scene = stored.scene
    root = mesh_root if mesh_root is not None else stored.mesh_root  # as the run stored it
    meshes = [load_object(resolve_mesh(name, path, mesh_root=root),
                          scale=float(scale)).mesh
              for name, scale in zip(stored.files, stored.scales, strict=True)]
    grasps = stored.grasps
    gripper = ParallelJawGripper.from_dict(stored.gripper) if len(grasps.poses) else None
    log_scene(scene.support.mesh(), meshes, scene.transforms, views=stored.views,
              grasps=grasps.poses if gripper is not None else None,
              labels=np.asarray(grasps.success, dtype=bool), gripper=gripper,
              widths=grasps.widths if gripper is not None else None,
              names=list(scene.keys), max_points=max_points, recording=recording,
              blueprint=blueprint)
    return {"objects": len(meshes), "grasps": len(grasps.poses), "views": len(stored.views)}


def is_scene_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` is an HDF5 scene file (:func:`meshgrasp.scene.files.write_scene_h5`:
    its ``support``, ``objects`` and ``views`` groups), not a grasp file."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return all(key in f for key in ("support", "objects", "views"))
    except OSError:
        return False


def _log_view(rerun: Any, rec: Any, path: str, view: View, max_points: int) -> None:
    camera = view.camera
    intrinsics = camera.intrinsics
    rec.log(path, rerun.Transform3D(translation=camera.pose[:3, 3],
                                    mat3x3=camera.pose[:3, :3]), static=True)
    rec.log(f"{path}/image", rerun.Pinhole(image_from_camera=intrinsics.matrix,
                                           resolution=[intrinsics.width, intrinsics.height],
                                           camera_xyz=rerun.ViewCoordinates.RDF,
                                           image_plane_distance=0.1), static=True)
    rec.log(f"{path}/image/depth", rerun.DepthImage(view.depth, meter=1.0), static=True)
    rec.log(f"{path}/image/segmentation",
            rerun.SegmentationImage(view.segmentation, opacity=SEGMENTATION_OPACITY),
            static=True)
    points = view.points()
    ids = view.point_ids()
    if len(points) > max_points:
        pick = np.linspace(0, len(points) - 1, max_points).astype(np.int64)
        points, ids = points[pick], ids[pick]
    rec.log(f"{path}/points", rerun.Points3D(points, class_ids=ids,
                                             radii=rerun.Radius.ui_points(POINT_RADIUS)),
            static=True)


def _frame(support: trimesh.Trimesh | None, objects: Sequence[trimesh.Trimesh],
           poses: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius of the sphere the 3D view frames: the objects (and the table
    when there are none)."""
    points = [np.asarray(m.vertices) @ p[:3, :3].T + p[:3, 3]
              for m, p in zip(objects, poses, strict=True)]
    if not points and support is not None:
        points = [np.asarray(support.vertices)]
    if not points:
        return np.zeros(3), 1.0
    center, radius = bounding_sphere(np.concatenate(points))
    return center, max(radius, 1e-3)


def scene_blueprint(num_views: int, center: Any = None, radius: float | None = None
                    ) -> rrb.Blueprint:
    """The scene's layout: the 3D world (cameras as frustums; their images are not drawn
    into it) and, beside it, one tab per camera with its depth and segmentation.

    Examples
    --------
    >>> from meshgrasp.viz.scene_view import scene_blueprint
    >>> type(scene_blueprint(2, (0.0, 0.0, 0.0), 0.3)).__name__
    'Blueprint'
    """
    import rerun.blueprint as rrb

    num_views = check_int("num_views", num_views, minimum=0)
    eye = None
    if center is not None and radius is not None:
        c = as_float_array("center", center, ndim=[1], last=[3])
        eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital,
                                position=c + 1.4 * EYE_DISTANCE * float(radius)
                                * EYE_DIRECTION / np.linalg.norm(EYE_DIRECTION),
                                look_target=c, eye_up=(0.0, 0.0, 1.0))
    hidden = [f"- world/cameras/cam_{k:03d}/image/{image}" for k in range(num_views)
              for image in ("depth", "segmentation")]
    view3d = rrb.Spatial3DView(origin="world", name="scene", eye_controls=eye,
                               contents=["+ world/**", *hidden])
    if num_views == 0:
        layout: Any = view3d
    else:
        tabs = [rrb.Spatial2DView(origin=f"world/cameras/cam_{k:03d}/image",
                                  name=f"camera {k}") for k in range(num_views)]
        layout = rrb.Horizontal(view3d, rrb.Tabs(*tabs), column_shares=[3, 2])
    return rrb.Blueprint(layout, rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         time_panel(rrb, "log_time"))
