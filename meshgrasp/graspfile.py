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
``object/mass``                      float, kg (volume x density)
``object/inertia``                   (3, 3) float64, kg m^2, about ``object/com``, axes of
                                     the object frame (density given, watertight)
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
Files are written to a temporary name in the same folder and renamed when complete
(``os.replace``), so a file that exists is whole; it gets the mode of any new file
(``0o666`` less the umask). Files written from the same inputs are byte-identical (h5py
does not record creation times by default).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import pathlib
import secrets
from collections.abc import Iterator
from typing import Any

import numpy as np

from meshgrasp import __version__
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
        ``mass`` and ``inertia`` ((3, 3) array).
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
    geometry = gripper.to_dict() if hasattr(gripper, "to_dict") else {}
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
    gr["geometry"] = json.dumps(gripper.get("geometry", {}), sort_keys=True)

    m = f.create_group("meta")
    m["params"] = json.dumps(params, sort_keys=True, default=_json_default)
    m["meshgrasp_version"] = __version__


def _write_mass(o: Any, obj: Any, density: float | None) -> None:
    """ACRONYM's ``object/volume``, ``density``, ``mass``, ``inertia`` where they exist."""
    mesh = getattr(obj, "mesh", None)
    watertight = bool(getattr(obj, "watertight", False)) and mesh is not None
    if watertight and mesh is not None:
        o["volume"] = float(mesh.volume)
    if density is None:
        return
    o["density"] = float(density)
    if watertight and mesh is not None:
        o["mass"] = float(mesh.volume) * float(density)
        # trimesh's moment_inertia is for unit density, about the centre of mass
        o["inertia"] = np.asarray(mesh.moment_inertia, dtype=np.float64) * float(density)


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
    import h5py

    if not isinstance(grasps, Grasps | ContactSets):
        raise ValueError(f"grasps must be Grasps or ContactSets, got {type(grasps).__name__}")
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
    json.dumps(params, default=_json_default)  # fail before touching the disk
    with atomic_path(path, fsync=True) as tmp:
        with h5py.File(tmp, "w") as f:
            _write(f, grasps, obj, gripper_info, params, labels)
    return path


def _new_temp_file(path: pathlib.Path) -> str:
    """Create an empty, uniquely named hidden file ``.NAME.XXXXXXXX.tmp`` beside ``path``.

    It is created with mode ``0o666`` so that the kernel applies the umask (or the folder's
    default ACL) as for any new file: ``tempfile.mkstemp`` makes 0600 files, which the
    rename would keep, and reading the umask means setting it (``os.umask``), which races
    other threads of the process.
    """
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except FileExistsError:
            continue
        except OSError as exc:  # the error names the destination, not our temporary name
            raise _cannot_write(path, exc) from None
        return str(tmp)
    raise FileExistsError(f"could not create a temporary file beside {path}")


def _cannot_write(path: pathlib.Path, exc: OSError) -> OSError:
    """``exc`` (same class and errno) with a message about ``path`` itself."""
    folder = path.parent if str(path.parent) else pathlib.Path(".")
    if isinstance(exc, FileNotFoundError):
        why = f"the folder {folder} does not exist"
    elif isinstance(exc, NotADirectoryError):
        why = f"{folder} is not a folder"
    elif isinstance(exc, PermissionError):
        why = f"no permission to write in the folder {folder}"
    else:
        why = exc.strerror or str(exc)
    error = type(exc)(f"cannot write {path}: {why}")
    error.errno = exc.errno
    return error


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = False) -> Iterator[str]:
    """A temporary file name beside ``path`` (an existing empty file), renamed to ``path``
    when the block ends without an error and deleted when it fails, so a file that exists
    is whole. The file has the normal mode of a new file (``0o666`` less the umask).

    Parameters
    ----------
    path : path-like
        The destination; its folder must exist.
    fsync : bool
        Flush the file to disk before the rename makes it visible.

    Raises
    ------
    OSError
        The folder is missing or cannot be written (the message names ``path``, not the
        temporary name).
    """
    path = pathlib.Path(path)
    tmp = _new_temp_file(path)
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        try:
            os.replace(tmp, path)
        except OSError as exc:  # e.g. path is a folder
            raise _cannot_write(path, exc) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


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
        When the file lacks the ``grasps`` group or its qualities.
    """
    import h5py

    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no grasp file at {path}")
    with h5py.File(path, "r") as f:
        if "grasps/qualities/epsilon" not in f or "grasps/contacts" not in f:
            raise ValueError(f"{path} is not a meshgrasp grasp file (no grasps/qualities)")
        g = f["grasps"]
        kind = _text(g.attrs.get("kind", "parallel_jaw"))
        common = {"contacts": g["contacts"][()], "normals": g["normals"][()],
                  "force_closure": g["qualities/force_closure"][()].astype(bool),
                  "epsilon": g["qualities/epsilon"][()]}
        # files written before the base frame hold centred poses: offset 0
        tcp = float(f["gripper/tcp_offset"][()]) if "gripper/tcp_offset" in f else 0.0
        if kind == "parallel_jaw":
            poses = g["transforms"][()]
            grasps: Grasps | ContactSets = Grasps(
                poses=poses, widths=g["widths"][()], **common,
                tcp_offsets=np.full(len(poses), tcp))
        else:
            grasps = ContactSets(**common)
        o = f["object"]
        info = {"file": _text(o["file"][()]), "scale": float(o["scale"][()]),
                "center_of_mass": o["com"][()],
                "characteristic_length": float(o["characteristic_length"][()]),
                "name": _text(o["name"][()]), "watertight": bool(o["watertight"][()])}
        if "friction" in o:
            info["friction"] = float(o["friction"][()])
        for name in ("volume", "density", "mass"):
            if name in o:
                info[name] = float(o[name][()])
        if "inertia" in o:
            info["inertia"] = o["inertia"][()]
        success = source = None
        if "qualities/flex/object_in_gripper" in g:
            flex = g["qualities/flex/object_in_gripper"]
            success = flex[()].astype(bool)
            source = _text(flex.attrs.get("source", ""))
        gr = f["gripper"]
        gripper = {"type": _text(gr["type"][()]),
                   "geometry": json.loads(_text(gr["geometry"][()]))}
        if "max_width" in gr:
            gripper["max_width"] = float(gr["max_width"][()])
        if kind == "parallel_jaw":
            gripper["tcp_offset"] = tcp
            gripper["geometry"].setdefault("tcp_offset", tcp)
        params = json.loads(_text(f["meta/params"][()]))
        params["meshgrasp_version"] = _text(f["meta/meshgrasp_version"][()])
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
    """
    import h5py

    columns: dict[str, np.ndarray] = {}
    sources: dict[str, str] = {}
    with h5py.File(path, "r") as f:
        if "grasps/qualities/epsilon" not in f:
            raise ValueError(f"{path} is not a meshgrasp grasp file (no grasps/qualities)")
        q = f["grasps/qualities"]
        n = q["epsilon"].shape[0]

        def visit(name: str, item: Any) -> None:
            if isinstance(item, h5py.Dataset) and item.shape == (n,):
                columns[name] = item[()]
                if "source" in item.attrs:
                    sources[name] = _text(item.attrs["source"])

        q.visititems(visit)
    return columns, sources


def read_params(path: str | os.PathLike) -> tuple[dict, int]:
    """The generation parameters a grasp file was written with (``meta/params``, as
    stored) and how many grasps it holds, without reading the grasps.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.graspfile import read_params, write_grasp_file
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
    import h5py

    with h5py.File(path, "r") as f:
        params = json.loads(_text(f["meta/params"][()]))
        count = len(f["grasps/qualities/epsilon"])
    return params, count
