"""Read gripper poses from the files grasp datasets and networks write.

:func:`read_poses` returns object-from-gripper-base transforms ``(n, 4, 4)`` (``+z``
approaches, ``x`` closes, metres), the frame :func:`meshgrasp.evaluate.poses.evaluate_poses`
takes, with the scores and labels the file carries. Formats, chosen by the file's suffix
and contents:

``.h5`` / ``.hdf5`` (ACRONYM, and meshgrasp's own grasp files)
    ``grasps/transforms (n, 4, 4)``; labels from ``grasps/qualities/flex/object_in_gripper``
    (ACRONYM's physics label) or ``grasps/qualities/force_closure`` (meshgrasp's); scores
    from ``grasps/scores`` or ``grasps/confidence``; ``object/file``, ``object/scale``,
    and the gripper from ``gripper/geometry`` (JSON) where stored.
``.json`` (GraspGen, and ACRONYM's JSON)
    ``{"object": {"file", "scale"}, "grasps": {"transforms", "object_in_gripper"}}`` with
    optional ``grasps.scores`` or ``grasps.confidence``; or ACRONYM's
    ``{"transforms", "quality_flex_object_in_gripper", "object", "object_scale"}`` (what
    its ``load_grasps`` and ``load_mesh`` read from a ``.json``).
``.npy``
    A GraspNet-1Billion grasp array ``(n, 17)`` (``score, width, height, depth, rotation
    (9, row-major), translation (3), object_id``), or poses ``(n, 4, 4)``.
``.npz``
    ``poses`` or ``transforms (n, 4, 4)`` (or GraspNet's ``grasp_group_array``), with
    optional ``scores`` / ``score`` / ``confidence`` and ``labels`` / ``force_closure`` /
    ``object_in_gripper``, and a ``gripper`` JSON string (``meshgrasp sample --out x.npz``).

GraspNet's frame
----------------
A GraspNet grasp's rotation has the **approach along its x** axis, the **width along y**
and the height along z; its jaws close on the line ``depth`` beyond its translation along
the approach: graspnetAPI's evaluator (``eval_utils.collision_detection``) scores the
grasp centred at ``translation + depth * x``, and its gripper model ends the fingers
there (from ``-depth_base`` to ``depth`` along x). The same grasp in the gripper's base
frame: ``R = R_gn P`` with ``P`` taking our ``x, y, z`` to GraspNet's ``y, z, x``, and
the origin placed so that our grasp centre (``z = tcp_offset``, where our jaws close) is
GraspNet's: ``origin = t + (depth - tcp_offset) * approach``; our fingertips then reach
``contact_depth`` beyond GraspNet's. The arrays are taken to be in the object's frame
(GraspNet's own predictions are in the camera frame: transform them first).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import zipfile
from typing import Any

import numpy as np

from meshgrasp._files import open_hdf5
from meshgrasp.frames import check_poses
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, gripper_from_spec

__all__ = ["PoseFile", "read_poses", "read_acronym", "poses_from_graspnet", "GRASPNET_AXES"]

#: Columns: our gripper axes x (closing), y, z (approach) in GraspNet's gripper frame
#: (GraspNet's x approaches, its y closes). The one statement of GraspNet's rotation:
#: the GraspNet export writes with its transpose. Read-only.
GRASPNET_AXES = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
GRASPNET_AXES.setflags(write=False)

_SCORE_KEYS = ("scores", "score", "confidence")
_LABEL_KEYS = ("labels", "force_closure", "object_in_gripper")


@dataclasses.dataclass(frozen=True, eq=False)
class PoseFile:
    """Poses read from a file.

    Attributes
    ----------
    poses : (n, 4, 4) float64
        Object-from-gripper-base transforms, metres.
    scores : (n,) float64 or None
        Confidence per pose (higher is better), when the file carries one.
    labels : (n,) bool or None
        A success label per pose, when the file carries one.
    label_name : str or None
        Where the labels came from (the key).
    format : str
        ``"acronym-h5"``, ``"acronym-json"``, ``"graspgen-json"``, ``"graspnet-npy"``,
        ``"poses-npy"``,
        ``"npz"``.
    object_file : str or None
        The mesh the file names (as stored).
    object_scale : float or None
        Mesh units to metres, as stored.
    gripper : dict or None
        The gripper's ``to_dict()`` when the file stores it.
    """
    poses: np.ndarray
    scores: np.ndarray | None = None
    labels: np.ndarray | None = None
    label_name: str | None = None
    format: str = ""
    object_file: str | None = None
    object_scale: float | None = None
    gripper: dict | None = None

    def __len__(self) -> int:
        return len(self.poses)


def poses_from_graspnet(array: object, gripper: ParallelJawGripper, *,
                        name: str = "GraspNet grasps") -> np.ndarray:
    """Base-frame poses ``(n, 4, 4)`` of GraspNet-1Billion grasp rows ``(n, 17)``.

    Parameters
    ----------
    array : (n, 17) float
        GraspNet grasp arrays (module docstring), in the object's frame, metres.
    gripper : ParallelJawGripper
        The gripper placed at each grasp: its grasp centre (``tcp_offset``) goes on
        GraspNet's closing line, ``depth`` beyond the translation.
    name : str
        What the rows are, in errors (a file and its key): a rotation that is not one
        names the row (:func:`meshgrasp.frames.check_poses`).

    Returns
    -------
    (n, 4, 4) float64

    Examples
    --------
    One GraspNet row written by :func:`meshgrasp.dataset.exports.graspnet_array` reads back as its
    pose:

    >>> import numpy as np
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.dataset.exports import graspnet_array
    >>> from meshgrasp.formats.posefiles import poses_from_graspnet
    >>> g = ParallelJawGripper()
    >>> rows = graspnet_array(np.eye(4)[None], [g.tcp_offset], [0.04], [0.9],
    ...                       depth=g.contact_depth, height=g.finger_width, object_id=3)
    >>> np.allclose(poses_from_graspnet(rows, g), np.eye(4))
    True
    """
    a = np.asarray(array, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 17:
        raise ValueError(f"{name} must have shape (n, 17), got {a.shape}")
    rot = a[:, 4:13].reshape(-1, 3, 3)
    out = np.zeros((len(a), 4, 4))
    out[:, :3, :3] = rot @ GRASPNET_AXES
    out[:, :3, 3] = a[:, 13:16] + (a[:, 3] - gripper.tcp_offset)[:, None] * rot[:, :, 0]
    out[:, 3, 3] = 1.0
    return check_poses(out, name)


def _vector(name: str, value: Any, n: int, dtype: Any) -> np.ndarray:
    arr = np.asarray(value)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have one value per pose ({n},), got shape {arr.shape}")
    return arr.astype(dtype)


def _first(container: Any, keys: tuple[str, ...]) -> tuple[str | None, Any]:
    for key in keys:
        if key in container:
            return key, container[key]
    return None, None


def read_poses(path: str | os.PathLike, *, gripper: ParallelJawGripper | None = None,
               object_id: int | None = None) -> PoseFile:
    """Read the poses of one file (formats in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    gripper : ParallelJawGripper, optional
        Needed for GraspNet arrays (their grasp centre becomes its ``tcp_offset``); default
        the file's own gripper, else ``ParallelJawGripper()``.
    object_id : int, optional
        GraspNet arrays only: keep the rows of this object id.

    Returns
    -------
    PoseFile

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        The file is not one of the formats, or its arrays have the wrong shapes.

    Examples
    --------
    >>> import pathlib
    >>> import tempfile
    >>> import numpy as np
    >>> from meshgrasp import read_poses
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "poses.npy"
    ...     np.save(path, np.tile(np.eye(4), (5, 1, 1)))
    ...     poses = read_poses(path)
    >>> poses.format, len(poses), poses.scores is None
    ('poses-npy', 5, True)
    """
    if gripper is not None and not isinstance(gripper, ParallelJawGripper):
        raise ValueError(f"gripper must be a ParallelJawGripper or None, got "
                         f"{type(gripper).__name__} (meshgrasp.gripper.preset(NAME) gives "
                         f"a preset)")
    p = pathlib.Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"poses: no such file: {p}")
    suffix = p.suffix.lower()
    if suffix in (".h5", ".hdf5"):
        result = _read_h5(p)
    elif suffix == ".json":
        result = _read_json(p)
    elif suffix == ".npy":
        result = _read_npy(p, gripper, object_id)
    elif suffix == ".npz":
        result = _read_npz(p, gripper, object_id)
    else:
        raise ValueError(f"poses: {p.name}: unknown format {suffix!r} (expected .h5, .json, "
                         ".npy or .npz)")
    if object_id is not None and result.format not in ("graspnet-npy", "graspnet-npz"):
        raise ValueError("object_id only applies to GraspNet arrays")
    return result


def read_acronym(path: str | os.PathLike) -> dict[str, Any]:
    """The poses, object and gripper of an ACRONYM grasp file (or a meshgrasp one).

    ACRONYM's transforms are object-from-gripper-base poses of the Franka hand's ``panda``
    frame, the frame :func:`read_poses` returns.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.h5`` file.

    Returns
    -------
    dict
        ``poses`` ``(n, 4, 4)`` float64 (metres); ``file``, the object's mesh file as the
        file names it (``""`` when it names none); ``scale``, the mesh's scale (1.0 when
        unstated); ``friction`` and ``mass`` (kg), the file's ``object/friction`` and
        ``object/mass`` or None; ``gripper``, a :class:`ParallelJawGripper`: the file's
        ``gripper/geometry``, else the preset its ``gripper/type`` names (``panda`` when
        it names none).

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not a readable grasp file, or its ``gripper/type`` is no gripper meshgrasp knows.

    Examples
    --------
    >>> import pathlib
    >>> import tempfile
    >>> import h5py
    >>> import numpy as np
    >>> from meshgrasp.formats.posefiles import read_acronym
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "Mug_1_0.02.h5"
    ...     with h5py.File(path, "w") as f:
    ...         f["grasps/transforms"] = np.tile(np.eye(4), (3, 1, 1))
    ...         f["object/file"] = "meshes/Mug/1.obj"
    ...         f["object/scale"] = 0.02
    ...         f["object/mass"] = 0.25
    ...         f["gripper/type"] = "panda"
    ...     info = read_acronym(path)
    >>> info["poses"].shape, info["file"], info["scale"], info["mass"], info["friction"]
    ((3, 4, 4), 'meshes/Mug/1.obj', 0.02, 0.25, None)
    >>> info["gripper"].max_width
    0.08
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"poses: no such file: {p}")
    if p.suffix.lower() not in (".h5", ".hdf5"):
        raise ValueError(f"{path}: not an ACRONYM or meshgrasp grasp file (.h5)")
    with open_hdf5(p, prefix="poses: ") as f:  # one open for the poses and the object
        try:
            pose_file = _read_open_h5(f, p)
            kind = f["gripper/type"][()] if "gripper/type" in f else b"panda"
            friction = float(f["object/friction"][()]) if "object/friction" in f else None
            mass = float(f["object/mass"][()]) if "object/mass" in f else None
        except (KeyError, TypeError, OSError, RuntimeError) as exc:  # h5py, damaged file
            raise ValueError(f"poses: {p} is a damaged HDF5 file ({exc})") from None
    kind = _text(kind)
    if pose_file.gripper:
        gripper = ParallelJawGripper.from_dict(pose_file.gripper)
    else:
        try:
            gripper = gripper_from_spec(kind)
        except ValueError as exc:
            raise ValueError(f"{path}: gripper/type {kind!r} is not a gripper meshgrasp "
                             f"knows ({exc})") from None
    return {"poses": pose_file.poses, "file": pose_file.object_file or "",
            "scale": 1.0 if pose_file.object_scale is None else pose_file.object_scale,
            "friction": friction, "mass": mass, "gripper": gripper}


def _read_h5(p: pathlib.Path) -> PoseFile:
    with open_hdf5(p, prefix="poses: ") as f:
        try:
            return _read_open_h5(f, p)
        except (KeyError, TypeError, OSError, RuntimeError) as exc:  # h5py on a damaged file
            raise ValueError(f"poses: {p} is a damaged HDF5 file ({exc})") from None


def _read_open_h5(f: Any, p: pathlib.Path) -> PoseFile:
    import h5py

    if not isinstance(f.get("grasps/transforms"), h5py.Dataset):
        raise ValueError(f"poses: {p} has no grasps/transforms dataset (not an ACRONYM "
                         "or meshgrasp grasp file)")
    poses = check_poses(f["grasps/transforms"][()], f"poses: {p}: grasps/transforms")
    n = len(poses)
    labels = label_name = None
    for key in ("grasps/qualities/flex/object_in_gripper",
                "grasps/qualities/force_closure"):
        if key in f:
            labels, label_name = _vector(key, f[key][()], n, bool), key
            break
    scores = None
    for key in ("grasps/scores", "grasps/confidence"):
        if key in f:
            scores = _vector(key, f[key][()], n, np.float64)
            break
    obj_file = _text(f["object/file"][()]) if "object/file" in f else None
    scale = (_scale(f["object/scale"][()], f"poses: {p}: object/scale") if "object/scale" in f
             else None)
    grip = (_json_text(_text(f["gripper/geometry"][()]), f"poses: {p}: gripper/geometry")
            if "gripper/geometry" in f else None)
    return PoseFile(poses=poses, scores=scores, labels=labels, label_name=label_name,
                    format="acronym-h5", object_file=obj_file, object_scale=scale,
                    gripper=grip or None)


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _scale(value: Any, name: str) -> float:
    """A stored object scale: a finite number > 0, else a ValueError naming ``name``."""
    number = np.asarray(value)
    if number.shape != () or number.dtype.kind not in "iuf" or not np.isfinite(number) \
            or number <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(number)


def _file(value: Any, p: pathlib.Path) -> str | None:
    if value is not None and not isinstance(value, str):
        raise ValueError(f"poses: {p}: object.file must be a path (a string), got {value!r}")
    return value


def _json_text(text: str, name: str) -> dict | None:
    """A stored gripper's JSON object (None when empty), or a ValueError naming ``name``."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name} is not valid JSON ({exc})") from None
    if value and not isinstance(value, dict):
        raise ValueError(f"{name} must be a JSON object, got {type(value).__name__}")
    return value or None


def _read_json(p: pathlib.Path) -> PoseFile:
    try:
        d = json.loads(p.read_text(encoding="utf-8-sig"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"poses: {p} is not valid JSON ({exc})") from exc
    if isinstance(d, dict) and "grasps" not in d and "transforms" in d:
        return _read_acronym_json(d, p)
    if not isinstance(d, dict) or not isinstance(d.get("grasps"), dict) \
            or "transforms" not in d["grasps"]:
        hint = (" (a contact-point grasp: give it as `meshgrasp evaluate FILE`)"
                if isinstance(d, dict) and "points" in d else "")
        raise ValueError(f"poses: {p} is not a GraspGen grasp file: it needs "
                         f"grasps.transforms{hint}")
    g = d["grasps"]
    poses = check_poses(g["transforms"], f"poses: {p}: grasps.transforms")
    n = len(poses)
    labels = (_vector("grasps.object_in_gripper", g["object_in_gripper"], n, bool)
              if "object_in_gripper" in g else None)
    key, value = _first(g, _SCORE_KEYS)
    scores = None if key is None else _vector(f"grasps.{key}", value, n, np.float64)
    o: dict[str, Any] = d["object"] if isinstance(d.get("object"), dict) else {}
    return PoseFile(poses=poses, scores=scores, labels=labels,
                    label_name="grasps.object_in_gripper" if labels is not None else None,
                    format="graspgen-json", object_file=_file(o.get("file"), p),
                    object_scale=None if o.get("scale") is None
                    else _scale(o["scale"], f"poses: {p}: object.scale"))


def _read_acronym_json(d: dict, p: pathlib.Path) -> PoseFile:
    """ACRONYM's JSON grasp file (its ``load_grasps``: ``transforms``,
    ``quality_flex_object_in_gripper``; its ``load_mesh``: ``object``, ``object_scale``)."""
    poses = check_poses(d["transforms"], f"poses: {p}: transforms")
    key = "quality_flex_object_in_gripper"
    labels = _vector(key, d[key], len(poses), bool) if key in d else None
    obj = d.get("object")
    if obj is not None and not isinstance(obj, str):
        raise ValueError(f"poses: {p}: object must be a path (a string), got {obj!r}")
    scale = d.get("object_scale")
    return PoseFile(poses=poses, labels=labels, label_name=key if labels is not None else None,
                    format="acronym-json", object_file=obj,
                    object_scale=None if scale is None
                    else _scale(scale, f"poses: {p}: object_scale"))


def _graspnet(a: np.ndarray, gripper: ParallelJawGripper | None, object_id: int | None,
              fmt: str, name: str) -> PoseFile:
    if object_id is not None:
        ids = a[:, 16]
        a = a[ids == object_id]
        if len(a) == 0:
            held = np.unique(ids[np.isfinite(ids)])
            have = ", ".join(f"{v:g}" for v in held[:10]) + (", ..." if len(held) > 10 else "")
            raise ValueError(f"object_id: no grasps of object {object_id} in "
                             f"{name.removeprefix('poses: ')} "
                             f"(its rows' object ids: {have or 'none'})")
    poses = poses_from_graspnet(a, gripper or ParallelJawGripper(), name=name)
    return PoseFile(poses=poses, scores=a[:, 0].astype(np.float64), format=fmt)


def _read_npy(p: pathlib.Path, gripper: ParallelJawGripper | None,
              object_id: int | None) -> PoseFile:
    try:
        with open(p, "rb") as fh:  # numpy leaves a file it cannot read open
            a = np.load(fh, allow_pickle=False)
    except (ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"poses: {p} is not a plain numpy array ({exc})") from None
    if not isinstance(a, np.ndarray):
        raise ValueError(f"poses: {p} is an .npz archive, not a plain numpy array (name it "
                         ".npz)")
    if a.ndim == 2 and a.shape[1] == 17:
        return _graspnet(a, gripper, object_id, "graspnet-npy", f"poses: {p}")
    if a.shape[-2:] == (4, 4):
        return PoseFile(poses=check_poses(a, f"poses: {p}"), format="poses-npy")
    raise ValueError(f"poses: {p} must hold GraspNet grasps (n, 17) or poses (n, 4, 4), got "
                     f"shape {a.shape}")


def _read_npz(p: pathlib.Path, gripper: ParallelJawGripper | None,
              object_id: int | None) -> PoseFile:
    with open(p, "rb") as fh:  # numpy leaves a file it cannot read open
        try:
            z = np.load(fh, allow_pickle=False)
        except (ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"poses: {p} is not a numpy .npz archive ({exc})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError(f"poses: {p} is a single numpy array, not an .npz archive "
                             "(name it .npy)")
        with z:
            return _npz_poses(p, z, gripper, object_id)


def _npz_poses(p: pathlib.Path, z: Any, gripper: ParallelJawGripper | None,
               object_id: int | None) -> PoseFile:
    if "grasp_group_array" in z:
        return _graspnet(np.asarray(z["grasp_group_array"]), gripper, object_id,
                         "graspnet-npz", f"poses: {p}: grasp_group_array")
    key, value = _first(z, ("poses", "transforms"))
    if key is None:
        raise ValueError(f"poses: {p} has no 'poses' or 'transforms' array (keys: "
                         f"{', '.join(z.files)})")
    poses = check_poses(value, f"poses: {p}: {key}")
    n = len(poses)
    skey, svalue = _first(z, _SCORE_KEYS)
    lkey, lvalue = _first(z, _LABEL_KEYS)
    grip = (_json_text(str(z["gripper"]), f"poses: {p}: gripper") if "gripper" in z
            else None)
    return PoseFile(poses=poses,
                    scores=None if skey is None else _vector(skey, svalue, n, np.float64),
                    labels=None if lkey is None else _vector(lkey, lvalue, n, bool),
                    label_name=lkey, format="npz", gripper=grip)
