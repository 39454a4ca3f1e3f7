"""A dataset folder as one table (private to :mod:`meshgrasp.dataset`, which exports
:func:`load`, :func:`export_parquet`, :func:`filter_rows` and :func:`contact_pair_ids`).
"""

from __future__ import annotations

import math
import os
import pathlib
from typing import Any

from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset.folder import (
    _SUCCESS_ANALYTIC,
    FRAME,
    UNITS,
    _read_manifest,
    finished_files,
)
from meshgrasp.outputs import check_output_file

__all__ = ["grasp_files", "load", "contact_pair_ids", "filter_rows", "check_min_epsilon",
           "export_parquet"]


# -------------------------------------------------------------------------------- load
def grasp_files(out_dir: str | os.PathLike) -> list[tuple[str, pathlib.Path]]:
    """``(key, grasp file)`` of a dataset's finished objects, in the manifest's (key) order.

    Raises
    ------
    FileNotFoundError
        When ``out_dir`` holds no dataset (no manifest.json).
    """
    return finished_files(out_dir)[1]


def load(out_dir: str | os.PathLike) -> dict[str, Any]:
    """Every grasp of a dataset as one table, objects in key order, grasps in file order.

    Parameters
    ----------
    out_dir : path-like
        A folder written by :func:`generate`.

    Returns
    -------
    dict of str to numpy.ndarray
        Columns, N = total grasps: ``object`` (N,) str (the key), ``grasp`` (N,) int (index
        in its file), ``pair`` (N,) int (the contact pair's index in its object, in order of
        first appearance: the approach angles of one pair share it, and its epsilon),
        ``scale`` (N,) and ``friction`` (N,) float, ``force_closure`` (N,) bool,
        ``object_in_gripper`` (N,) bool (the files' success label: force closure unless a
        physics check ran), ``epsilon`` (N,) float, ``contacts`` (N, k, 3), ``normals``
        (N, k, 3) and, for jaw grasps, ``pose`` (N, 4, 4) (object from gripper BASE;
        ``tcp_offset`` (N,) along its +z to the grasp centre) and ``width`` (N,), metres.
        Where a physics check ran (``generate --physics``, ``simulate``), its columns too
        (:mod:`meshgrasp.dataset.physics_labels`): ``physics_held`` (N,) bool (the verdict),
        ``physics_held_fraction`` (N,) float (the share of the trials that held),
        ``physics_drift`` (N,) m, ``physics_rotation`` (N,) rad,
        ``physics_time_of_loss`` (N,) s and ``physics_contacts`` (N, 2) int; rows of a
        file that holds no physics labels have held False, NaN and contacts -1.
        A dataset with no grasps yet (no finished object, or none with grasps) gives the
        same columns with N = 0.

    Raises
    ------
    FileNotFoundError
        ``out_dir`` holds no dataset (no ``manifest.json``).

    Notes
    -----
    A pandas ``DataFrame`` takes one-dimensional columns only: flatten the others to one
    array per row, ``pandas.DataFrame({k: list(v) if v.ndim > 1 else v for k, v in
    load(DIR).items()})``, or read the Parquet table of :func:`export_parquet`
    (``pandas.read_parquet(FILE)``; polars and DuckDB read it too).
    """
    import numpy as np

    from meshgrasp.formats.graspfile import read_grasp_file
    from meshgrasp.grasps import Grasps

    out = pathlib.Path(out_dir)
    parts: dict[str, list[np.ndarray]] = {}
    manifest, finished = finished_files(out)
    files = []  # each file read (naming it when it cannot be) before its physics columns
    for key, path in finished:
        gf = read_grasp_file(path)
        files.append((key, path, gf, _physics_columns(path)))
    simulated = bool(manifest["params"].get("physics")) or any(
        phys is not None for *_, phys in files)
    for key, path, gf, phys in files:
        g, n = gf.grasps, len(gf.grasps)
        success = g.force_closure if gf.success is None else gf.success
        cols = {"object": np.full(n, key, dtype=object), "grasp": np.arange(n),
                "pair": contact_pair_ids(g.contacts),
                "scale": np.full(n, gf.object_info["scale"]),
                "friction": np.full(n, gf.object_info.get("friction", np.nan)),
                "force_closure": g.force_closure, "object_in_gripper": success,
                "epsilon": g.epsilon, "contacts": g.contacts, "normals": g.normals}
        if isinstance(g, Grasps):
            cols["pose"], cols["width"] = g.poses, g.widths
            cols["tcp_offset"] = g.tcp_offsets
        if manifest["params"].get("metrics"):
            from meshgrasp.dataset.metric_columns import read_metric_columns

            cols.update(read_metric_columns(path))
        if simulated:
            cols.update(phys if phys is not None and len(phys["physics_held"]) == n
                        else _no_physics(n))
        for name, col in cols.items():
            parts.setdefault(name, []).append(col)
    if not parts:  # nothing finished yet (or every object failed): no rows, same columns
        table = _empty_table(manifest["params"])
        return {**table, **_no_physics(0)} if simulated else table
    table = {name: np.concatenate(cols) for name, cols in parts.items()}
    table["object"] = table["object"].astype(str)
    return table


#: The physics columns of :func:`load` (``grasps/qualities/<name>`` in a grasp file).
PHYSICS_COLUMNS = ("physics_held", "physics_held_fraction", "physics_drift",
                   "physics_rotation", "physics_time_of_loss", "physics_contacts")


def _physics_columns(path: pathlib.Path) -> dict[str, Any] | None:
    """The physics columns of one grasp file, or None when it holds no physics labels;
    ``physics_held_fraction`` of labels written before it existed is the verdict."""
    import h5py
    import numpy as np

    with h5py.File(path, "r") as f:
        q = f.get("grasps/qualities")
        if q is None or "physics_held" not in q:
            return None
        cols = {c: q[c][()] for c in PHYSICS_COLUMNS if c in q}
    cols["physics_held"] = np.asarray(cols["physics_held"], dtype=bool)
    cols.setdefault("physics_held_fraction", cols["physics_held"].astype(np.float64))
    n = len(cols["physics_held"])
    return {c: cols.get(c, _no_physics(n)[c]) for c in PHYSICS_COLUMNS}


def _no_physics(n: int) -> dict[str, Any]:
    """Physics columns of ``n`` rows without labels: held False, NaN, contacts -1."""
    import numpy as np

    return {"physics_held": np.zeros(n, dtype=bool),
            **{c: np.full(n, np.nan) for c in PHYSICS_COLUMNS[1:5]},
            "physics_contacts": np.full((n, 2), -1, dtype=np.int64)}


def contact_pair_ids(contacts: Any) -> Any:
    """(n,) int64: the index of each row's contact set among the distinct sets of
    ``contacts (n, k, 3)``, numbered in order of first appearance (the approach angles of
    one antipodal pair get the same id)."""
    import numpy as np

    c = np.ascontiguousarray(contacts, dtype=np.float64)
    if len(c) == 0:
        return np.zeros(0, dtype=np.int64)
    c = c.reshape(len(c), -1)
    _, first, inverse = np.unique(c, axis=0, return_index=True, return_inverse=True)
    # np.unique numbers the sets in sorted order; renumber them by first appearance
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[inverse.ravel()].astype(np.int64)


def check_min_epsilon(min_epsilon: float | None) -> float | None:
    """``min_epsilon`` of the export filters, checked: ``None`` (no filter) or a finite
    float >= 0. Every export checks it at its entry, before the dataset is read.

    Raises
    ------
    ValueError
        Naming ``min_epsilon``: not a number, NaN, infinite or negative.
    """
    from meshgrasp._checks import check_positive

    if min_epsilon is None:
        return None
    return check_positive("min_epsilon", min_epsilon, allow_zero=True)


def filter_rows(table: dict[str, Any], *, only_closure: bool = False,
                min_epsilon: float | None = None) -> dict[str, Any]:
    """The rows of a :func:`load` table that pass the export filters.

    Parameters
    ----------
    table : dict of str to numpy.ndarray
    only_closure : bool
        Keep force-closure grasps only.
    min_epsilon : float, optional
        Keep grasps with ``epsilon >= min_epsilon`` only (>= 0; checked before the table
        is looked at, so an empty table refuses a bad value too).
    """
    return _kept_rows(table, only_closure, check_min_epsilon(min_epsilon))


def _kept_rows(table: dict[str, Any], only_closure: bool,
               min_epsilon: float | None) -> dict[str, Any]:
    """:func:`filter_rows` with ``min_epsilon`` already checked (the exports check it at
    their entry, once, and filter object by object)."""
    import numpy as np

    keep = np.ones(len(table["epsilon"]), dtype=bool)
    if only_closure:
        keep &= np.asarray(table["force_closure"], dtype=bool)
    if min_epsilon is not None:
        keep &= np.asarray(table["epsilon"]) >= min_epsilon
    return {name: col[keep] for name, col in table.items()}


def _empty_table(params: dict) -> dict[str, Any]:
    """The columns of :func:`load` with no rows, shaped by the dataset's parameters."""
    import numpy as np

    jaw = params["sampler"] == "antipodal"
    k = 2 if jaw else int(params["contacts"])
    table = {"object": np.array([], dtype=str), "grasp": np.arange(0),
             "pair": np.arange(0), "scale": np.zeros(0), "friction": np.zeros(0),
             "force_closure": np.zeros(0, dtype=bool),
             "object_in_gripper": np.zeros(0, dtype=bool), "epsilon": np.zeros(0),
             "contacts": np.zeros((0, k, 3)), "normals": np.zeros((0, k, 3))}
    if jaw:
        table["pose"], table["width"] = np.zeros((0, 4, 4)), np.zeros(0)
        table["tcp_offset"] = np.zeros(0)
    if params.get("metrics"):
        from meshgrasp.dataset.metric_columns import COLUMNS

        table.update({c: np.zeros(0) for m in params["metrics"] for c in COLUMNS[m]})
    return table


def export_parquet(out_dir: str | os.PathLike, path: str | os.PathLike, *,
                   only_closure: bool = False,
                   min_epsilon: float | None = None) -> pathlib.Path:
    """Write every grasp of a dataset to one Parquet file (for pandas, polars, DuckDB).

    Columns are those of :func:`load`; ``pose`` (row-major 4 x 4), ``contacts`` and
    ``normals`` (k x 3, row-major) and ``physics_contacts`` (2) are fixed-size lists of
    float64 (``pose`` has 16;
    DuckDB reads them as ``DOUBLE[16]`` arrays). The file's key-value metadata holds
    ``meshgrasp:frame`` (what ``pose`` maps), ``meshgrasp:units``, ``meshgrasp:gripper``
    (JSON), ``meshgrasp:mesh_root`` (the folder the meshes were found under),
    ``meshgrasp:object_in_gripper`` (the success label's source) and
    ``meshgrasp:params`` (JSON). A dataset with no grasps gives a file with these
    columns and no rows. Needs pyarrow (``pip install 'meshgrasp[parquet]'``). Written
    atomically.

    Parameters
    ----------
    out_dir : path-like
        A folder written by :func:`generate`.
    path : path-like
        The Parquet file to write (its folder is created if missing).
    only_closure, min_epsilon
        Row filters (:func:`filter_rows`).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    min_epsilon = check_min_epsilon(min_epsilon)  # before the dataset is read
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("export_parquet needs pyarrow: pip install 'meshgrasp[parquet]'") \
            from exc
    # before the dataset is read; never over one of the dataset's own files
    path = check_output_file("path", path, datasets=[out_dir])
    table = _kept_rows(load(out_dir), only_closure, min_epsilon)
    n = len(table["epsilon"])
    arrays = {}
    for name, col in table.items():
        if name == "object":
            arrays[name] = pa.array(col.tolist(), type=pa.string()).dictionary_encode()
        elif col.ndim > 1:
            flat = col.reshape(n, math.prod(col.shape[1:]))  # not -1: n may be 0
            arrays[name] = pa.FixedSizeListArray.from_arrays(
                pa.array(flat.ravel(), type=pa.float64()), flat.shape[1])
        else:
            arrays[name] = pa.array(col)
    manifest = _read_manifest(pathlib.Path(out_dir)) or {}
    params = manifest.get("params", {})
    metadata = {"meshgrasp:frame": FRAME, "meshgrasp:units": UNITS,
                "meshgrasp:gripper": json_dumps(params.get("gripper"), sort_keys=True),
                "meshgrasp:mesh_root": str(manifest.get("mesh_root", "")),
                "meshgrasp:object_in_gripper": str(manifest.get("object_in_gripper",
                                                                _SUCCESS_ANALYTIC)),
                "meshgrasp:params": json_dumps(params, sort_keys=True)}
    sink = pa.BufferOutputStream()  # in memory, then one atomic write: a full disk
    pq.write_table(pa.table(arrays).replace_schema_metadata(metadata), sink)  # is 1 line
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_bytes(path, sink.getvalue().to_pybytes())
