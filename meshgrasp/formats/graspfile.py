"""Grasp files: one HDF5 file per object, in the layout of ACRONYM's grasp files.

ACRONYM (Eppner et al., 2021, github.com/NVlabs/acronym) stores one object's grasps as
``grasps/transforms`` ``(n, 4, 4)`` with per-metric arrays under ``grasps/qualities/...``,
and the object as ``object/file`` and ``object/scale`` datasets, so its loaders
(``h5py.File(p)["grasps/transforms"][()]``, ``["object/file"][()]``) read our files. Layout
written here (every entry a dataset unless marked attr):

===================================  =============================================
``grasps/transforms``                (n, 4, 4) float64, object-from-gripper-BASE poses
                                     (ACRONYM's frame; TCP at ``gripper/tcp_offset``)
``grasps/widths``                    (n,) float64, metres
``grasps/contacts``                  (n, k, 3) float64, metres (k = 2 for jaw grasps)
``grasps/normals``                   (n, k, 3) float64, unit, pointing INTO the object
``grasps/qualities/force_closure``   (n,) bool
``grasps/qualities/epsilon``         (n,) float64, Ferrari-Canny epsilon
``grasps/qualities/flex/``           (n,) int64 0/1, the success label ACRONYM's
``object_in_gripper``                ``load_grasps`` reads. NOT a FleX simulation: the
                                     physics check's result when it ran, else force
                                     closure; attr ``source`` names which
                                     (``"mujoco:<protocol>"``, ``"analytic:force_closure"``)
``grasps`` attr ``kind``             ``"parallel_jaw"`` or ``"contact_sets"``
``object/file``                      str, the mesh file relative to the dataset's mesh
                                     root (``load_mesh(f, mesh_root_dir=ROOT)`` joins
                                     them); as given for a single file; ``""`` in memory
``object/scale``                     float, source units to metres
``object/com``                       (3,) float64, metres (ACRONYM's name; hard link
                                     ``object/center_of_mass`` to the same data)
``object/characteristic_length``     float, metres
``object/name``                      str
``object/friction``                  float (only when the params hold ``friction``)
``object/volume``                    float, m^3 (watertight meshes only)
``object/density``                   float, kg/m^3 (only when the params hold ``density``)
``object/mass``                      float, kg (volume x density; without a density,
                                     the mass a URDF/MJCF object's file states)
``object/inertia``                   (3, 3) float64, kg m^2, about ``object/com``, axes of
                                     the object frame (density given, watertight; or the
                                     file's stated inertia, else the mesh's at its mass)
``object/description``               str, JSON: what a URDF/MJCF object's file says
                                     (``format``, ``body``, ``geometry``, ``mesh_files``
                                     relative to it, ``mesh_scales``, ``mass``,
                                     ``inertia``: ``"file"`` or ``"mesh"``); ``object/file``
                                     is then the description file
``object/watertight``                bool
``gripper/type``                     str (``"none"`` for contact sets)
``gripper/max_width``                float, metres (jaw grippers)
``gripper/tcp_offset``               float, metres: base origin to grasp centre along
                                     +z (jaw grippers; a file without it is centred, 0)
``gripper/geometry``                 str, JSON of ``gripper.to_dict()``
``meta/params``                      str, JSON of the generation parameters
``meta/meshgrasp_version``           str
===================================  =============================================

Contact sets (n-finger grasps, no gripper pose) have no ``transforms`` or ``widths``.
Files are built in memory and written to a temporary name in the same folder, renamed
when complete (``os.replace``; :mod:`meshgrasp._files`), so a file that exists is whole and
a full disk is one ``OSError`` that leaves nothing behind; a file gets the mode of any new
file (``0o666`` less the umask). Files written from the same inputs are byte-identical (h5py
does not record creation times by default).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from typing import Any

import numpy as np

from meshgrasp import __version__
from meshgrasp._files import (
    atomic_path,  # noqa: F401 - its old home; callers import it here
    hdf5_image,
    hdf5_reason,
    open_hdf5,
    write_bytes,
)
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.grasps import ContactSets, Grasps

__all__ = ["GraspFile", "write_grasp_file", "read_grasp_file", "read_qualities",
           "read_params", "SUCCESS_ANALYTIC"]

#: ``source`` of ``grasps/qualities/flex/object_in_gripper`` when it holds force closure.
SUCCESS_ANALYTIC = "analytic:force_closure"


@dataclasses.dataclass(frozen=True, eq=False)
class GraspFile:
    """The contents of one grasp file.

    Attributes
    ----------
    grasps : Grasps or ContactSets
        The scored grasps, in file order.
    object_info : dict
        ``file``, ``scale``, ``center_of_mass`` ((3,) array), ``characteristic_length``,
        ``name``, ``watertight`` and, when stored, ``friction``, ``volume``, ``density``,
        ``mass``, ``inertia`` ((3, 3) array) and ``description`` (a dict: a URDF or MJCF
        object's record).
    gripper : dict
        ``type``, ``max_width`` and ``tcp_offset`` (jaw grippers) and ``geometry`` (the
        gripper's ``to_dict()``).
    params : dict
        The generation parameters stored with the file, plus ``meshgrasp_version``.
    success : (n,) bool or None
        ``grasps/qualities/flex/object_in_gripper`` (None in files written before it).
    success_source : str or None
        Its ``source`` attribute (``"analytic:force_closure"`` or ``"mujoco:<protocol>"``).
    """
    grasps: Grasps | ContactSets
    object_info: dict
    gripper: dict
    params: dict
    success: np.ndarray | None = None
    success_source: str | None = None


def _gripper_dict(gripper: Any) -> dict:
    """JSON-able description of ``gripper`` (None, a dict, or an object with to_dict)."""
    if gripper is None:
        return {"type": "none"}
    if isinstance(gripper, dict):
        d = dict(gripper)
        return {"type": str(d.get("type", "custom")), "geometry": d,
                **({"max_width": float(d["max_width"])} if "max_width" in d else {}),
                **({"tcp_offset": float(d["tcp_offset"])} if "tcp_offset" in d else {})}
    if not hasattr(gripper, "to_dict"):  # a preset's name was stored as type 'str'
        raise ValueError(f"gripper must be a ParallelJawGripper, a dict or None, got "
                         f"{type(gripper).__name__} (meshgrasp.gripper.preset(NAME) gives "
                         f"a preset)")
    geometry = gripper.to_dict()
    out = {"type": type(gripper).__name__, "geometry": geometry}
    if getattr(gripper, "max_width", None) is not None:
        out["max_width"] = float(gripper.max_width)
    if getattr(gripper, "tcp_offset", None) is not None:
        out["tcp_offset"] = float(gripper.tcp_offset)
    return out


def _with_tcp_offset(gripper: dict, grasps: Grasps) -> dict:
    """``gripper`` with the ``tcp_offset`` of the grasps (one file, one offset)."""
    offsets = np.unique(np.asarray(grasps.tcp_offsets, dtype=np.float64))
    tcp = gripper.get("tcp_offset", offsets[0] if len(offsets) else None)
    if tcp is None:  # no grasps and a gripper without one: nothing to record
        return gripper
    if len(offsets) and np.abs(offsets - tcp).max() > 1e-12:
        raise ValueError(f"grasps.tcp_offsets must all equal the gripper's tcp_offset "
                         f"({tcp} m), got {offsets[:3].tolist()}")
    return {**gripper, "tcp_offset": float(tcp)}


def _write(f: Any, grasps: Grasps | ContactSets, obj: Any, gripper: dict,
           params: dict, success: tuple[np.ndarray, str] | None) -> None:
    g = f.create_group("grasps")
    if isinstance(grasps, Grasps):
        g.attrs["kind"] = "parallel_jaw"
        g.create_dataset("transforms", data=np.asarray(grasps.poses, dtype=np.float64))
        g.create_dataset("widths", data=np.asarray(grasps.widths, dtype=np.float64))
    else:
        g.attrs["kind"] = "contact_sets"
    g.create_dataset("contacts", data=np.asarray(grasps.contacts, dtype=np.float64))
    g.create_dataset("normals", data=np.asarray(grasps.normals, dtype=np.float64))
    q = g.create_group("qualities")
    q.create_dataset("force_closure", data=np.asarray(grasps.force_closure, dtype=bool))
    q.create_dataset("epsilon", data=np.asarray(grasps.epsilon, dtype=np.float64))
    labels, source = success or (grasps.force_closure, SUCCESS_ANALYTIC)
    flex = q.create_group("flex").create_dataset(  # ACRONYM's int64 0/1
        "object_in_gripper", data=np.asarray(labels, dtype=bool).astype(np.int64))
    flex.attrs["source"] = source

    o = f.create_group("object")
    if "mesh_file" in params:  # relative to the dataset's mesh root
        o["file"] = str(params["mesh_file"])
    else:
        o["file"] = "" if obj.source is None else str(obj.source)
    o["scale"] = float(obj.scale)
    o["com"] = np.asarray(obj.center_of_mass, dtype=np.float64)
    o["center_of_mass"] = o["com"]  # hard link: our name and ACRONYM's, one dataset
    o["characteristic_length"] = float(obj.characteristic_length)
    o["name"] = str(obj.name)
    o["watertight"] = bool(getattr(obj, "watertight", True))
    if params.get("friction") is not None:
        o["friction"] = float(params["friction"])
    _write_mass(o, obj, params.get("density"))

    gr = f.create_group("gripper")
    gr["type"] = gripper["type"]
    if "max_width" in gripper:
        gr["max_width"] = gripper["max_width"]
    if "tcp_offset" in gripper:
        gr["tcp_offset"] = gripper["tcp_offset"]
    gr["geometry"] = json_dumps(gripper.get("geometry", {}), sort_keys=True)

    m = f.create_group("meta")
    m["params"] = json_dumps(params, sort_keys=True, default=_json_default)
    m["meshgrasp_version"] = __version__


def _write_mass(o: Any, obj: Any, density: float | None) -> None:
    """ACRONYM's ``object/volume``, ``density``, ``mass``, ``inertia`` where they exist."""
    mesh = getattr(obj, "mesh", None)
    watertight = bool(getattr(obj, "watertight", False)) and mesh is not None
    if watertight and mesh is not None:
        o["volume"] = float(mesh.volume)
    description = getattr(obj, "description", None)
    if description is not None:
        o["description"] = json_dumps(_description_record(obj), sort_keys=True)
    if density is None:
        stated = getattr(obj, "mass", None)
        if stated is not None:  # a description file's (URDF, MJCF)
            o["mass"] = float(stated)
            if obj.inertia is not None:
                o["inertia"] = np.asarray(obj.inertia, dtype=np.float64)
            elif watertight and mesh is not None and mesh.volume > 0:
                o["inertia"] = (np.asarray(mesh.moment_inertia, dtype=np.float64)
                                * float(stated) / float(mesh.volume))
        return
    o["density"] = float(density)
    if watertight and mesh is not None:
        o["mass"] = float(mesh.volume) * float(density)
        # trimesh's moment_inertia is for unit density, about the centre of mass
        o["inertia"] = np.asarray(mesh.moment_inertia, dtype=np.float64) * float(density)


def _description_record(obj: Any) -> dict[str, Any]:
    """``object/description``: a URDF or MJCF object's file, as the file says it."""
    description = obj.description
    folder = pathlib.Path(description.file).parent
    files = []
    for file in description.mesh_files:
        try:
            files.append(pathlib.Path(file).relative_to(folder).as_posix())
        except ValueError:  # a mesh outside the description's folder: as resolved
            files.append(str(file))
    return {"format": description.format, "body": description.body,
            "geometry": description.geometry, "mesh_files": files,
            "mesh_scales": [list(s.scale) for s in description.shapes if s.kind == "mesh"],
            "mass": description.mass,
            "inertia": "file" if obj.inertia is not None else "mesh"}


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, pathlib.PurePath):
        return str(value)
    raise TypeError(f"params value of type {type(value).__name__} is not JSON-able")


def write_grasp_file(path: str | os.PathLike, grasps: Grasps | ContactSets, *, obj: Any,
                     gripper: Any = None, params: dict | None = None,
                     success: Any = None, success_source: str | None = None
                     ) -> pathlib.Path:
    """Write one object's grasps to an HDF5 file in ACRONYM's layout, atomically.

    Parameters
    ----------
    path : path-like
        Destination file (conventionally ``.h5``). Its folder must exist.
    grasps : Grasps or ContactSets
        The scored grasps (written in the given order).
    obj : GraspObject
        The object they belong to (``source``, ``scale``, ``center_of_mass``,
        ``characteristic_length``, ``name`` and ``watertight`` are read).
    gripper : ParallelJawGripper, dict or None
        The gripper (``to_dict()`` is stored); None for contact sets.
    params : dict, optional
        JSON-able generation parameters, stored as ``meta/params``; a ``friction`` entry is
        also stored as ACRONYM's ``object/friction``, a ``density`` (kg/m^3) gives
        ``object/density``, ``mass`` and ``inertia``, a ``mesh_file`` (the mesh relative to
        the dataset's mesh root) is ``object/file``.
    success : (n,) bool, optional
        The success label for ``grasps/qualities/flex/object_in_gripper`` (e.g. the
        physics check's verdicts); default ``grasps.force_closure``.
    success_source : str, optional
        What ``success`` is, stored as the label's ``source`` attribute: required with
        ``success`` (e.g. ``"mujoco:shake"``); default :data:`SUCCESS_ANALYTIC`.

    Returns
    -------
    pathlib.Path
        ``path``, which exists only once the file is complete.
    """
    if not isinstance(grasps, Grasps | ContactSets):
        raise ValueError(f"grasps must be Grasps or ContactSets, got {type(grasps).__name__}")
    if not all(hasattr(obj, a) for a in ("source", "scale", "center_of_mass",
                                          "characteristic_length", "name")):
        raise ValueError(f"obj must be a GraspObject (meshgrasp.load_object), got "
                         f"{type(obj).__name__}")
    path = pathlib.Path(path)
    params = dict(params or {})
    gripper_info = _gripper_dict(gripper)
    labels: tuple[np.ndarray, str] | None = None
    if success is not None:
        flags = np.asarray(success)
        if flags.shape != (len(grasps),) or flags.dtype.kind not in "bi":
            raise ValueError(f"success must be ({len(grasps)},) bool, got "
                             f"{flags.dtype} {flags.shape}")
        if not success_source or not isinstance(success_source, str):
            raise ValueError("success_source must name the label's source (for example "
                             f"'mujoco:shake'), got {success_source!r}")
        labels = (flags.astype(bool), success_source)
    elif success_source is not None:
        raise ValueError("success_source given without success")
    if isinstance(grasps, Grasps):
        gripper_info = _with_tcp_offset(gripper_info, grasps)
    json_dumps(params, default=_json_default)  # fail before building the file
    # Built in memory, then written in one go: a full disk is one OSError, not h5py's
    # cascade of tracebacks, and no partial file is left.
    with hdf5_image() as (f, image):
        _write(f, grasps, obj, gripper_info, params, labels)
    return write_bytes(path, image.getvalue())


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _open_h5(path: str | os.PathLike) -> Any:
    """``path`` opened read-only by h5py; a missing file or one that is not HDF5 (a
    truncated or foreign file) raises an error that names it."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no grasp file at {path}")
    return open_hdf5(path, kind="grasp file")


def _dataset(f: Any, key: str, path: pathlib.Path) -> Any:
    """The value of the dataset ``key`` of ``f``, or a ValueError naming the file and the
    missing entry."""
    import h5py

    item = f.get(key)
    if not isinstance(item, h5py.Dataset):
        what = "is a group, not a dataset" if item is not None else "is missing"
        raise ValueError(f"{path} is not a complete meshgrasp grasp file: {key} {what}")
    return item[()]


def _json_entry(f: Any, key: str, path: pathlib.Path) -> Any:
    try:
        return json.loads(_text(_dataset(f, key, path)))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: {key} is not valid JSON ({exc})") from None


def _column(f: Any, key: str, path: pathlib.Path, shape: tuple[int | None, ...]) -> np.ndarray:
    """A numeric per-grasp dataset with the given shape (None: any size)."""
    value = np.asarray(_dataset(f, key, path))
    if value.ndim != len(shape) or any(s is not None and v != s
                                       for v, s in zip(value.shape, shape, strict=True)):
        shown = "(" + ", ".join("k" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{path}: {key} must have shape {shown}, got {value.shape}")
    if value.dtype.kind not in "biuf":
        raise ValueError(f"{path}: {key} must be numeric, got {value.dtype}")
    return value


def read_grasp_file(path: str | os.PathLike) -> GraspFile:
    """Read a grasp file written by :func:`write_grasp_file`.

    Parameters
    ----------
    path : path-like
        The HDF5 file.

    Returns
    -------
    GraspFile
        Grasps (``Grasps`` for jaw grasps, ``ContactSets`` for contact sets), object,
        gripper and parameters.

    Raises
    ------
    FileNotFoundError
        When ``path`` does not exist.
    ValueError
        Naming ``path``: not an HDF5 file (truncated, or another format), an entry of the
        layout missing or of the wrong shape, poses that are not rigid transforms or
        widths that are not finite or outside ``[0, max_width]``
        (:func:`meshgrasp.frames.check_poses`, naming the pose's index).
    """
    path = pathlib.Path(path)
    with _open_h5(path) as f:
        try:
            return _read_open(f, path)
        except (KeyError, TypeError, OSError, RuntimeError) as exc:  # h5py on a damaged file
            raise ValueError(f"{path} is a damaged grasp file ({hdf5_reason(exc)})") from None


def _check_scored(f: Any, path: pathlib.Path, needed: tuple[str, ...]) -> None:
    """A ValueError naming the entries of ``needed`` that the open file ``f`` lacks; a file
    of poses without them (ACRONYM's own, GraspGen's or another tool's HDF5: FleX labels,
    no contacts or epsilon) is told where its poses are scored instead."""
    missing = [name for name in needed if name not in f]
    if not missing:
        return
    hint = ""
    if "grasps/transforms" in f:
        hint = ("; it holds gripper poses (grasps/transforms) without meshgrasp's scores, "
                "as ACRONYM's files do: `meshgrasp evaluate --poses FILE` (--mesh or "
                "--mesh-root for its mesh) scores them")
    raise ValueError(f"{path} is not a meshgrasp grasp file (no {' or '.join(missing)})"
                     f"{hint}")


def _read_open(f: Any, path: pathlib.Path) -> GraspFile:
    from meshgrasp.frames import check_poses, check_widths

    _check_scored(f, path, ("grasps/qualities/epsilon", "grasps/contacts"))
    g = f["grasps"]
    kind = _text(g.attrs.get("kind", "parallel_jaw"))
    epsilon = _column(f, "grasps/qualities/epsilon", path, (None,))
    n = len(epsilon)
    contacts = _column(f, "grasps/contacts", path, (n, None, 3))
    k = contacts.shape[1]
    common = {"contacts": contacts,
              "normals": _column(f, "grasps/normals", path, (n, k, 3)),
              "force_closure": _column(f, "grasps/qualities/force_closure", path,
                                       (n,)).astype(bool),
              "epsilon": epsilon}
    gr = f.get("gripper")
    if gr is None:
        raise ValueError(f"{path} is not a complete meshgrasp grasp file: gripper is missing")
    max_width = (float(_dataset(f, "gripper/max_width", path)) if "max_width" in gr
                 else None)
    # files written before the base frame hold centred poses: offset 0
    tcp = float(_dataset(f, "gripper/tcp_offset", path)) if "tcp_offset" in gr else 0.0
    if kind == "parallel_jaw":
        poses = check_poses(_dataset(f, "grasps/transforms", path),
                            f"{path}: grasps/transforms")
        if len(poses) != n:
            raise ValueError(f"{path}: grasps/transforms holds {len(poses)} poses for {n} "
                             "grasps")
        widths = check_widths(_dataset(f, "grasps/widths", path), n,
                              f"{path}: grasps/widths", max_width)
        grasps: Grasps | ContactSets = Grasps(poses=poses, widths=widths, **common,
                                              tcp_offsets=np.full(n, tcp))
    else:
        grasps = ContactSets(**common)
    info = {"file": _text(_dataset(f, "object/file", path)),
            "scale": float(_dataset(f, "object/scale", path)),
            "center_of_mass": _column(f, "object/com", path, (3,)),
            "characteristic_length": float(_dataset(f, "object/characteristic_length",
                                                    path)),
            "name": _text(_dataset(f, "object/name", path)),
            "watertight": bool(_dataset(f, "object/watertight", path))}
    for name in ("friction", "volume", "density", "mass"):
        if f"object/{name}" in f:
            info[name] = float(_dataset(f, f"object/{name}", path))
    if "object/inertia" in f:
        info["inertia"] = _column(f, "object/inertia", path, (3, 3))
    if "object/description" in f:
        info["description"] = _json_entry(f, "object/description", path)
    success = source = None
    if "qualities/flex/object_in_gripper" in g:
        success = _column(f, "grasps/qualities/flex/object_in_gripper", path,
                          (n,)).astype(bool)
        source = _text(g["qualities/flex/object_in_gripper"].attrs.get("source", ""))
    geometry = _json_entry(f, "gripper/geometry", path)
    if not isinstance(geometry, dict):
        raise ValueError(f"{path}: gripper/geometry must be a JSON object")
    gripper: dict[str, Any] = {"type": _text(_dataset(f, "gripper/type", path)),
                               "geometry": geometry}
    if max_width is not None:
        gripper["max_width"] = max_width
    if kind == "parallel_jaw":
        gripper["tcp_offset"] = tcp
        geometry.setdefault("tcp_offset", tcp)
    params = _json_entry(f, "meta/params", path)
    if not isinstance(params, dict):
        raise ValueError(f"{path}: meta/params must be a JSON object")
    params["meshgrasp_version"] = _text(_dataset(f, "meta/meshgrasp_version", path))
    return GraspFile(grasps=grasps, object_info=info, gripper=gripper, params=params,
                     success=success, success_source=source)


def read_qualities(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Every per-grasp column under ``grasps/qualities`` of a grasp file, whoever wrote it
    (``epsilon``, ``force_closure``, ``flex/object_in_gripper``, ``physics_*``,
    ``robust_*``, ...).

    Parameters
    ----------
    path : path-like
        A grasp file (:func:`write_grasp_file`).

    Returns
    -------
    columns : dict of str to (n,) numpy.ndarray
        Keyed by the path below ``grasps/qualities`` (``"flex/object_in_gripper"``); only
        one-dimensional datasets of one value per grasp.
    sources : dict of str to str
        The ``source`` attribute of the columns that have one.

    Raises
    ------
    ValueError
        Naming ``path``: not an HDF5 file, or no ``grasps/qualities/epsilon``.
    """
    import h5py

    path = pathlib.Path(path)
    columns: dict[str, np.ndarray] = {}
    sources: dict[str, str] = {}
    with _open_h5(path) as f:
        _check_scored(f, path, ("grasps/qualities/epsilon",))
        q = f["grasps/qualities"]
        n = q["epsilon"].shape[0]

        def visit(name: str, item: Any) -> None:
            if isinstance(item, h5py.Dataset) and item.shape == (n,):
                columns[name] = item[()]
                if "source" in item.attrs:
                    sources[name] = _text(item.attrs["source"])

        try:
            q.visititems(visit)
        except (KeyError, TypeError, OSError, RuntimeError) as exc:
            raise ValueError(f"{path} is a damaged grasp file ({hdf5_reason(exc)})") from None
    return columns, sources


def read_params(path: str | os.PathLike) -> tuple[dict, int]:
    """The generation parameters a grasp file was written with (``meta/params``, as
    stored) and how many grasps it holds, without reading the grasps.

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    ValueError
        Naming ``path``: not an HDF5 file (truncated, or another format), or without
        ``meta/params`` or ``grasps/qualities/epsilon``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.formats.graspfile import read_params, write_grasp_file
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> grasps = sample_antipodal_grasps(box, ParallelJawGripper(), 5, rng=0)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "box.h5"
    ...     _ = write_grasp_file(path, grasps, obj=box, gripper=ParallelJawGripper(),
    ...                          params={"seed": 0})
    ...     params, count = read_params(path)
    >>> params["seed"], count
    (0, 5)
    """
    path = pathlib.Path(path)
    with _open_h5(path) as f:
        try:
            params = _json_entry(f, "meta/params", path)
            count = len(_dataset(f, "grasps/qualities/epsilon", path))
        except (KeyError, TypeError, OSError, RuntimeError) as exc:
            raise ValueError(f"{path} is a damaged grasp file ({hdf5_reason(exc)})") from None
    if not isinstance(params, dict):
        raise ValueError(f"{path}: meta/params must be a JSON object")
    return params, count
