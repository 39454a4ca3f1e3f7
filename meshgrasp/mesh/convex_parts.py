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

CoACD runs in a child process (``_coacd_child.py``): its C++ asserts abort the process
they run in (SIGABRT) on meshes it cannot handle, and here that ends the child only and
becomes a :class:`DecompositionError` naming the assertion. The child costs a Python start
and the numpy and CoACD imports, about 0.2 s per decomposition run (cache hits start none).

Results are cached as ``.npz`` files keyed by a SHA-256 of the mesh's vertex and face
bytes, every parameter and the CoACD version, so a second call with the same input does
not run CoACD. The folder is, in order: the ``cache_dir`` argument, the environment
variable ``MESHGRASP_CACHE_DIR``, ``$XDG_CACHE_HOME/meshgrasp/coacd``,
``~/.cache/meshgrasp/coacd``. Files are written to a temporary name and renamed, so a
cache file that exists is complete; one that is unreadable or inconsistent (part counts
that do not add up, a face index outside its part, NaN vertices) is ignored with a
warning, recomputed and replaced.
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
import pathlib
import tempfile
from typing import Any

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps

__all__ = ["DEFAULTS", "default_cache_dir", "coacd_version", "cache_key", "decompose",
           "DecompositionError"]

logger = logging.getLogger(__name__)

#: Bump when the cache file layout or the key changes (2: the key hashes the arrays'
#: shapes, so vertex and face bytes cannot run into each other).
_CACHE_FORMAT = 2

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
    """The cache folder used when no ``cache_dir`` is given (see the module docstring).

    Examples
    --------
    >>> import pathlib
    >>> from meshgrasp.mesh.convex_parts import default_cache_dir
    >>> isinstance(default_cache_dir(), pathlib.Path)
    True
    """
    env = os.environ.get("MESHGRASP_CACHE_DIR")
    if env:
        return pathlib.Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = pathlib.Path(xdg).expanduser() if xdg else pathlib.Path.home() / ".cache"
    return base / "meshgrasp" / "coacd"


def coacd_version() -> str:
    """The installed CoACD version ("unknown" when its metadata is missing).

    Examples
    --------
    >>> from meshgrasp.mesh.convex_parts import coacd_version
    >>> isinstance(coacd_version(), str)
    True
    """
    from importlib import metadata

    try:
        return metadata.version("coacd")
    except metadata.PackageNotFoundError:  # pragma: no cover - depends on the install
        return "unknown"


def cache_key(vertices: np.ndarray, faces: np.ndarray, params: dict[str, Any]) -> str:
    """SHA-256 hex digest of the mesh content, the parameters and the CoACD version.

    Examples
    --------
    The key changes with the parameters (and with the mesh and the CoACD version):

    >>> import trimesh
    >>> from meshgrasp.mesh.convex_parts import cache_key
    >>> box = trimesh.creation.box(extents=(0.05, 0.04, 0.1))
    >>> key = cache_key(box.vertices, box.faces, {"seed": 0})
    >>> len(key), key == cache_key(box.vertices, box.faces, {"seed": 1})
    (64, False)
    """
    vertices = np.ascontiguousarray(vertices, dtype="<f8")
    faces = np.ascontiguousarray(faces, dtype="<i8")
    h = hashlib.sha256()
    h.update(f"meshgrasp-coacd-{_CACHE_FORMAT}-{coacd_version()}\n".encode())
    h.update(json_dumps(params, sort_keys=True).encode())
    # the shapes first: without them, one vertex more and one face less (its bytes read as
    # floats) would hash the same bytes
    h.update(f"\n{vertices.shape} {faces.shape}\n".encode())
    h.update(vertices.tobytes())
    h.update(faces.tobytes())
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
        checks this). CoACD aborts on an empty or NaN mesh, so this function checks again
        before calling it; CoACD runs in a child process, so an abort on any other mesh
        is a :class:`DecompositionError`, never the end of the caller's process.
    cache_dir : str, os.PathLike, False or None
        Cache folder; None for :func:`default_cache_dir`, False to neither read nor write.
    seed : int
        CoACD's random seed: the same seed gives the same parts.
    max_convex_hull : int
        At most this many parts (-1: no cap). CoACD reaches it by merging parts, so it
        needs ``merge=True``: with ``merge=False`` only -1 is accepted (CoACD would ignore
        the cap; a torus it cuts into 8 parts stayed 8 with a cap of 4).
    max_ch_vertex : int
        At most this many vertices per part, **only with** ``decimate=True``; without it
        CoACD ignores the number (a 642-vertex sphere stays one 642-vertex part).
    threshold, preprocess_mode, preprocess_resolution, resolution, mcts_nodes, \
mcts_iterations, mcts_max_depth, pca, merge, decimate, extrude, extrude_margin, apx_mode
        Passed to ``coacd.run_coacd``; defaults favour speed (module docstring).

    Returns
    -------
    tuple of trimesh.Trimesh
        Convex parts, metres, in the mesh's frame.

    Raises
    ------
    ValueError
        For an invalid mesh or parameter.
    DecompositionError
        (a ``ValueError``) When the mesh is flat (its convex hull has no volume: no
        parts, as :attr:`meshgrasp.mesh.objects.GraspObject.parts` of a flat mesh), or
        when CoACD aborts, raises or gives no parts:
        ``convex decomposition failed: ... (try without --decompose)``.

    Examples
    --------
    A box is convex: one part, the box itself. The second call reads the cache file the
    first one wrote (CoACD, in its child process, runs once):

    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp.mesh.convex_parts import decompose
    >>> box = trimesh.creation.box(extents=(0.05, 0.04, 0.1))
    >>> with tempfile.TemporaryDirectory() as cache:
    ...     parts = decompose(box, cache_dir=cache)
    ...     again = decompose(box, cache_dir=cache)
    ...     files = [p.suffix for p in pathlib.Path(cache).iterdir()]
    >>> len(parts), parts[0].is_convex, files
    (1, True, ['.npz'])
    >>> round(float(parts[0].volume), 6)  # m^3: 0.05 x 0.04 x 0.1
    0.0002
    >>> bool((again[0].vertices == parts[0].vertices).all())
    True

    A mesh CoACD would abort on is refused before a child starts:

    >>> decompose(trimesh.Trimesh())
    Traceback (most recent call last):
    ...
    ValueError: mesh is empty: CoACD needs at least one triangle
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
        if not merge:
            raise ValueError(f"max_convex_hull={max_convex_hull} caps the parts only with "
                             "merge=True (CoACD merges parts to reach it); with merge=False "
                             "pass max_convex_hull=-1")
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
    if _is_flat(mesh):
        # CoACD's remeshing would give it a slab a voxel thick (1.4 mm for a 5 cm square)
        raise DecompositionError("convex decomposition failed: the mesh is flat (its convex "
                                 "hull has no volume), so it has no convex parts (try "
                                 "without --decompose)")
    raw = _run_coacd(vertices, faces, params)
    if path is not None:
        _write_cache(path, raw)
    return tuple(trimesh.Trimesh(v, f, process=False) for v, f in raw)


class DecompositionError(ValueError):
    """CoACD failed on a mesh: it aborted (a native assertion), raised, or gave no parts.

    A ``ValueError``: the mesh is one CoACD cannot decompose, and the command line prints
    the message as one line (exit status 2); ``generate`` records it for that object.

    Examples
    --------
    >>> from meshgrasp.mesh.convex_parts import DecompositionError
    >>> issubclass(DecompositionError, ValueError)
    True
    """


def _is_flat(mesh: Any) -> bool:
    """Whether the mesh's convex hull has no volume (the test of
    :func:`meshgrasp.mesh.objects.hull_parts`, so both paths call the same meshes flat)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        try:
            hull = mesh.convex_hull
            return len(hull.faces) == 0 or not hull.volume > 0
        except Exception:  # qhull fails on flat input
            return True


#: The script that runs CoACD in a child process (see :func:`_run_coacd`).
_CHILD_SCRIPT = pathlib.Path(__file__).with_name("_coacd_child.py")


def _run_coacd(vertices: np.ndarray, faces: np.ndarray,
               params: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    """CoACD's parts of the mesh, run in a child process so that a native abort (CoACD's
    C++ asserts call ``abort()``) ends the child, not the caller; the child's exit status
    and last stderr line become a :class:`DecompositionError`. The child costs a Python
    start and the numpy and CoACD imports (about 0.2 s), small beside CoACD itself."""
    import importlib.util
    import subprocess
    import sys

    if importlib.util.find_spec("coacd") is None:  # pragma: no cover - coacd is a dependency
        raise ImportError("convex decomposition needs CoACD: pip install coacd")
    if not sys.executable:  # pragma: no cover - embedded interpreters
        raise DecompositionError("convex decomposition failed: no Python interpreter to run "
                                 "CoACD in (try without --decompose)")
    env = dict(os.environ)
    # the child imports numpy and coacd from where this process does
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    with tempfile.TemporaryDirectory(prefix="meshgrasp-coacd-") as folder:
        np.savez(pathlib.Path(folder) / "input.npz",
                 vertices=np.ascontiguousarray(vertices, dtype=np.float64),
                 faces=np.ascontiguousarray(faces, dtype=np.int64),
                 params=np.array(json_dumps(params)))
        # -P: the script's own folder (meshgrasp/) must not shadow top-level modules
        # our pid: the child ends when this process does (_coacd_child.py)
        done = subprocess.run([sys.executable, "-P", str(_CHILD_SCRIPT), folder,
                               str(os.getpid())],
                              stdin=subprocess.DEVNULL, capture_output=True, env=env,
                              check=False)
        if done.returncode != 0:
            raise DecompositionError(_failure_message(done.returncode, done.stderr))
        try:
            with np.load(pathlib.Path(folder) / "output.npz", allow_pickle=False) as data:
                found = _checked_parts(data)
        except (OSError, ValueError, KeyError) as exc:
            found = f"its output could not be read ({exc})"
    if isinstance(found, str):
        if found == "no parts":
            found = "CoACD returned no convex parts for this mesh"
        raise DecompositionError(f"convex decomposition failed: {found} "
                                 "(try without --decompose)")
    logger.info("CoACD: %d parts from %d triangles", len(found), len(faces))
    return found


def _failure_message(returncode: int, stderr: bytes) -> str:
    """``convex decomposition failed: ...`` from the child's exit status and stderr."""
    import re
    import signal

    lines = [line.strip() for line in stderr.decode(errors="replace").splitlines()
             if line.strip()]
    detail = lines[-1] if lines else ""
    if detail.startswith("what():") and len(lines) > 1:  # an uncaught C++ exception
        detail = f"{lines[-2]}: {detail[len('what():'):].strip()}"
    # glibc's assertion line carries the whole C++ signature: keep file:line and the test
    assertion = re.search(r"([^\s/:]+:\d+):.*\b(Assertion\b.*)", detail)
    if assertion:
        detail = f"{assertion.group(1)}: {assertion.group(2)}"
    if len(detail) > 300:
        detail = detail[:297] + "..."
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        what = f"CoACD crashed ({name}{': ' + detail if detail else ''})"
        if -returncode == signal.SIGKILL:
            what += ", perhaps out of memory"
    elif returncode == 1 and detail:
        what = f"CoACD raised {detail}"
    else:
        what = f"CoACD exited with status {returncode}{': ' + detail if detail else ''}"
    return f"convex decomposition failed: {what} (try without --decompose)"


def _checked_parts(data: Any) -> list[tuple[np.ndarray, np.ndarray]] | str:
    """Parts from an npz of stacked ``vertices``, ``faces``, ``vertex_counts`` and
    ``face_counts`` (the cache and the child's output), or what is wrong with it.

    Every part needs finite vertices, at least one face and face indices into its own
    vertices; the counts must add up to the stacked arrays. Returns the string
    ``"no parts"`` when the file holds none.
    """
    vertices = np.asarray(data["vertices"])
    faces = np.asarray(data["faces"])
    vcount = np.asarray(data["vertex_counts"])
    fcount = np.asarray(data["face_counts"])
    if vertices.dtype.kind != "f" or vertices.ndim != 2 or vertices.shape[1] != 3:
        return f"vertices are {vertices.dtype} {vertices.shape}, not (n, 3) floats"
    if faces.dtype.kind not in "iu" or faces.ndim != 2 or faces.shape[1] != 3:
        return f"faces are {faces.dtype} {faces.shape}, not (f, 3) integers"
    for name, count in (("vertex_counts", vcount), ("face_counts", fcount)):
        if count.dtype.kind not in "iu" or count.ndim != 1 or (count < 0).any():
            return f"{name} is not a list of counts"
    if len(vcount) != len(fcount):
        return f"{len(vcount)} vertex counts but {len(fcount)} face counts"
    if len(vcount) == 0:
        return "no parts"
    if vcount.sum() != len(vertices) or fcount.sum() != len(faces):
        return (f"the counts add up to {int(vcount.sum())} vertices and {int(fcount.sum())} "
                f"faces, the arrays hold {len(vertices)} and {len(faces)}")
    if (fcount == 0).any():
        return "a part has no faces"
    if not np.isfinite(vertices).all():
        return "NaN or infinite vertices"
    # each part's face indices must lie in [0, its vertex count)
    limit = np.repeat(vcount, fcount)[:, None]
    if faces.min() < 0 or (faces >= limit).any():
        return "a face index outside its part's vertices"
    vertices = vertices.astype(np.float64, copy=False)
    faces = faces.astype(np.int64, copy=False)
    return list(zip(np.split(vertices, np.cumsum(vcount)[:-1]),
                    np.split(faces, np.cumsum(fcount)[:-1]), strict=True))


def _read_cache(path: pathlib.Path) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """The cached parts, or None when there is no file or it is corrupt (with a warning;
    the caller recomputes and overwrites it)."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            found = _checked_parts(data)
    except Exception as exc:  # a damaged cache file is recomputed, not fatal
        found = f"unreadable: {exc}"
    if isinstance(found, str):
        logger.warning("ignoring corrupt CoACD cache file %s (%s); recomputing it", path, found)
        return None
    return found


def _write_cache(path: pathlib.Path, parts: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Write the parts to ``path`` atomically (:func:`meshgrasp._files.write_bytes`: a
    hidden temporary file renamed over it, with the mode of a new file, ``0o666`` less the
    umask, so the other users of a shared cache folder can read it); an unwritable cache
    (read-only, full, not a folder) is a warning naming the file, not an error."""
    buffer = io.BytesIO()
    np.savez(buffer, vertices=np.vstack([v for v, _ in parts]),
             faces=np.vstack([f for _, f in parts]),
             vertex_counts=np.array([len(v) for v, _ in parts]),
             face_counts=np.array([len(f) for _, f in parts]))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes(path, buffer.getvalue())
    except OSError as exc:  # an unwritable cache costs time, not correctness
        logger.warning("could not write the CoACD cache file %s (%s)", path, exc)
