"""A dataset folder's format, manifest and lock (private to :mod:`meshgrasp.dataset`):
the folder layout is described there.
"""

from __future__ import annotations

import contextlib
import datetime
import functools
import hashlib
import json
import os
import pathlib
import struct
import sys
from collections.abc import Iterator
from typing import Any

from meshgrasp import __version__
from meshgrasp._files import atomic_path

__all__ = ["current_params", "dataset_of", "finished_files", "folder_lock", "list_grasp_files",
           "mesh_roots", "object_seed", "resolve_mesh"]

FORMAT = "meshgrasp-dataset/1"


#: What ``pose`` / ``grasps/transforms`` map, written into exported tables.
FRAME = ("object-from-gripper-base 4x4 (row-major in tables): +z approach, x closing, "
         "y = z cross x; the grasp centre at tcp_offset along +z (ACRONYM/GraspGen)")


UNITS = ("metres, kg; epsilon dimensionless (unit total normal force, torques divided by "
         "the object's characteristic length)")


# graspfile.SUCCESS_ANALYTIC (graspfile imports numpy: not at module level here)
_SUCCESS_ANALYTIC = "analytic:force_closure"


MANIFEST_INTERVAL = 2.0  # seconds between manifest rewrites while a run goes on


FINISHED = ("done", "no_grasps")  # statuses of an object whose grasp file exists


#: Parameters stored under another name by earlier versions: old key -> today's. Stored
#: parameters are read under today's names (an older dataset still resumes and loads) and
#: written under them.
RENAMED_PARAMS = {"contacts_per_set": "contacts"}


def current_params(params: dict) -> dict:
    """Stored generation parameters under today's names (:data:`RENAMED_PARAMS`), as a new
    dict."""
    out = dict(params)
    for old, new in RENAMED_PARAMS.items():
        if old in out and new not in out:
            out[new] = out.pop(old)
    return out


# ----------------------------------------------------------------------------- manifest
@contextlib.contextmanager
def _atomic_path(path: pathlib.Path) -> Iterator[str]:
    """A temporary file name beside ``path``, renamed to ``path`` when the block ends
    without an error (and deleted when it fails), so a file that exists is whole; its
    folder is created if missing."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:  # the normal mode of a new file, not mkstemp's 0600
        yield tmp


def _versions() -> dict[str, str]:
    """The versions a manifest records: Python, meshgrasp and the installed dependencies
    (a new dict each call; the lookups are made once per process)."""
    return dict(_installed_versions())


@functools.cache
def _installed_versions() -> tuple[tuple[str, str], ...]:
    # once: each lookup parses a METADATA file (the 11 took 40 ms, a third of a one-box
    # dataset run), and what is installed does not change under a running process
    from importlib import metadata

    out = {"python": sys.version.split()[0], "meshgrasp": __version__}
    for dist in ("numpy", "scipy", "trimesh", "python-fcl", "h5py", "coacd", "manifold3d",
                 "embreex", "pyemblite", "highspy", "clarabel"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return tuple(out.items())


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def _read_manifest(out_dir: pathlib.Path) -> dict | None:
    path = out_dir / "manifest.json"
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a meshgrasp dataset manifest (not UTF-8 text: "
                         "another file was written over it); move it away to start over") \
            from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON ({exc}); move it away to start over") \
            from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a meshgrasp dataset manifest (it holds a JSON "
                         f"{type(data).__name__}, not an object); move it away to start over")
    if data.get("format") != FORMAT:
        raise ValueError(f"{path} is not a meshgrasp dataset manifest")
    objects = data.setdefault("objects", [])
    if not isinstance(objects, list) or not all(
            isinstance(e, dict) and isinstance(e.get("key"), str)
            and isinstance(e.get("output"), str) for e in objects):
        raise ValueError(f"{path} is damaged: its objects must be a list of entries with a "
                         "key and an output; move it away to start over")
    if isinstance(data.get("params"), dict):
        data["params"] = current_params(data["params"])
    return data


def _stored(path: pathlib.Path) -> tuple[dict, int]:
    """The parameters a grasp file was made with (under today's names) and how many grasps
    it holds."""
    from meshgrasp.formats.graspfile import read_params  # imports numpy: not at module level

    params, count = read_params(path)
    return current_params(params), count


def _differences(old: dict, new: dict) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


@contextlib.contextmanager
def folder_lock(out: pathlib.Path, command: str = "generate") -> Iterator[None]:
    """One run per dataset folder: ``DIR/.lock`` holds the running process's id and the
    command that runs (``generate`` or ``simulate``), named in the refusal."""
    lock = out / ".lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            try:
                first, _, holder = lock.read_text().strip().partition("\n")
                pid = int(first or 0)
            except (OSError, ValueError):
                pid, holder = 0, ""
            if pid and _alive(pid):
                raise ValueError(f"{out} is in use by another {holder.strip() or 'meshgrasp'} "
                                 f"run (process {pid}); if it is gone, delete {lock}") from None
            lock.unlink(missing_ok=True)  # left by a killed run
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n{command}")
        break
    else:
        raise ValueError(f"could not lock {out}; delete {lock} if no run uses the folder")
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def object_seed(seed: int, key: str) -> Any:
    """The ``numpy.random.SeedSequence`` of object ``key`` under the global ``seed``."""
    import numpy as np

    words = struct.unpack("<4I", hashlib.sha256(key.encode("utf-8")).digest()[:16])
    return np.random.SeedSequence([int(seed), *words])


def mesh_roots(out_dir: str | os.PathLike) -> list[pathlib.Path]:
    """Folders to find a dataset's meshes under (``object/file`` is relative to them).

    The manifest's ``mesh_root_relative`` resolved against ``out_dir`` first (a dataset
    moved together with its meshes), then its absolute ``mesh_root``; those that exist.
    Empty when ``out_dir`` has no manifest or the manifest records no mesh root.
    """
    out = pathlib.Path(out_dir)
    try:
        manifest = _read_manifest(out)
    except ValueError:
        return []
    if manifest is None:
        return []
    roots = []
    if manifest.get("mesh_root_relative"):
        roots.append((out / manifest["mesh_root_relative"]).resolve())
    if manifest.get("mesh_root"):
        roots.append(pathlib.Path(manifest["mesh_root"]))
    seen: list[pathlib.Path] = []
    for r in roots:
        if r.is_dir() and r not in seen:
            seen.append(r)
    return seen


# ------------------------------------------------------------- grasp files and meshes
#: Suffixes of grasp files (HDF5), compared in lower case.
GRASP_FILE_SUFFIXES = (".h5", ".hdf5")


def finished_files(out_dir: str | os.PathLike) -> tuple[dict, list[tuple[str, pathlib.Path]]]:
    """The manifest of the dataset ``out_dir`` and ``(key, grasp file)`` of its finished
    objects (those whose file exists), in the manifest's order.

    Raises
    ------
    FileNotFoundError
        When ``out_dir`` holds no dataset (no manifest.json).
    ValueError
        When its manifest is not a meshgrasp dataset manifest.
    """
    out = pathlib.Path(out_dir)
    manifest = _read_manifest(out)
    if manifest is None:
        raise FileNotFoundError(f"{out} holds no dataset (no manifest.json)")
    found = []
    for entry in manifest["objects"]:
        path = out / entry["output"]
        if path.is_file():  # files are atomic: one that exists is finished
            found.append((entry["key"], path))
    return manifest, found


def list_grasp_files(dataset: str | os.PathLike) -> list[tuple[str, pathlib.Path]]:
    """``(key, grasp file)`` of every grasp file of ``dataset``, sorted by key.

    The rules, by what ``dataset`` is:

    - a file: that file, keyed by its stem (whatever its suffix: the reader judges it);
    - a dataset folder (it holds ``manifest.json``): its finished objects, keyed as in
      the manifest (:func:`finished_files`);
    - any other folder, of grasp files copied together: every ``.h5`` / ``.hdf5`` file
      (any case) under its ``grasps/`` folder when it has one, else under the folder
      itself, at any depth, hidden files (a name starting with ``.``) left out; keyed by
      the path below that folder without its suffix (``a/b.h5`` is ``a/b``).

    Parameters
    ----------
    dataset : path-like
        A grasp file, a dataset folder or a folder of grasp files.

    Returns
    -------
    list of (str, pathlib.Path)
        Empty when a folder holds no grasp file.

    Raises
    ------
    FileNotFoundError
        When ``dataset`` is neither a file nor a folder.
    ValueError
        When a dataset folder's manifest is damaged.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import list_grasp_files
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     for name in ("grasps/b.h5", "grasps/a/c.HDF5", "grasps/.hidden.h5", "notes.txt"):
    ...         (root / name).parent.mkdir(parents=True, exist_ok=True)
    ...         (root / name).touch()
    ...     found = [(key, path.name) for key, path in list_grasp_files(root)]
    >>> found
    [('a/c', 'c.HDF5'), ('b', 'b.h5')]
    """
    src = pathlib.Path(dataset)
    if src.is_file():
        return [(src.stem, src)]
    if not src.is_dir():
        raise FileNotFoundError(f"no dataset folder or grasp file at {src}")
    if (src / "manifest.json").is_file():
        return sorted(finished_files(src)[1], key=lambda entry: entry[0])
    root = src / "grasps" if (src / "grasps").is_dir() else src
    files = [p for p in root.rglob("*")
             if p.suffix.lower() in GRASP_FILE_SUFFIXES and not p.name.startswith(".")
             and p.is_file()]
    return sorted(((p.relative_to(root).with_suffix("").as_posix(), p) for p in files),
                  key=lambda entry: entry[0])


def dataset_of(path: str | os.PathLike) -> pathlib.Path | None:
    """The dataset folder ``path`` (a folder or a file) lies in: the nearest folder, itself
    or above it, that holds ``manifest.json``; None when there is none."""
    p = pathlib.Path(path).resolve()
    for folder in (p, *p.parents) if p.is_dir() else p.parents:
        if (folder / "manifest.json").is_file():
            return folder
    return None


def resolve_mesh(stored: str | os.PathLike, grasp_file: str | os.PathLike | None = None, *,
                 mesh_root: str | os.PathLike | None = None) -> pathlib.Path:
    """The mesh file that a grasp file names (its stored ``object/file``).

    Search order, the first candidate that is a file wins:

    1. ``stored`` itself, when it is absolute;
    2. ``mesh_root / stored``, when ``mesh_root`` is given;
    3. ``root / stored`` for each mesh root (:func:`mesh_roots`) of the dataset that
       ``grasp_file`` lies in (the nearest folder above it with ``manifest.json``);
    4. ``stored`` beside ``grasp_file``;
    5. ``stored`` relative to the working directory;
    6. the stored file's name beside ``grasp_file`` (meshes copied flat with the files).

    Steps 2 to 5 apply to a relative ``stored`` only, steps 3, 4 and 6 only with a
    ``grasp_file``.

    Parameters
    ----------
    stored : str or path-like
        The path the file stores (relative to its dataset's mesh root, or absolute).
    grasp_file : path-like, optional
        The grasp (or pose) file that stores it.
    mesh_root : path-like, optional
        The folder stored paths are relative to (a dataset moved without its meshes).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        When no candidate is a file, or nothing is stored: the message names the grasp
        file, the stored path and every candidate tried.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import resolve_mesh
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     root = pathlib.Path(tmp)
    ...     (root / "box.obj").touch()
    ...     same = resolve_mesh("box.obj", root / "box.h5") == root / "box.obj"
    >>> same
    True
    >>> resolve_mesh("gone.obj", "/nowhere/grasps/gone.h5")
    Traceback (most recent call last):
    ...
    FileNotFoundError: the object mesh of /nowhere/grasps/gone.h5 (gone.obj) is not found ...
    """
    where = f"of {grasp_file} " if grasp_file is not None else ""
    hint = ("give the folder the stored paths are relative to with --mesh-root DIR "
            "(mesh_root in Python), or the mesh with --mesh FILE where the command has it")
    if not str(stored or ""):
        raise FileNotFoundError(f"the object mesh {where}is not stored in it; {hint}")
    p = pathlib.Path(stored)
    candidates: list[pathlib.Path] = []
    if p.is_absolute():
        candidates.append(p)
    else:
        if mesh_root is not None:
            candidates.append(pathlib.Path(mesh_root) / p)
        if grasp_file is not None:
            folder = dataset_of(grasp_file)
            if folder is not None:
                candidates += [r / p for r in mesh_roots(folder)]
            candidates.append(pathlib.Path(grasp_file).parent / p)
        candidates.append(p)
    if grasp_file is not None:
        candidates.append(pathlib.Path(grasp_file).parent / p.name)
    tried: list[pathlib.Path] = []
    for c in candidates:
        if c.is_file():
            return c
        if c not in tried:
            tried.append(c)
    raise FileNotFoundError(f"the object mesh {where}({stored}) is not found (tried "
                            f"{', '.join(map(str, tried))}); {hint}")
