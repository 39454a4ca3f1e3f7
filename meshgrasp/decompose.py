"""Approximate convex decomposition with CoACD, cached on disk.

CoACD (Wei et al., "Approximate Convex Decomposition for 3D Meshes with Collision-Aware
Concavity and Tree Search", SIGGRAPH 2022) splits a mesh into convex parts. Its default
settings (resolution 2000, 150 MCTS iterations, 20 nodes, depth 3) take about a minute and
a gigabyte on a 4k-triangle mesh; the defaults here trade a coarser fit for speed:

==========================  ========  =======  ==========================================
parameter                   CoACD     here     why
==========================  ========  =======  ==========================================
threshold (concavity)       0.05      0.1      10 % of the size: parts for collision and
                                               display, not for a tight volume
preprocess_resolution       50        30       manifold remeshing voxels; coarse is fine
resolution (samples)        2000      500      concavity estimated from fewer samples
mcts_nodes                  20        10       fewer cutting planes tried per step
mcts_iterations             150       50       the main cost: a third of the tree search
mcts_max_depth              3         2        shallower look-ahead (depth 1 was slower:
                                               worse cuts, many more parts)
max_convex_hull             -1        32       caps the parts (collision cost grows with
                                               their number)
==========================  ========  =======  ==========================================

Measured here (2 cores shared with other jobs, so +/- 50 %): a 5120-triangle torus in
~2 s (8 parts), a 3036-triangle thin-walled mug with a handle in ~3.5 s (16 parts).
Finer settings (threshold 0.08, resolution 1000, 80 iterations of 15 nodes) took 20 s on
the same mug; CoACD's own defaults take about a minute on such meshes.

Results are cached as ``.npz`` files keyed by a SHA-256 of the mesh's vertex and face
bytes, every parameter and the CoACD version, so a second call with the same input does
not run CoACD. The folder is, in order: the ``cache_dir`` argument, the environment
variable ``MESHGRASP_CACHE_DIR``, ``$XDG_CACHE_HOME/meshgrasp/coacd``,
``~/.cache/meshgrasp/coacd``. Files are written to a temporary name and renamed, so a
cache file that exists is complete.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import pathlib
import tempfile
from typing import Any

import numpy as np

from meshgrasp._checks import check_int, check_positive

logger = logging.getLogger(__name__)

#: Bump when the cache file layout changes.
_CACHE_FORMAT = 1

DEFAULTS: dict[str, Any] = {
    "threshold": 0.1,
    "max_convex_hull": 32,
    "preprocess_mode": "auto",
    "preprocess_resolution": 30,
    "resolution": 500,
    "mcts_nodes": 10,
    "mcts_iterations": 50,
    "mcts_max_depth": 2,
    "pca": False,
    "merge": True,
    "decimate": False,
    "max_ch_vertex": 256,
    "extrude": False,
    "extrude_margin": 0.01,
    "apx_mode": "ch",
}


def default_cache_dir() -> pathlib.Path:
    """The cache folder used when no ``cache_dir`` is given (see the module docstring)."""
    env = os.environ.get("MESHGRASP_CACHE_DIR")
    if env:
        return pathlib.Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = pathlib.Path(xdg).expanduser() if xdg else pathlib.Path.home() / ".cache"
    return base / "meshgrasp" / "coacd"


def coacd_version() -> str:
    """The installed CoACD version ("unknown" when its metadata is missing)."""
    from importlib import metadata

    try:
        return metadata.version("coacd")
    except metadata.PackageNotFoundError:  # pragma: no cover - depends on the install
        return "unknown"


def cache_key(vertices: np.ndarray, faces: np.ndarray, params: dict[str, Any]) -> str:
    """SHA-256 hex digest of the mesh content, the parameters and the CoACD version."""
    h = hashlib.sha256()
    h.update(f"meshgrasp-coacd-{_CACHE_FORMAT}-{coacd_version()}\n".encode())
    h.update(json.dumps(params, sort_keys=True).encode())
    h.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(faces, dtype="<i8").tobytes())
    return h.hexdigest()


def decompose(mesh: Any, *, cache_dir: Any = None, seed: int = 0,
              threshold: float = DEFAULTS["threshold"],
              max_convex_hull: int = DEFAULTS["max_convex_hull"],
              preprocess_mode: str = DEFAULTS["preprocess_mode"],
              preprocess_resolution: int = DEFAULTS["preprocess_resolution"],
              resolution: int = DEFAULTS["resolution"],
              mcts_nodes: int = DEFAULTS["mcts_nodes"],
              mcts_iterations: int = DEFAULTS["mcts_iterations"],
              mcts_max_depth: int = DEFAULTS["mcts_max_depth"],
              pca: bool = DEFAULTS["pca"], merge: bool = DEFAULTS["merge"],
              decimate: bool = DEFAULTS["decimate"],
              max_ch_vertex: int = DEFAULTS["max_ch_vertex"],
              extrude: bool = DEFAULTS["extrude"],
              extrude_margin: float = DEFAULTS["extrude_margin"],
              apx_mode: str = DEFAULTS["apx_mode"]) -> tuple[Any, ...]:
    """Convex parts of ``mesh`` by CoACD, read from the disk cache when present.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        A validated mesh (finite vertices, non-empty; :func:`meshgrasp.load_object`
        checks this). CoACD aborts the process on an empty or NaN mesh, so this function
        checks again before calling it.
    cache_dir : str, os.PathLike, False or None
        Cache folder; None for :func:`default_cache_dir`, False to neither read nor write.
    seed : int
        CoACD's random seed: the same seed gives the same parts.
    threshold, max_convex_hull, preprocess_mode, preprocess_resolution, resolution, \
mcts_nodes, mcts_iterations, mcts_max_depth, pca, merge, decimate, max_ch_vertex, \
extrude, extrude_margin, apx_mode
        Passed to ``coacd.run_coacd``; defaults favour speed (module docstring).

    Returns
    -------
    tuple of trimesh.Trimesh
        Convex parts, metres, in the mesh's frame.
    """
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh):
        raise ValueError(f"mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(vertices) == 0 or len(faces) == 0:
        raise ValueError("mesh is empty: CoACD needs at least one triangle")
    if not np.isfinite(vertices).all():
        raise ValueError("mesh has NaN or infinite vertices")
    if not float(mesh.area) > 0:
        raise ValueError("mesh has no surface area")
    if preprocess_mode not in ("auto", "on", "off"):
        raise ValueError(f"preprocess_mode must be 'auto', 'on' or 'off', got "
                         f"{preprocess_mode!r}")
    if apx_mode not in ("ch", "box"):
        raise ValueError(f"apx_mode must be 'ch' or 'box', got {apx_mode!r}")
    if max_convex_hull != -1:
        check_int("max_convex_hull", max_convex_hull, minimum=1)
    params = {
        "seed": check_int("seed", seed, minimum=0),
        "threshold": check_positive("threshold", threshold),
        "max_convex_hull": int(max_convex_hull),
        "preprocess_mode": preprocess_mode,
        "preprocess_resolution": check_int("preprocess_resolution", preprocess_resolution,
                                           minimum=1),
        "resolution": check_int("resolution", resolution, minimum=1),
        "mcts_nodes": check_int("mcts_nodes", mcts_nodes, minimum=1),
        "mcts_iterations": check_int("mcts_iterations", mcts_iterations, minimum=1),
        "mcts_max_depth": check_int("mcts_max_depth", mcts_max_depth, minimum=1),
        "pca": bool(pca),
        "merge": bool(merge),
        "decimate": bool(decimate),
        "max_ch_vertex": check_int("max_ch_vertex", max_ch_vertex, minimum=4),
        "extrude": bool(extrude),
        "extrude_margin": check_positive("extrude_margin", extrude_margin, allow_zero=True),
        "apx_mode": apx_mode,
    }
    path = None
    if cache_dir is not False:
        folder = default_cache_dir() if cache_dir is None else pathlib.Path(cache_dir)
        path = folder / f"{cache_key(vertices, faces, params)}.npz"
        cached = _read_cache(path)
        if cached is not None:
            logger.debug("CoACD cache hit: %s", path)
            return tuple(trimesh.Trimesh(v, f, process=False) for v, f in cached)
    raw = _run_coacd(vertices, faces, params)
    if path is not None:
        _write_cache(path, raw)
    return tuple(trimesh.Trimesh(v, f, process=False) for v, f in raw)


def _run_coacd(vertices: np.ndarray, faces: np.ndarray,
               params: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    try:
        import coacd
    except ImportError as exc:  # pragma: no cover - coacd is a dependency
        raise ImportError("convex decomposition needs CoACD: pip install coacd") from exc
    # "error" is a valid spdlog level for coacd; an invalid level aborts the process.
    coacd.set_log_level("error")
    cmesh = coacd.Mesh(vertices, faces.astype(np.int32))
    result = coacd.run_coacd(cmesh, **params)
    parts = [(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64))
             for v, f in result if len(f) > 0]
    if not parts:
        raise ValueError("CoACD returned no convex parts for this mesh")
    logger.info("CoACD: %d parts from %d triangles", len(parts), len(faces))
    return parts


def _read_cache(path: pathlib.Path) -> list[tuple[np.ndarray, np.ndarray]] | None:
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            vertices, faces = data["vertices"], data["faces"]
            vcount, fcount = data["vertex_counts"], data["face_counts"]
    except Exception as exc:  # a damaged cache file is recomputed, not fatal
        logger.warning("ignoring unreadable CoACD cache file %s (%s)", path, exc)
        return None
    vsplit = np.cumsum(vcount)[:-1]
    fsplit = np.cumsum(fcount)[:-1]
    return list(zip(np.split(vertices, vsplit), np.split(faces, fsplit), strict=True))


def _write_cache(path: pathlib.Path, parts: list[tuple[np.ndarray, np.ndarray]]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem[:16], suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, vertices=np.vstack([v for v, _ in parts]),
                         faces=np.vstack([f for _, f in parts]),
                         vertex_counts=np.array([len(v) for v, _ in parts]),
                         face_counts=np.array([len(f) for _, f in parts]))
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError as exc:  # an unwritable cache costs time, not correctness
        logger.warning("could not write the CoACD cache file %s (%s)", path, exc)
