"""Scene files: Contact-GraspNet's ``scene_contacts`` archive and our HDF5 file.

Every scene is written twice, each file atomically (:mod:`meshgrasp._files`):

``scene_contacts/NNNNNN.npz`` (Contact-GraspNet's layout, its ``tools/create_table_top_scenes.py``
``save_scene_grasps``; its ``data.load_scene_contacts`` reads it with
``np.load(path, allow_pickle=False)``):

=========================  ===============================================================
``obj_paths``              (n,) str: each placed object's mesh, relative to the mesh root
``obj_transforms``         (n, 4, 4) float64: world-from-centred-mesh placements, as
                           Contact-GraspNet's renderer poses each mesh: loaded, scaled,
                           then moved by minus its vertex mean (``SceneRenderer.
                           _load_object``); ``objects/transforms @ translate(centre)``
                           with ``centre`` from :func:`mesh_centre`
``obj_scales``             (n,) float64: mesh units to metres
``grasp_transforms``       (m, 4, 4) float64: world-from-gripper-BASE poses of the kept
                           grasps (ACRONYM's frame, +z approach, x closing)
``scene_contact_points``   (m, 2, 3) float64: their two contacts, world frame, metres
``obj_grasp_idcs``         (n,) int64: end of each object's grasps (object i: rows
                           ``obj_grasp_idcs[i-1]:obj_grasp_idcs[i]``)
``grasp_success``          (m,) bool: the success label of each kept grasp (ours)
``camera_poses``           (k, 4, 4) float64: the views' ``camera_pose`` (OpenGL axes, as
                           Contact-GraspNet stores beside ``pc_cam``; ours)
``K``                      (3, 3) float64: the intrinsic matrix (ours; absent without views)
=========================  ===============================================================

Contact-GraspNet keeps every grasp it stores as a positive; its training reads
``grasp_transforms`` and ``scene_contact_points`` only. Its world frame is ours
(:mod:`meshgrasp.scene.layout`: its 1.0 x 1.2 x 0.6 m table centred on the origin).

``scenes/NNNNNN.h5`` (ours; every entry a dataset):

===================================  ========================================================
``support/kind``, ``extents``,       str, (3,) float64, float: the support
``top``
``objects/keys``                     (n,) str: the placed objects' keys in the object set
``objects/files``, ``scales``,       as ``obj_paths``, ``obj_scales``; ``transforms``
``transforms``                       (n, 4, 4) world-from-object (the mesh's own frame,
                                     scaled: ACRONYM's scene convention)
``objects/skipped``                  int: objects drawn that found no free spot
``objects/success_source``           (n,) str: what each object's success label is
                                     (``analytic:force_closure``, ``mujoco:<protocol>``, ...)
``objects/mesh_root``                str: the folder ``objects/files`` are relative to
                                     (absolute; ``""`` when not given)
``grasps/transforms``, ``contacts``  as ``grasp_transforms``, ``scene_contact_points``
``grasps/widths``                    (m,) float64, metres
``grasps/object_index``              (m,) int64: scene object of each grasp (sorted)
``grasps/source_index``              (m,) int64: its row among its object's grasps
``grasps/obj_grasp_idcs``            (n,) int64
``grasps/qualities/success``         (m,) bool: the label (force closure, or physics)
``grasps/qualities/epsilon``         (m,) float64 (NaN where the source has none)
``grasps/removed/<reason>``          (n,) int64 per reason (``approach``, ``support``,
                                     ``objects``): grasps removed on each object
``views/poses``                      (k, 4, 4) float64: world-from-camera, OpenCV axes
``views/camera_poses``               (k, 4, 4) float64: the same, OpenGL axes
``views/K``                          (3, 3) float64; ``views/image_size``: (2,) (w, h)
``views/depth``                      (k, h, w) float32 z-depth, metres, 0: nothing seen
``views/segmentation``               (k, h, w) uint16 instance ids (0 background, 1 the
                                     support, 2 + i object i: :mod:`meshgrasp.scene.render`)
``views/visible``                    (k, m, 2) bool: which contacts of the kept grasps
                                     each view sees (``visible.all(axis=2)``: both)
``views/noise``                      str: JSON list, each view's depth-noise parameters
                                     (null: exact depth)
``gripper/geometry``                 str: JSON of the gripper's ``to_dict()``
``meta/params``                      str: JSON of the scene's parameters (seed included)
``meta/meshgrasp_version``           str
===================================  ========================================================

``views/NNNNNN_VV.npz`` (only when asked: ``meshgrasp scene --view-files``): view VV of
scene NNNNNN in the layout of Contact-GraspNet's inference inputs (its
``data.load_available_input_data`` reads ``depth``, ``K`` and ``segmap``):

=================  ====================================================================
``depth``          (h, w) float32 z-depth, metres, 0: nothing seen
``K``              (3, 3) float64 intrinsic matrix
``segmap``         (h, w) uint16: object i is i + 1, the table and the background 0 (its
                   convention; ours is ``views/segmentation``)
``camera_pose``    (4, 4) float64 world-from-camera, OpenGL axes (its ``camera_pose``)
``pc_cam``         (p, 3) float32: the point cloud in the camera frame, OpenCV axes
=================  ====================================================================

Files written from the same inputs are byte-identical.

A view's point cloud in the camera frame (Contact-GraspNet's ``pc_cam``) is not stored: it
is the back-projection of its depth image, ``View.points()`` of the view
:func:`read_scene_h5` returns (:func:`meshgrasp.scene.camera.depth_to_points`), the same
bits as the renderer's. Stored, the four clouds of a scene make its file about 16 times
larger and take six times as long to compress as the depth and segmentation images.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import pathlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from meshgrasp import __version__
from meshgrasp._files import hdf5_image, open_hdf5, write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.scene.camera import Camera, Intrinsics, opengl_pose
from meshgrasp.scene.grasps import REASONS, SceneGrasps
from meshgrasp.scene.layout import Scene, Support
from meshgrasp.scene.render import FIRST_OBJECT_ID, View

__all__ = ["SceneFile", "write_scene_contacts", "write_scene_h5", "write_view_npz",
           "read_scene_h5", "mesh_centre", "CGN_KEYS"]

#: The keys Contact-GraspNet's loader and scene writer use.
CGN_KEYS = ("obj_paths", "obj_transforms", "obj_scales", "grasp_transforms",
            "scene_contact_points", "obj_grasp_idcs")


@dataclasses.dataclass(frozen=True, eq=False)
class SceneFile:
    """A scene as :func:`read_scene_h5` reads it back.

    Attributes
    ----------
    scene : Scene
    files : tuple of str
        Mesh file of each placed object, relative to the mesh root.
    scales : (n,) float64
    grasps : SceneGrasps
    views : tuple of meshgrasp.scene.render.View
        What each camera saw (its depth, segmentation, camera and noise parameters;
        ``View.points()`` gives its ``pc_cam``).
    visible : (k, m, 2) bool
        ``visible[v, g, j]``: view ``v`` sees contact ``j`` of grasp ``g``.
    gripper : dict
        The gripper's ``to_dict()``.
    params : dict
    sources : tuple of str
        What each placed object's success label is.
    mesh_root : pathlib.Path or None
        The folder ``files`` are relative to, as stored, when it exists here.
    """

    scene: Scene
    files: tuple[str, ...]
    scales: np.ndarray
    grasps: SceneGrasps
    views: tuple[Any, ...]
    visible: np.ndarray
    gripper: dict
    params: dict
    sources: tuple[str, ...] = ()
    mesh_root: pathlib.Path | None = None


def _strings(values: Sequence[str]) -> np.ndarray:
    """A numpy unicode array (np.load reads it with allow_pickle=False)."""
    return np.array([str(v) for v in values], dtype=np.str_).reshape(-1)


def _bytes(values: Sequence[str]) -> np.ndarray:
    """UTF-8 byte strings for h5py (fixed length; empty: a zero-length array)."""
    encoded = [str(v).encode("utf-8") for v in values]
    return np.array(encoded, dtype="S") if encoded else np.zeros(0, dtype="S1")


def _camera_poses(views: Sequence[Any]) -> np.ndarray:
    """(k, 4, 4): the views' world-from-camera poses, OpenCV axes."""
    if not views:
        return np.zeros((0, 4, 4))
    return np.stack([np.asarray(v.camera.pose, dtype=np.float64) for v in views])


def mesh_centre(path: str | os.PathLike, scale: float) -> np.ndarray:
    """The point Contact-GraspNet's renderer centres a mesh on: the vertex mean of the file
    as trimesh loads it (its ``SceneRenderer._load_object``), scaled.

    Parameters
    ----------
    path : path-like
        The mesh file.
    scale : float
        Mesh units to metres.

    Returns
    -------
    (3,) float64, metres, the mesh's frame
    """
    import trimesh

    mesh = trimesh.load(os.fspath(path), force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or not len(mesh.vertices):
        raise ValueError(f"mesh_centre: {path} holds no triangle mesh trimesh can load")
    return np.asarray(mesh.vertices, dtype=np.float64).mean(axis=0) * float(scale)


def write_scene_contacts(path: str | os.PathLike, scene: Scene, files: Sequence[str],
                         scales: Sequence[float], grasps: SceneGrasps,
                         views: Sequence[Any] = (), *, centres: Any) -> pathlib.Path:
    """Write Contact-GraspNet's ``scene_contacts`` archive of one scene (module docstring).

    Parameters
    ----------
    path : path-like
        The ``.npz`` file (its folder must exist).
    scene : Scene
    files : sequence of str
        Mesh file of each placed object, relative to the mesh root.
    scales : sequence of float
        Mesh units to metres of each placed object.
    grasps : SceneGrasps
        The kept grasps.
    views : sequence of meshgrasp.scene.render.View
        The scene's views (their camera poses and intrinsics are stored).
    centres : (n, 3) float, metres
        Each placed object's :func:`mesh_centre`, in its own frame: Contact-GraspNet's
        renderer places the mesh moved by minus it, so ``obj_transforms`` are
        ``scene.transforms`` moved by it.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    poses = _camera_poses(views)
    transforms = np.array(scene.transforms, dtype=np.float64).reshape(-1, 4, 4)
    shift = np.asarray(centres, dtype=np.float64)
    if shift.shape != (len(transforms), 3):
        raise ValueError(f"centres must have shape ({len(transforms)}, 3), one per placed "
                         f"object, got {shift.shape}")
    transforms[:, :3, 3] += np.einsum("nij,nj->ni", transforms[:, :3, :3], shift)
    arrays: dict[str, np.ndarray] = {
        "obj_paths": _strings(files),
        "obj_transforms": transforms,
        "obj_scales": np.asarray(scales, dtype=np.float64).reshape(-1),
        "grasp_transforms": grasps.poses.astype(np.float64),
        "scene_contact_points": grasps.contacts.astype(np.float64),
        "obj_grasp_idcs": grasps.ends,
        "grasp_success": grasps.success.astype(bool),
        "camera_poses": opengl_pose(poses) if len(poses) else poses,
    }
    if views:
        arrays["K"] = views[0].camera.intrinsics.matrix
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    return write_bytes(path, buffer.getvalue())


def write_view_npz(path: str | os.PathLike, view: Any) -> pathlib.Path:
    """Write one view in the layout of Contact-GraspNet's inference inputs (module
    docstring), atomically.

    Parameters
    ----------
    path : path-like
        The ``.npz`` file (its folder must exist).
    view : meshgrasp.scene.render.View

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    seg = np.asarray(view.segmentation)
    segmap = np.where(seg >= FIRST_OBJECT_ID, seg - (FIRST_OBJECT_ID - 1), 0).astype(np.uint16)
    arrays = {"depth": np.asarray(view.depth, dtype=np.float32),
              "K": view.camera.intrinsics.matrix, "segmap": segmap,
              "camera_pose": opengl_pose(view.camera.pose),
              "pc_cam": np.asarray(view.points(), dtype=np.float32).reshape(-1, 3)}
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    return write_bytes(path, buffer.getvalue())


def write_scene_h5(path: str | os.PathLike, scene: Scene, files: Sequence[str],
                   scales: Sequence[float], grasps: SceneGrasps, *,
                   views: Sequence[Any] = (), visible: Any = None,
                   gripper: dict | None = None, params: dict | None = None,
                   mesh_root: str | os.PathLike | None = None,
                   sources: Sequence[str] | None = None) -> pathlib.Path:
    """Write our HDF5 file of one scene (module docstring).

    Parameters
    ----------
    path, scene, files, scales, grasps, views
        As :func:`write_scene_contacts`.
    visible : (k, m, 2) bool, optional
        Which view sees which contact of the kept grasps (default: none).
    gripper : dict, optional
        The gripper's ``to_dict()``.
    params : dict, optional
        The scene's parameters (JSON-able).
    mesh_root : path-like, optional
        The folder ``files`` are relative to (stored absolute).
    sources : sequence of str, optional
        What each placed object's success label is (:attr:`ObjectGrasps.source
        <meshgrasp.scene.grasps.ObjectGrasps.source>`); default ``""`` each.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    k, m = len(views), len(grasps)
    seen = (np.zeros((k, m, 2), dtype=bool) if visible is None
            else np.asarray(visible, dtype=bool))
    if seen.shape != (k, m, 2):
        raise ValueError(f"visible must have shape ({k}, {m}, 2), got {seen.shape}")
    gz = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
    with hdf5_image() as (f, image):
        s = f.create_group("support")
        s["kind"] = scene.support.kind
        s["extents"] = np.asarray(scene.support.extents, dtype=np.float64)
        s["top"] = float(scene.support.top)
        o = f.create_group("objects")
        o["keys"] = _bytes(scene.keys)
        o["files"] = _bytes(files)
        o["scales"] = np.asarray(scales, dtype=np.float64).reshape(-1)
        o["transforms"] = np.asarray(scene.transforms, dtype=np.float64).reshape(-1, 4, 4)
        o["skipped"] = int(scene.skipped)
        o["mesh_root"] = "" if mesh_root is None else str(pathlib.Path(mesh_root).absolute())
        o["success_source"] = _bytes([""] * len(scene) if sources is None else sources)
        g = f.create_group("grasps")
        g["transforms"] = grasps.poses
        g["contacts"] = grasps.contacts
        g["widths"] = grasps.widths
        g["object_index"] = grasps.object_index
        g["source_index"] = grasps.source_index
        g["obj_grasp_idcs"] = grasps.ends
        g["qualities/success"] = grasps.success.astype(bool)
        g["qualities/epsilon"] = grasps.epsilon
        for reason in REASONS:
            g[f"removed/{reason}"] = grasps.removed[reason]
        v = f.create_group("views")
        poses = _camera_poses(views)
        v["poses"] = poses
        v["camera_poses"] = opengl_pose(poses) if k else poses
        v["visible"] = seen
        v["noise"] = json_dumps([view.noise for view in views])
        if views:
            intrinsics = views[0].camera.intrinsics
            v["K"] = intrinsics.matrix
            v["image_size"] = np.array([intrinsics.width, intrinsics.height], dtype=np.int64)
            h, w = intrinsics.shape
            v.create_dataset("depth", data=np.stack([x.depth for x in views]).astype(
                np.float32), chunks=(1, h, w), **gz)
            v.create_dataset("segmentation", data=np.stack(
                [x.segmentation for x in views]).astype(np.uint16), chunks=(1, h, w), **gz)
        f["gripper/geometry"] = json_dumps(gripper or {})
        f["meta/params"] = json_dumps(params or {})
        f["meta/meshgrasp_version"] = __version__
    return write_bytes(path, image.getvalue())


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def read_scene_h5(path: str | os.PathLike) -> SceneFile:
    """Read a scene written by :func:`write_scene_h5`.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    SceneFile

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not a scene file (not HDF5, or a key is missing), naming the file.
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"scene: no such file: {p}")
    with open_hdf5(p, prefix="scene: ") as f:
        try:
            return _read_open(f)
        except KeyError as exc:
            raise ValueError(f"scene: {p} is not a scene file (missing {exc})") from None


def _read_open(f: Any) -> SceneFile:
    s = f["support"]
    support = Support(_text(s["kind"][()]), tuple(s["extents"][()].tolist()))
    o = f["objects"]
    keys = tuple(_text(k) for k in o["keys"][()])
    g = f["grasps"]
    grasps = SceneGrasps(poses=g["transforms"][()], contacts=g["contacts"][()],
                         widths=g["widths"][()], success=g["qualities/success"][()],
                         epsilon=g["qualities/epsilon"][()],
                         object_index=g["object_index"][()],
                         source_index=g["source_index"][()],
                         removed={r: g[f"removed/{r}"][()] for r in REASONS})
    scene = Scene(support=support, keys=keys, objects=tuple(range(len(keys))),
                  transforms=o["transforms"][()], skipped=int(o["skipped"][()]))
    v = f["views"]
    views = []
    noise = json.loads(_text(v["noise"][()]))
    if "depth" in v:
        K = v["K"][()]
        w, h = (int(x) for x in v["image_size"][()])
        intrinsics = Intrinsics(w, h, float(K[0, 0]), float(K[1, 1]), float(K[0, 2]),
                                float(K[1, 2]))
        for i, pose in enumerate(v["poses"][()]):
            views.append(View(Camera(pose, intrinsics), v["depth"][i],
                              v["segmentation"][i], noise[i]))
    root = _text(o["mesh_root"][()]) if "mesh_root" in o else ""
    return SceneFile(scene=scene, files=tuple(_text(x) for x in o["files"][()]),
                     scales=o["scales"][()], grasps=grasps, views=tuple(views),
                     visible=v["visible"][()],
                     gripper=json.loads(_text(f["gripper/geometry"][()])),
                     params=json.loads(_text(f["meta/params"][()])),
                     sources=tuple(_text(x) for x in o["success_source"][()])
                     if "success_source" in o else (),
                     mesh_root=pathlib.Path(root) if root and pathlib.Path(root).is_dir()
                     else None)
