"""Dataset exports in the formats of GraspGen and GraspNet-1Billion.

Both read a dataset folder written by :func:`meshgrasp.dataset.generate` (its finished
objects) and write one file per object; ``only_closure`` and ``min_epsilon`` filter the
grasps as :func:`meshgrasp.dataset.filter_rows` does.

GraspGen (Murali et al., 2025; github.com/NVlabs/GraspGen, docs/GRASP_DATASET_FORMAT.md)
-----------------------------------------------------------------------------------------
``OUT/KEY.json`` per object (``"/"`` in KEY becomes ``"__"``)::

    {"object": {"file": <mesh path relative to the mesh root>, "scale": <float>},
     "gripper": {"name": GraspGen's name of the hand: franka_panda, robotiq_2f_85, ...},
     "grasps": {"transforms": (n, 4, 4) object-from-gripper-BASE (as our files),
                "object_in_gripper": (n,) bool, the success label,
                "contact_locations": (n, 2, 3) the two contacts, metres, object frame},
     "meshgrasp": {frame, tcp_offset, epsilon, force_closure, widths, label source}}

GraspGen's base frame is ours (``+z`` approach, ``x`` closing, the TCP ``depth`` along
``+z``: ``tcp_offset``), so the transforms are copied unchanged. Its loader joins the
object root with ``object.file`` and applies ``object.scale``: give it the dataset's mesh
root (manifest ``mesh_root``) as the object root.

GraspNet-1Billion (Fang et al., 2020; github.com/graspnet/graspnetAPI)
------------------------------------------------------------------------
``OUT/KEY.npy`` per object, ``(n, 17)`` float64, ``graspnetAPI.GraspGroup(path)`` reads
it: ``[score, width, height, depth, rotation (9, row-major), translation (3),
object_id]``, and ``OUT/objects.json`` maps each ``object_id`` to its key, mesh file and
scale. GraspNet's gripper frame has the approach along ``x`` and the closing (width)
along ``y``; its jaws close on the line ``depth`` beyond its origin along ``x``
(graspnetAPI's evaluator, ``eval_utils.collision_detection``, scores the grasp whose
centre is ``translation + depth * x``; its ``RectGrasp.to_grasp_group`` puts the origin
on the seen surface and the closing line 2 cm beyond). From ours (object-from-base ``T``,
columns ``x_T, y_T, z_T``, origin ``t_T``)::

    rotation    = [z_T, x_T, y_T]          (columns: approach, closing, pad normal)
    translation = t_T + (tcp_offset - depth) * z_T
                  (``depth`` short of the grasp centre, midway between the contacts,
                  so GraspNet's closing line passes through the contacts)
    width       = the distance between the two contacts, metres
    depth       = graspnet_depth(gripper): finger_length - contact_depth - 0.02, >= 0
    height      = the gripper's finger_width (pad extent along GraspNet's z), metres
    score       = epsilon (Ferrari-Canny, larger is better; 0 when not force closure)

graspnetAPI's gripper model (its evaluator's collision boxes) has fingers from
``GRASPNET_DEPTH_BASE`` (0.02 m) behind the translation to the closing line and its palm
behind them; with that ``depth`` its palm is at our fingers' base (for the Franka hand
0.0174 m: the palm 37.4 mm behind the contacts, as the hand's). Its fingertips end on the
closing line, ``contact_depth`` short of ours, and the inner faces of its fingers are at
``+-width / 2``: on the contacts, so its evaluator counts points of a flat contact face
as touching its fingers (widen ``width`` for it).

``rotation = R_T @ P`` with ``P = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]`` (a cyclic
permutation, det +1), so the two frames are the same hand.
"""

from __future__ import annotations

import contextlib
import io
import os
import pathlib
from typing import Any

import numpy as np

from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset.folder import finished_files
from meshgrasp.dataset.tables import _kept_rows, check_min_epsilon
from meshgrasp.formats.graspfile import read_grasp_file
from meshgrasp.formats.posefiles import GRASPNET_AXES
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.identity import graspgen_name
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, tcp_poses
from meshgrasp.outputs import check_output_file, check_output_folder

__all__ = ["export_graspgen", "export_graspnet", "graspnet_array", "graspnet_depth",
           "GRASPNET_DEPTH_BASE", "GRASPNET_FROM_BASE",
           "export_files", "check_export_outputs"]

#: Per format: the suffix of its per-object files and the files it writes besides them.
FORMATS: dict[str, tuple[str, tuple[str, ...]]] = {
    "graspgen": (".json", ()), "graspnet": (".npy", ("objects.json",))}

#: Base-from-GraspNet rotation: GraspNet's x (approach) is our z, its y (closing) our x;
#: the inverse (transpose) of :data:`meshgrasp.formats.posefiles.GRASPNET_AXES`. Read-only.
GRASPNET_FROM_BASE = GRASPNET_AXES.T.copy()
GRASPNET_FROM_BASE.setflags(write=False)


#: graspnetAPI's ``depth_base`` (its ``eval_utils.collision_detection``): its fingers begin
#: this far behind the grasp's translation, its palm right behind them. Metres.
GRASPNET_DEPTH_BASE = 0.02


def graspnet_depth(gripper: Any) -> float:
    """The GraspNet ``depth`` the export writes for ``gripper``: its closing line that far
    beyond the translation puts graspnetAPI's palm at the gripper's finger bases
    (``finger_length - contact_depth - GRASPNET_DEPTH_BASE``, at least 0), metres.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.dataset.exports import graspnet_depth
    >>> round(graspnet_depth(ParallelJawGripper()), 6)
    0.0174
    """
    return max(0.0, float(gripper.finger_length - gripper.contact_depth
                          - GRASPNET_DEPTH_BASE))


def graspnet_array(poses: Any, tcp_offsets: Any, widths: Any, scores: Any, *,
                   depth: float, height: float, object_id: int) -> np.ndarray:
    """GraspNet's 17-float grasp rows of object-from-base ``poses``.

    Parameters
    ----------
    poses : (n, 4, 4) float64
        Object-from-gripper-base transforms (our convention).
    tcp_offsets : (n,) float64, metres
    widths : (n,) float64, metres
    scores : (n,) float64
    depth, height : float, metres
        :func:`graspnet_depth` and the gripper's ``finger_width``; the translation lies
        ``depth`` short of the grasp centre along the approach (module docstring).
    object_id : int

    Returns
    -------
    (n, 17) float64
        ``[score, width, height, depth, rotation (9, row-major), translation (3),
        object_id]`` (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.dataset.exports import graspnet_array, graspnet_depth
    >>> g = ParallelJawGripper()
    >>> rows = graspnet_array(np.eye(4)[None], [g.tcp_offset], [0.04], [0.9],
    ...                       depth=graspnet_depth(g), height=g.finger_width, object_id=3)
    >>> rows.shape
    (1, 17)
    >>> rows[0, :4]  # score, width, height, depth
    array([0.9   , 0.04  , 0.021 , 0.0174])
    >>> rows[0, 13:]  # depth short of the grasp centre (metres), and the object id
    array([0.   , 0.   , 0.086, 3.   ])
    """
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4)
    n = len(p)
    centred = tcp_poses(p, tcp_offsets)
    out = np.empty((n, 17))
    out[:, 0] = scores
    out[:, 1] = widths
    out[:, 2] = height
    out[:, 3] = depth
    out[:, 4:13] = (centred[:, :3, :3] @ GRASPNET_FROM_BASE).reshape(n, 9)
    out[:, 13:16] = centred[:, :3, 3] - depth * centred[:, :3, 2]
    out[:, 16] = object_id
    return out


def _objects(out_dir: Any, only_closure: bool,
             min_epsilon: float | None) -> list[tuple[str, Any, np.ndarray]]:
    """``(key, GraspFile, kept rows)`` of each finished jaw-grasp object, by key
    (``min_epsilon`` checked by the caller, at its entry)."""
    out = []
    _, finished = finished_files(out_dir)
    for key, path in sorted(finished):
        gf = read_grasp_file(path)
        if not isinstance(gf.grasps, Grasps):
            raise ValueError(f"{path} holds contact sets, not parallel-jaw grasps: GraspGen "
                             "and GraspNet exports need gripper poses")
        g = gf.grasps
        rows = _kept_rows({"epsilon": g.epsilon, "force_closure": g.force_closure,
                           "index": np.arange(len(g))}, only_closure, min_epsilon)["index"]
        out.append((key, gf, rows))
    return out


def _file_name(key: str, suffix: str) -> str:
    return key.replace("/", "__") + suffix


def export_files(out_dir: str | os.PathLike, dest: str | os.PathLike,
                 export: str) -> list[pathlib.Path]:
    """Every file :func:`export_graspgen` or :func:`export_graspnet` writes into ``dest``
    (one per finished object, then the format's own: GraspNet's ``objects.json``).

    Parameters
    ----------
    out_dir : path-like
        A dataset folder.
    dest : path-like
        The export folder.
    export : {"graspgen", "graspnet"}
        The format.

    Returns
    -------
    list of pathlib.Path
        In the order they are written (two objects may map to one name: "a/b" and
        "a__b"; the export refuses that).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.dataset.exports import export_files
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     data = example_dataset(root / "data", count=5)
    ...     files = export_files(data, root / "gn", "graspnet")
    >>> [f.name for f in files]
    ['box.npy', 'objects.json']
    """
    if export not in FORMATS:
        raise ValueError(f"export must be one of {', '.join(FORMATS)}, got {export!r}")
    suffix, extra = FORMATS[export]
    folder = pathlib.Path(dest)
    _, finished = finished_files(out_dir)
    return [folder / _file_name(key, suffix) for key, _ in finished] + [
        folder / n for n in extra]


def _same_path(a: pathlib.Path, b: pathlib.Path) -> bool:
    """Whether ``a`` and ``b`` name one file or folder (links followed; either may not
    exist)."""
    with contextlib.suppress(OSError):
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def _inside(path: pathlib.Path, folder: pathlib.Path) -> bool:
    """Whether ``path`` lies below ``folder`` (links followed; either may not exist)."""
    return pathlib.Path(os.path.realpath(folder)) in pathlib.Path(
        os.path.realpath(path)).parents


def check_export_outputs(out_dir: str | os.PathLike, *,
                         parquet: str | os.PathLike | None = None,
                         graspgen: str | os.PathLike | None = None,
                         graspnet: str | os.PathLike | None = None) -> None:
    """Refuse, before anything is written, exports of ``out_dir`` that cannot all be
    written: each output unwritable or one of the dataset's own files
    (:func:`meshgrasp.outputs.check_output_file`, ``check_output_folder``), or two of
    them over one path: a file that another export also writes (``--parquet
    GN/objects.json`` beside ``--graspnet GN``), or a file where another export needs a
    folder. Two exports may share a folder (their file names differ by suffix).

    Parameters
    ----------
    out_dir : path-like
        A dataset folder.
    parquet : path-like, optional
        The Parquet file (:func:`meshgrasp.dataset.export_parquet`).
    graspgen, graspnet : path-like, optional
        The export folders (:func:`export_graspgen`, :func:`export_graspnet`).

    Raises
    ------
    ValueError
        Naming the output (``parquet``, ``graspgen`` or ``graspnet``) that cannot be
        written, and the other output it collides with.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.dataset.exports import check_export_outputs
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     data = example_dataset(root / "data", count=5)
    ...     check_export_outputs(data, graspgen=root / "x", graspnet=root / "x")
    ...     try:
    ...         check_export_outputs(data, graspnet=root / "gn",
    ...                              parquet=root / "gn" / "objects.json")
    ...     except ValueError as exc:
    ...         print(str(exc).replace(str(root), "ROOT").split(" (")[0])
    parquet: cannot write ROOT/gn/objects.json; graspnet is writing that file too
    """
    for name, dest in (("graspgen", graspgen), ("graspnet", graspnet)):
        if dest is not None and _contact_sets(out_dir):  # before --parquet is written
            raise ValueError(f"{name}: {out_dir} holds contact sets (generate --sampler "
                             "contacts), not parallel-jaw grasps: GraspGen and GraspNet "
                             "exports need gripper poses (--parquet exports contact sets)")
    # (option, path, is a folder), the folders' files first: a clash names the later
    claims: list[tuple[str, pathlib.Path, bool]] = []
    for name, dest in (("graspgen", graspgen), ("graspnet", graspnet)):
        if dest is not None:
            folder = check_output_folder(name, dest, datasets=[out_dir])
            claims.append((name, folder, True))
            claims += [(name, f, False) for f in export_files(out_dir, folder, name)]
    if parquet is not None:
        claims.append(("parquet", check_output_file("parquet", parquet, datasets=[out_dir]),
                       False))
    for i, (name, path, is_folder) in enumerate(claims):
        for other, earlier, earlier_folder in claims[:i]:
            if other == name or (is_folder and earlier_folder):
                continue
            if _same_path(path, earlier):
                raise ValueError(f"{name}: cannot write {path}; {other} is writing that "
                                 f"{'folder' if earlier_folder else 'file'} too (give "
                                 "each output its own file)")
            if _inside(earlier, path) and not is_folder:
                raise ValueError(f"{name}: cannot write {path}; {other} is writing "
                                 f"{earlier} inside it (give each output its own file)")
            if _inside(path, earlier) and not earlier_folder:
                raise ValueError(f"{name}: cannot write {path}; {other} is writing the "
                                 f"file {earlier} there (give each output its own file)")


def _contact_sets(out_dir: Any) -> bool:
    """Whether the dataset ``out_dir`` was generated with ``--sampler contacts``, by its
    manifest (a folder that holds no dataset is left to the export's own error)."""
    try:
        manifest, _ = finished_files(out_dir)
    except (FileNotFoundError, ValueError):
        return False
    params = manifest.get("params")
    return isinstance(params, dict) and params.get("sampler") == "contacts"


def _prepare(out_dir: Any, dest: Any, export: str, *, name: str = "dest") -> pathlib.Path:
    """The export folder ``dest``, created, once it and every file the export will write
    in it are checked: writable, and none of them one of the dataset's own files (an
    export into the dataset folder must not replace ``manifest.json`` or a grasp file)."""
    folder = check_output_folder(name, dest, datasets=[out_dir])
    files = export_files(out_dir, folder, export)
    for path in files:
        check_output_file(name, path, datasets=[out_dir])
    clash = sorted({f for f in files if files.count(f) > 1})
    if clash:  # "a/b" and "a__b" both become a__b
        raise ValueError(f"{name}: two objects would be written to {clash[0]}")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _write_text(path: pathlib.Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def export_graspgen(out_dir: str | os.PathLike, dest: str | os.PathLike, *,
                    only_closure: bool = False, min_epsilon: float | None = None,
                    name: str = "dest") -> list[pathlib.Path]:
    """Write GraspGen's per-object grasp JSON files (module docstring) into ``dest``.

    Parameters
    ----------
    out_dir : path-like
        A dataset folder (:func:`meshgrasp.dataset.generate`).
    dest : path-like
        Output folder (created if missing); it may be the dataset folder itself, but no
        file written may be one of the dataset's own (checked before anything is written).
    only_closure, min_epsilon
        Grasp filters, as :func:`meshgrasp.dataset.filter_rows`: force-closure grasps
        only; grasps with ``epsilon >= min_epsilon`` only.
    name : str
        What to call ``dest`` in error messages.

    Returns
    -------
    list of pathlib.Path
        The files written, one per finished object, in key order.

    Examples
    --------
    A one-object dataset (a box, 10 grasps) in GraspGen's format:

    >>> import json, pathlib, tempfile
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.dataset.exports import export_graspgen
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     data = example_dataset(root / "data", count=10)
    ...     files = export_graspgen(data, root / "graspgen")
    ...     doc = json.loads(files[0].read_text())
    >>> [f.name for f in files], doc["object"]
    (['box.json'], {'file': 'box.obj', 'scale': 1.0})
    >>> sorted(doc["grasps"]), len(doc["grasps"]["transforms"])
    (['contact_locations', 'object_in_gripper', 'transforms'], 10)
    >>> doc["gripper"]  # GraspGen's name of the hand (the default: the Franka's)
    {'name': 'franka_panda'}
    """
    min_epsilon = check_min_epsilon(min_epsilon)  # before the dataset is read
    folder = _prepare(out_dir, dest, "graspgen", name=name)
    written = []
    for key, gf, rows in _objects(out_dir, only_closure, min_epsilon):
        g = gf.grasps[rows]
        success = (g.force_closure if gf.success is None else gf.success[rows]).astype(bool)
        hand = ParallelJawGripper.from_dict(gf.gripper.get("geometry") or {})
        doc = {"object": {"file": gf.object_info["file"],
                          "scale": float(gf.object_info["scale"])},
               "gripper": {"name": graspgen_name(hand)},
               "grasps": {"transforms": g.poses.tolist(),
                          "object_in_gripper": success.tolist(),
                          "contact_locations": g.contacts.tolist()},
               "meshgrasp": {"key": key, "frame": "object-from-gripper-base",
                             "tcp_offset": float(gf.gripper.get("tcp_offset", 0.0)),
                             "object_in_gripper_source": gf.success_source
                             or "analytic:force_closure",
                             "epsilon": g.epsilon.tolist(),
                             "force_closure": g.force_closure.tolist(),
                             "widths": g.widths.tolist(),
                             "gripper": gf.gripper.get("geometry", {})}}
        path = folder / _file_name(key, ".json")
        _write_text(path, json_dumps(doc))
        written.append(path)
    return written


def export_graspnet(out_dir: str | os.PathLike, dest: str | os.PathLike, *,
                    only_closure: bool = False, min_epsilon: float | None = None,
                    name: str = "dest") -> list[pathlib.Path]:
    """Write GraspNet's ``(n, 17)`` grasp arrays (module docstring) into ``dest``.

    Parameters
    ----------
    out_dir, dest, only_closure, min_epsilon, name
        As for :func:`export_graspgen`; ``dest`` also gets ``objects.json`` (object ids).

    Returns
    -------
    list of pathlib.Path
        The ``.npy`` files written, one per finished object, in key order (object id =
        position in this list).

    Examples
    --------
    A one-object dataset (a box, 10 grasps) in GraspNet's format:

    >>> import json, pathlib, tempfile
    >>> import numpy as np
    >>> from meshgrasp.dataset import example_dataset
    >>> from meshgrasp.dataset.exports import export_graspnet
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     data = example_dataset(root / "data", count=10)
    ...     files = export_graspnet(data, root / "graspnet")
    ...     rows = np.load(files[0])
    ...     ids = json.loads((root / "graspnet" / "objects.json").read_text())["objects"]
    >>> [f.name for f in files], rows.shape
    (['box.npy'], (10, 17))
    >>> ids[0]["object_id"], ids[0]["key"], float(rows[0, 16])  # the last column: object id
    (0, 'box', 0.0)
    """
    min_epsilon = check_min_epsilon(min_epsilon)  # before the dataset is read
    folder = _prepare(out_dir, dest, "graspnet", name=name)
    written, ids = [], []
    for object_id, (key, gf, rows) in enumerate(_objects(out_dir, only_closure,
                                                         min_epsilon)):
        g = gf.grasps[rows]
        gripper = ParallelJawGripper.from_dict(gf.gripper.get("geometry") or {})
        arr = graspnet_array(g.poses, g.tcp_offsets, g.widths, g.epsilon,
                             depth=graspnet_depth(gripper), height=gripper.finger_width,
                             object_id=object_id)
        path = folder / _file_name(key, ".npy")
        buffer = io.BytesIO()
        np.save(buffer, arr)
        write_bytes(path, buffer.getvalue())
        written.append(path)
        ids.append({"object_id": object_id, "key": key, "file": gf.object_info["file"],
                    "scale": float(gf.object_info["scale"]), "grasps": path.name})
    _write_text(folder / "objects.json", json_dumps({
        "format": "graspnet-1billion grasp arrays (n, 17): score, width, height, depth, "
                  "rotation (9), translation (3), object_id; approach along x, width "
                  "along y", "score": "epsilon", "objects": ids}, indent=1))
    return written
