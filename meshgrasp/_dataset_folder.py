"""A dataset folder's format, manifest and lock (private to :mod:`meshgrasp.dataset`):
the folder layout is described there.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import pathlib
import struct
import sys
from collections.abc import Iterator
from typing import Any

from meshgrasp import __version__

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
    from meshgrasp.graspfile import atomic_path  # imports numpy: not at module level

    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:  # the normal mode of a new file, not mkstemp's 0600
        yield tmp


def _versions() -> dict[str, str]:
    from importlib import metadata


    out = {"python": sys.version.split()[0], "meshgrasp": __version__}
    for dist in ("numpy", "scipy", "trimesh", "python-fcl", "h5py", "coacd", "manifold3d",
                 "embreex", "pyemblite", "highspy", "clarabel"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return out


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
    from meshgrasp.graspfile import read_params  # imports numpy: not at module level

    params, count = read_params(path)
    return current_params(params), count


def _differences(old: dict, new: dict) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


@contextlib.contextmanager
def _folder_lock(out: pathlib.Path, command: str = "generate") -> Iterator[None]:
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
