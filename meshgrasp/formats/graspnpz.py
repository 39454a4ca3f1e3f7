"""Grasps as a plain numpy archive: what ``meshgrasp sample --out X.npz`` writes and
``meshgrasp view X.npz`` reads.

One array per :class:`~meshgrasp.grasps.Grasps` column (``poses``, ``widths``, ...), plus
``gripper`` (the gripper's ``to_dict()`` as JSON) and ``params`` (the sampling parameters
as JSON). The archive stores no mesh: give it to the reader. Archives written before the
base frame hold centred poses and no ``tcp_offsets``; they read with offset 0.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import pathlib
import zipfile
from typing import Any

import numpy as np

from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.frames import check_poses, check_widths
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

__all__ = ["read_grasp_npz", "write_grasp_npz"]


def write_grasp_npz(path: str | os.PathLike, grasps: Grasps, *, gripper: ParallelJawGripper,
                    params: dict[str, Any]) -> pathlib.Path:
    """Write ``grasps`` to ``path`` (the name kept as given), atomically.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp import Grasps, ParallelJawGripper
    >>> from meshgrasp.formats.graspnpz import read_grasp_npz, write_grasp_npz
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_grasp_npz(pathlib.Path(folder) / "g.npz", Grasps.empty(),
    ...                            gripper=ParallelJawGripper(), params={"seed": 0})
    ...     grasps, gripper, params = read_grasp_npz(path)
    >>> len(grasps), gripper == ParallelJawGripper(), params
    (0, True, {'seed': 0})
    """
    buffer = io.BytesIO()  # a file object: no ".npz" added; one atomic write of the bytes
    np.savez(buffer, **{f.name: getattr(grasps, f.name) for f in dataclasses.fields(grasps)},
             gripper=json_dumps(gripper.to_dict()), params=json_dumps(params))
    return write_bytes(path, buffer.getvalue())


def read_grasp_npz(path: str | os.PathLike, *, name: str = "path"
                   ) -> tuple[Grasps, ParallelJawGripper, dict[str, Any]]:
    """``(grasps, gripper, params)`` of an archive written by :func:`write_grasp_npz`.

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    ValueError
        Naming ``name`` and ``path``: not an ``.npz`` archive, a
        :class:`~meshgrasp.grasps.Grasps` column missing or of the wrong shape, poses that
        are not rigid transforms or widths outside ``[0, max_width]``
        (:func:`meshgrasp.frames.check_poses`, naming the pose's index), or a
        ``gripper`` or ``params`` entry that is not a JSON object.
    """
    where = f"{name}: {path}"
    if not pathlib.Path(path).is_file():
        raise FileNotFoundError(f"{where}: no such file")
    names = [f.name for f in dataclasses.fields(Grasps)]
    # numpy leaves the file open when it is not a zip archive: we open and close it
    with open(path, "rb") as fh:
        try:
            data = np.load(fh, allow_pickle=False)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"{where} is not a numpy .npz archive ({exc})") from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError(f"{where} is a single numpy array, not an .npz archive of "
                             "grasps")
        try:
            with data:
                columns = {n: np.asarray(data[n]) for n in names if n in data}
                gripper_json = str(data["gripper"]) if "gripper" in data else "{}"
                params_json = str(data["params"]) if "params" in data else "{}"
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"{where} is a damaged .npz archive ({exc})") from None
    # archives written before the base frame hold centred poses (offset 0)
    old = "tcp_offsets" not in columns and "poses" in columns
    if old:
        columns["tcp_offsets"] = np.zeros(len(columns["poses"]))
    missing = [n for n in names if n not in columns]
    if missing:
        raise ValueError(f"{where} lacks the Grasps arrays {missing}")
    geometry, params = _json_object(gripper_json, f"{where}: gripper"), \
        _json_object(params_json, f"{where}: params")
    if old:
        geometry.setdefault("tcp_offset", 0.0)
    gripper = ParallelJawGripper.from_dict(geometry)
    columns["poses"] = check_poses(columns["poses"], f"{where}: poses")
    n = len(columns["poses"])
    columns["widths"] = check_widths(columns["widths"], n, f"{where}: widths",
                                     gripper.max_width)
    for column, shape in (("contacts", (n, 2, 3)), ("normals", (n, 2, 3)),
                          ("force_closure", (n,)), ("epsilon", (n,)), ("tcp_offsets", (n,))):
        if columns[column].shape != shape:
            raise ValueError(f"{where}: {column} must have shape {shape}, got "
                             f"{columns[column].shape}")
    return Grasps(**columns), gripper, params


def _json_object(text: str, name: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name} is not valid JSON ({exc})") from None
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"{name} must be a JSON object, got {type(value).__name__}")
    return value
