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
from typing import Any

import numpy as np

from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.grasps import Grasps
from meshgrasp.grippers import ParallelJawGripper

__all__ = ["read_grasp_npz", "write_grasp_npz"]


def write_grasp_npz(path: str | os.PathLike, grasps: Grasps, *, gripper: ParallelJawGripper,
                    params: dict[str, Any]) -> pathlib.Path:
    """Write ``grasps`` to ``path`` (the name kept as given), atomically.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp import Grasps, ParallelJawGripper
    >>> from meshgrasp.graspnpz import read_grasp_npz, write_grasp_npz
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
    ValueError
        Naming ``name``: the archive lacks a :class:`~meshgrasp.grasps.Grasps` column.
    """
    with np.load(path) as data:
        names = [f.name for f in dataclasses.fields(Grasps)]
        columns = {n: data[n] for n in names if n in data}
        # archives written before the base frame hold centred poses (offset 0)
        old = "tcp_offsets" not in columns and "poses" in columns
        if old:
            columns["tcp_offsets"] = np.zeros(len(columns["poses"]))
        missing = [n for n in names if n not in columns]
        if missing:
            raise ValueError(f"{name}: {path} lacks the Grasps arrays {missing}")
        grasps = Grasps(**columns)
        gripper_json = str(data["gripper"]) if "gripper" in data else "{}"
        params = json.loads(str(data["params"])) if "params" in data else {}
    geometry = json.loads(gripper_json) or {}
    if old:
        geometry.setdefault("tcp_offset", 0.0)
    return grasps, ParallelJawGripper.from_dict(geometry), params
