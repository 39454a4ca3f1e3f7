"""Grasp datasets over object sets: parallel, resumable generation and one-table loading.

:func:`generate` samples and scores grasps on every object of a set and writes one HDF5
file per object in ACRONYM's layout (:mod:`meshgrasp.graspfile`); :func:`load` and
:func:`export_parquet` turn a dataset folder into one table.

Dataset folder
--------------
::

    DIR/manifest.json      parameters, package versions, seed, objects and their status
                           (rewritten atomically, at most every 2 s and at the end)
    DIR/failures.jsonl     one JSON line per failed attempt: key, file, status
                           ("failed", "timeout", "crashed"), error_type, message
    DIR/grasps/KEY.h5      one grasp file per finished object ("/" in KEY becomes "__")
    DIR/.lock              while a run goes on (one run per folder; a stale lock left by
                           a killed run is taken over)

Objects
-------
``objects`` items (mixed freely) are mesh files, folders (every mesh file below them,
recursively: .obj .stl .ply .off .glb .gltf), glob patterns (``"meshes/**/*.obj"``), or
manifest files:

- ``.json``: a list (or ``{"objects": [...]}``) of paths or of objects
  ``{"file": PATH, "scale": S, "friction": MU, "key": NAME}`` (all but ``file`` optional);
- ``.csv``: a header row with a ``file`` column and optional ``scale``, ``friction``,
  ``key`` columns (empty cells take the defaults);
- ``.txt``: one path per line, ``#`` comments and blank lines ignored.

Relative paths in a manifest are relative to the manifest's folder. A per-object scale or
friction wins over the ``scale``/``friction`` arguments, which apply to every other object.

Each object has a KEY that names it in the dataset: its path relative to the folder or
glob root it was found under (for a single file or a manifest entry: the file name), without
the suffix, or the manifest's ``key``. Keys must be unique.

Reproducibility
---------------
Object KEY's generator is ``numpy.random.default_rng(SeedSequence([seed, *w]))`` with ``w``
the first four little-endian uint32 words of ``sha256(KEY)``. It depends on nothing else,
so the files are byte-identical whatever the number of workers, the executor, the order
or the interruptions.

Resume, failures, crashes and timeouts
--------------------------------------
A finished object is one whose grasp file exists (files are written atomically). Running
:func:`generate` again on the same folder skips finished objects and does the rest,
including objects that failed before; it refuses (``ValueError``) when an existing file
was made with other parameters, unless ``overwrite=True``, which regenerates everything.
A bad object (unreadable or broken mesh, an exception in sampling) is recorded in
``failures.jsonl`` and the manifest and never stops the run. With the process executor a
worker that dies (a native abort, a segfault, the OOM killer) breaks the pool: the pool is
recreated and the objects that were in flight are retried one at a time in a fresh pool, so
only the object that kills its worker again is marked ``"crashed"``. ``timeout`` (seconds
per object) is enforced inside the worker with ``SIGALRM`` (process and serial executors),
and, as a backstop for native code that never returns to Python, by the parent, which kills
the pool's workers ``max(5, timeout / 2)`` seconds after the deadline; with Dask the parent
stops waiting (the task is cancelled; a running thread cannot be killed). Killing the main
process loses at most the objects in flight.

Executors
---------
``"process"`` (default): ``concurrent.futures.ProcessPoolExecutor`` with the ``spawn``
context, ``max_tasks_per_child`` tasks per worker process and ``OMP_NUM_THREADS=1`` (also
OpenBLAS and MKL) in every worker, so CoACD and BLAS do not oversubscribe the cores.
``"dask"``: ``distributed.Client(scheduler).get_executor()`` (``pip install
meshgrasp[dask]``); ``scheduler`` is an address (``"tcp://host:8786"``), a ``Client`` or a
cluster object, or None for a local cluster of ``workers`` single-threaded processes.
``"serial"``: in this process, one object after the other (debugging, profiling).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import dataclasses
import datetime
import glob
import hashlib
import json
import logging
import os
import pathlib
import signal
import struct
import sys
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

# numpy and the meshing stack are imported inside functions: a spawned worker imports this
# module first and must set its thread-count variables before numpy/OpenMP start.

logger = logging.getLogger(__name__)

__all__ = ["ObjectSpec", "DatasetSummary", "resolve_objects", "object_seed", "generate",
           "load", "export_parquet"]

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
MANIFEST_SUFFIXES = (".json", ".csv", ".txt")
FORMAT = "meshgrasp-dataset/1"
MANIFEST_INTERVAL = 2.0  # seconds between manifest rewrites while a run goes on
SAMPLERS = ("antipodal", "contacts")
EXECUTORS = ("process", "dask", "serial")
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
# Output-affecting parameters: a resumed run must match them (workers, executor, timeout
# and progress do not change any file).
_PARAM_KEYS = ("sampler", "grasps_per_object", "seed", "gripper", "decompose",
               "decompose_options", "sampler_options", "contacts_per_set")


# ------------------------------------------------------------------------------ objects
@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    """One object of a dataset.

    Attributes
    ----------
    key : str
        Unique name in the dataset (see the module docstring); names the output file.
    file : str
        Absolute path of the mesh file.
    scale : float
        Source units to metres.
    friction : float
        Coulomb friction coefficient used to score its grasps.
    """

    key: str
    file: str
    scale: float
    friction: float

    @property
    def output_name(self) -> str:
        """File name of its grasp file under ``DIR/grasps/``."""
        return self.key.replace("/", "__") + ".h5"


def _is_glob(text: str) -> bool:
    return any(c in text for c in "*?[")


def _key_of(path: pathlib.Path, root: pathlib.Path | None) -> str:
    rel = path.relative_to(root) if root is not None else pathlib.Path(path.name)
    return rel.with_suffix("").as_posix()


def _number(name: str, value: Any, where: str) -> float | None:
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {name} must be a number, got {value!r}") from exc
    if not v == v or v < 0 or v == float("inf") or (name == "scale" and v == 0):
        raise ValueError(f"{where}: {name} must be finite and "
                         f"{'> 0' if name == 'scale' else '>= 0'}, got {value!r}")
    return v


def _manifest_entries(path: pathlib.Path) -> list[dict[str, Any]]:
    """Entries ``{"file", "scale"?, "friction"?, "key"?}`` of an object manifest file."""
    suffix = path.suffix.lower()
    if suffix == ".json":
        data = json.loads(path.read_text())
        if isinstance(data, dict):
            data = data.get("objects")
        if not isinstance(data, list):
            raise ValueError(f"{path}: a JSON object manifest must be a list of objects "
                             "or {\"objects\": [...]}")
        entries = [{"file": e} if isinstance(e, str) else e for e in data]
    elif suffix == ".csv":
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames is None or "file" not in reader.fieldnames:
                raise ValueError(f"{path}: a CSV object manifest needs a header row with a "
                                 "'file' column")
            entries = [dict(row) for row in reader]
    else:
        lines = (ln.split("#", 1)[0].strip() for ln in path.read_text().splitlines())
        entries = [{"file": ln} for ln in lines if ln]
    for i, e in enumerate(entries):
        if not isinstance(e, dict) or not e.get("file"):
            raise ValueError(f"{path}: entry {i} has no 'file'")
    return entries


def resolve_objects(objects: str | os.PathLike | Iterable[str | os.PathLike], *,
                    scale: float | None = None, friction: float = 0.5) -> list[ObjectSpec]:
    """Expand files, folders, globs and manifest files into object specs, sorted by key.

    Parameters
    ----------
    objects : path-like or iterable of path-like
        See the module docstring for what each item may be.
    scale : float, optional
        Scale for objects without their own (default 1.0: files are in metres).
    friction : float
        Friction for objects without their own.

    Returns
    -------
    list of ObjectSpec

    Raises
    ------
    FileNotFoundError
        A named file or folder does not exist.
    ValueError
        A glob or folder matches no mesh, a manifest is malformed, or two objects share a
        key or an output file.
    """
    if isinstance(objects, str | os.PathLike):
        objects = [objects]
    default_scale = 1.0 if scale is None else float(_number("scale", scale, "scale") or 0)
    default_friction = float(_number("friction", friction, "friction") or 0)
    specs: list[ObjectSpec] = []

    def add(path: pathlib.Path, key: str, s: float | None, f: float | None) -> None:
        specs.append(ObjectSpec(key=key, file=str(path.resolve()),
                                scale=default_scale if s is None else s,
                                friction=default_friction if f is None else f))

    for item in objects:
        text = os.fspath(item)
        path = pathlib.Path(text)
        if _is_glob(text):
            prefix = text[:min(text.find(c) for c in "*?[" if c in text)]
            root = pathlib.Path(prefix) if prefix.endswith(os.sep) else pathlib.Path(
                prefix).parent
            found = sorted(pathlib.Path(p) for p in glob.glob(text, recursive=True)
                           if pathlib.Path(p).suffix.lower() in MESH_SUFFIXES
                           and pathlib.Path(p).is_file())
            if not found:
                raise ValueError(f"objects: the pattern {text!r} matches no mesh file")
            for p in found:
                add(p, _key_of(p, root), None, None)
        elif path.is_dir():
            found = sorted(p for p in path.rglob("*")
                           if p.suffix.lower() in MESH_SUFFIXES and p.is_file())
            if not found:
                raise ValueError(f"objects: the folder {text!r} holds no mesh file "
                                 f"({', '.join(MESH_SUFFIXES)})")
            for p in found:
                add(p, _key_of(p, path), None, None)
        elif not path.exists():
            raise FileNotFoundError(f"objects: no such file or folder: {text}")
        elif path.suffix.lower() in MANIFEST_SUFFIXES:
            for i, e in enumerate(_manifest_entries(path)):
                where = f"{path} entry {i}"
                p = pathlib.Path(e["file"])
                p = p if p.is_absolute() else path.parent / p
                if not p.is_file():
                    raise FileNotFoundError(f"{where}: no such file: {p}")
                key = str(e["key"]) if e.get("key") else _key_of(p, None)
                add(p, key, _number("scale", e.get("scale"), where),
                    _number("friction", e.get("friction"), where))
        else:
            add(path, _key_of(path, None), None, None)

    for attr in ("key", "output_name"):
        seen: dict[str, str] = {}
        for spec in specs:
            other = seen.setdefault(getattr(spec, attr), spec.file)
            if other != spec.file:
                raise ValueError(f"objects: {other} and {spec.file} share the {attr} "
                                 f"{getattr(spec, attr)!r}; give them keys in a manifest")
    unique = {s.key: s for s in specs}  # the same file named twice counts once
    return sorted(unique.values(), key=lambda s: s.key)


def object_seed(seed: int, key: str) -> Any:
    """The ``numpy.random.SeedSequence`` of object ``key`` under the global ``seed``."""
    import numpy as np

    words = struct.unpack("<4I", hashlib.sha256(key.encode("utf-8")).digest()[:16])
    return np.random.SeedSequence([int(seed), *words])


# ------------------------------------------------------------------------------ worker
@dataclasses.dataclass(frozen=True)
class _Task:
    spec: ObjectSpec
    params: dict  # _PARAM_KEYS plus the object's entries: what the file records
    out_path: str
    timeout: float | None


class _ObjectTimeout(BaseException):
    """Raised by the SIGALRM handler (a BaseException: library code must not swallow it)."""


def _init_worker() -> None:
    """Process-pool initializer: one OpenMP/BLAS thread, then the imports (so that import
    time is not charged to the first object's stages or its timeout)."""
    for var in _THREAD_VARS:
        os.environ[var] = "1"
    try:  # warm up: the lazy imports of loading, sampling, scoring and writing
        import trimesh

        import meshgrasp.graspfile  # noqa: F401
        from meshgrasp.grippers import ParallelJawGripper
        from meshgrasp.objects import load_object
        from meshgrasp.sampling import sample_antipodal_grasps

        box = load_object(trimesh.creation.box(extents=(0.04, 0.04, 0.04)))
        sample_antipodal_grasps(box, ParallelJawGripper(), 1, rng=0)
    except Exception:  # noqa: BLE001 - never let warm-up break the pool; objects will tell
        logger.debug("worker warm-up failed", exc_info=True)


def _file_params(spec: ObjectSpec, params: dict) -> dict:
    return {**params, "key": spec.key, "file": spec.file, "scale": spec.scale,
            "friction": spec.friction}


def _run_object(task: _Task, work: Callable[[_Task, float], dict] | None = None) -> dict:
    """Load, sample, score and write one object; failures are returned, not raised.

    ``work`` replaces :func:`_generate_object` (tests inject slow or crashing work).
    """
    import multiprocessing

    package_logger = logging.getLogger("meshgrasp")
    if multiprocessing.parent_process() is not None:  # a worker (Dask's too), not the user's
        for var in _THREAD_VARS:
            os.environ.setdefault(var, "1")
        if not package_logger.handlers:  # no stray stderr lines: warnings go to the manifest
            package_logger.addHandler(logging.NullHandler())
    collector = _Collector()
    package_logger.addHandler(collector)
    try:
        result = _run_object_timed(task, work)
    finally:
        package_logger.removeHandler(collector)
    if collector.messages:
        result["warnings"] = collector.messages[:20]
    return result


class _Collector(logging.Handler):
    """Keeps the warnings logged while one object runs (they go into its manifest entry)."""

    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []
        self.thread = threading.get_ident()  # Dask runs other objects in other threads

    def emit(self, record: logging.LogRecord) -> None:
        if record.thread == self.thread:
            self.messages.append(record.getMessage())


def _run_object_timed(task: _Task, work: Callable[[_Task, float], dict] | None) -> dict:
    start = time.perf_counter()
    use_alarm = (task.timeout is not None and hasattr(signal, "setitimer")
                 and threading.current_thread() is threading.main_thread())
    old_handler = None
    if use_alarm:
        def on_alarm(signum: int, frame: Any) -> None:
            raise _ObjectTimeout

        old_handler = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, float(task.timeout or 0))
    try:
        return (work or _generate_object)(task, start)
    except _ObjectTimeout:
        return _failure(task.spec, "timeout", "TimeoutError",
                        f"object took more than {task.timeout:g} s", start)
    except Exception as exc:  # a bad object is a value, never the end of the run
        logger.debug("object %s failed", task.spec.key, exc_info=True)
        return _failure(task.spec, "failed", type(exc).__name__, str(exc) or repr(exc), start,
                        tb=traceback.format_exc(limit=-3))
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, old_handler)


def _generate_object(task: _Task, start: float) -> dict:
    import numpy as np

    from meshgrasp.graspfile import write_grasp_file
    from meshgrasp.objects import load_object

    spec, params = task.spec, task.params
    rng = np.random.default_rng(object_seed(params["seed"], spec.key))
    seconds: dict[str, float] = {}
    t = time.perf_counter()
    obj = load_object(spec.file, scale=spec.scale, decompose=params["decompose"],
                      decompose_options=params["decompose_options"] or None,
                      name=spec.key.rsplit("/", 1)[-1])
    seconds["load"] = time.perf_counter() - t
    options = dict(params["sampler_options"] or {})
    stats: dict[str, Any] = {}
    t = time.perf_counter()
    if params["sampler"] == "antipodal":
        from meshgrasp.grippers import ParallelJawGripper
        from meshgrasp.sampling import sample_antipodal_grasps

        gripper: Any = ParallelJawGripper.from_dict(params["gripper"])
        sampled: Any = sample_antipodal_grasps(
            obj, gripper, params["grasps_per_object"], friction=spec.friction, rng=rng,
            return_stats=True, **options)
        grasps, sampling_stats = sampled
        stats = sampling_stats.to_dict()
    else:
        from meshgrasp.sampling import sample_contact_sets

        gripper = None
        grasps = sample_contact_sets(obj, params["contacts_per_set"],
                                     params["grasps_per_object"], friction=spec.friction,
                                     rng=rng, **options)
    seconds["sampling"] = time.perf_counter() - t
    t = time.perf_counter()
    write_grasp_file(task.out_path, grasps, obj=obj, gripper=gripper,
                     params=_file_params(spec, params))
    seconds["write"] = time.perf_counter() - t
    seconds["total"] = time.perf_counter() - start
    return {"key": spec.key, "status": "done", "num_grasps": len(grasps),
            "num_force_closure": int(np.count_nonzero(grasps.force_closure)),
            "seconds": seconds, "sampler_stats": stats}


def _failure(spec: ObjectSpec, status: str, error_type: str, message: str,
             start: float | None = None, tb: str | None = None) -> dict:
    out: dict[str, Any] = {"key": spec.key, "status": status, "error_type": error_type,
                           "message": message}
    if start is not None:
        out["seconds"] = {"total": time.perf_counter() - start}
    if tb:
        out["traceback"] = tb
    return out


# --------------------------------------------------------------------------- executors
class _SerialExecutor(cf.Executor):
    """Runs each task at submission, in this process (no isolation)."""

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> cf.Future:
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller like a pool would
            fut.set_exception(exc)
        return fut


def _process_pool(workers: int, max_tasks_per_child: int | None) -> cf.Executor:
    import multiprocessing

    return cf.ProcessPoolExecutor(max_workers=workers,
                                  mp_context=multiprocessing.get_context("spawn"),
                                  initializer=_init_worker,
                                  max_tasks_per_child=max_tasks_per_child)


def _kill_pool(pool: cf.Executor) -> None:
    """Kill a process pool's workers (a hung native call ignores everything else)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            proc.kill()
        except Exception:  # noqa: BLE001 - already gone
            pass
    pool.shutdown(wait=False, cancel_futures=True)


def _dask_client(scheduler: Any, workers: int) -> tuple[Any, list[Any]]:
    """A distributed Client for ``scheduler`` and what to close afterwards."""
    try:
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("executor='dask' needs Dask distributed: "
                          "pip install 'meshgrasp[dask]'") from exc
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if scheduler is None:
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        return client, [client, cluster]
    client = distributed.Client(scheduler)
    return client, [client]


def _run_tasks(tasks: Sequence[_Task], *, executor: str, workers: int, scheduler: Any,
               max_tasks_per_child: int | None, on_result: Callable[[dict], None],
               fn: Callable[[_Task], dict] = _run_object) -> None:
    """Run ``fn`` on every task and hand each result (done or failure) to ``on_result``, once.

    ``fn`` must be picklable (a module-level function) for the process and Dask executors.
    """
    queue: deque[_Task] = deque(tasks)
    suspects: deque[_Task] = deque()  # in flight when a worker died: retried one by one
    closers: list[Any] = []
    if executor == "dask":
        client, closers = _dask_client(scheduler, workers)
        slots = max(1, sum(client.nthreads().values()))

        def make() -> cf.Executor:
            return client.get_executor()
    elif executor == "process":
        slots = workers

        def make() -> cf.Executor:
            return _process_pool(workers, max_tasks_per_child)
    else:
        slots = 1

        def make() -> cf.Executor:
            return _SerialExecutor()

    pool = make()
    inflight: dict[cf.Future, tuple[_Task, float, bool]] = {}

    def submit(task: _Task, isolated: bool) -> None:
        inflight[pool.submit(fn, task)] = (task, time.monotonic(), isolated)

    try:
        while queue or suspects or inflight:
            if suspects:
                if not inflight:
                    submit(suspects.popleft(), True)
            else:
                while queue and len(inflight) < slots:
                    submit(queue.popleft(), False)
            done, _ = cf.wait(list(inflight), timeout=0.5, return_when=cf.FIRST_COMPLETED)
            broken = killed = False
            for fut in done:
                task, _, isolated = inflight.pop(fut)
                try:
                    on_result(fut.result())
                except cf.process.BrokenProcessPool:
                    broken = True
                    if isolated:
                        on_result(_failure(task.spec, "crashed", "WorkerCrash",
                                           "the worker process died while on this object "
                                           "(a native abort, segfault or out of memory), "
                                           "also when retried alone"))
                    else:
                        suspects.append(task)
                except cf.CancelledError:
                    queue.appendleft(task)
                except Exception as exc:  # noqa: BLE001 - e.g. dask's KilledWorker
                    crashed = type(exc).__name__ == "KilledWorker"
                    on_result(_failure(task.spec, "crashed" if crashed else "failed",
                                       "WorkerCrash" if crashed else type(exc).__name__,
                                       str(exc) or repr(exc)))
            now = time.monotonic()
            for fut, (task, started, _) in list(inflight.items()):
                limit = task.timeout
                if limit is None or now - started < limit + max(5.0, limit / 2):
                    continue
                del inflight[fut]
                on_result(_failure(task.spec, "timeout", "TimeoutError",
                                   f"object took more than {limit:g} s (worker killed)"))
                if executor == "process":
                    killed = True
                else:
                    fut.cancel()
            if broken or killed:
                # The pool is gone. After a crash, whoever was in flight is a suspect and
                # is retried alone; after a timeout kill the others are innocent.
                others = [task for task, _, _ in inflight.values()]
                if broken:
                    suspects.extend(others)
                else:
                    queue.extendleft(reversed(others))
                inflight.clear()
                _kill_pool(pool)
                pool = make()
    finally:
        if executor == "process":
            if inflight:
                _kill_pool(pool)
            else:
                pool.shutdown(wait=True)
        for c in closers:
            c.close()


# ----------------------------------------------------------------------------- manifest
def _atomic_write_text(path: pathlib.Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _versions() -> dict[str, str]:
    from importlib import metadata

    from meshgrasp import __version__

    out = {"python": sys.version.split()[0], "meshgrasp": __version__}
    for dist in ("numpy", "scipy", "trimesh", "python-fcl", "h5py", "coacd", "manifold3d",
                 "embreex", "highspy", "clarabel"):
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
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON ({exc}); move it away to start over") \
            from exc
    if data.get("format") != FORMAT:
        raise ValueError(f"{path} is not a meshgrasp dataset manifest")
    return data


def _stored_params(path: pathlib.Path) -> dict:
    import h5py

    with h5py.File(path, "r") as f:
        raw = f["meta/params"][()]
    return json.loads(raw.decode() if isinstance(raw, bytes) else raw)


def _differences(old: dict, new: dict) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


# ----------------------------------------------------------------------------- summary
@dataclasses.dataclass(frozen=True)
class DatasetSummary:
    """What a :func:`generate` run did.

    Attributes
    ----------
    out_dir : pathlib.Path
        The dataset folder.
    objects : int
        Objects requested.
    done : int
        Objects generated in this run.
    skipped : int
        Objects already finished before this run (resumed).
    failed, timeouts, crashed : int
        Objects that failed with an error, ran out of time, or killed their worker.
    grasps : int
        Grasps written in this run.
    force_closure : int
        Of those, grasps in force closure.
    seconds : float
        Wall time of the run.
    stage_seconds : dict of str to float
        Worker seconds summed over the objects generated: ``load``, ``sampling`` (the
        sampler call), ``write``, ``total``, and the sampler's own stages as
        ``sampling/<stage>`` (antipodal: sample, rays, pairs, collision, scoring).
    failures : tuple of dict
        The failures of this run (key, status, error_type, message).
    warned : int
        Objects generated with warnings (e.g. an open mesh); the messages are in their
        manifest entries.
    """

    out_dir: pathlib.Path
    objects: int
    done: int
    skipped: int
    failed: int
    timeouts: int
    crashed: int
    grasps: int
    force_closure: int
    seconds: float
    stage_seconds: dict
    failures: tuple
    warned: int = 0

    @property
    def grasps_per_second(self) -> float:
        """Grasps written per wall-clock second in this run."""
        return self.grasps / self.seconds if self.seconds > 0 else 0.0

    def table(self) -> str:
        """A plain-text summary table."""
        fc = self.force_closure / self.grasps if self.grasps else 0.0
        rows = [("objects", f"{self.objects}"), ("generated", f"{self.done}"),
                ("already done (skipped)", f"{self.skipped}"), ("failed", f"{self.failed}"),
                ("timed out", f"{self.timeouts}"), ("worker crashed", f"{self.crashed}"),
                ("with warnings", f"{self.warned}"),
                ("grasps written", f"{self.grasps}"), ("force closure", f"{fc:.1%}"),
                ("wall time", f"{self.seconds:.1f} s"),
                ("grasps per second", f"{self.grasps_per_second:.1f}")]
        width = max(len(r[0]) for r in rows)
        lines = [f"{name:<{width}}  {value}" for name, value in rows]
        lines += [f"  {f['status']}: {f['key']}: {f['error_type']}: {f['message']}"
                  for f in self.failures[:20]]
        if len(self.failures) > 20:
            lines.append(f"  ... and {len(self.failures) - 20} more in failures.jsonl")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- generate
def generate(objects: Any, out_dir: str | os.PathLike, *, grasps_per_object: int = 100,
             sampler: str = "antipodal", workers: int = 1, executor: str = "process",
             scheduler: Any = None, seed: int = 0, scale: float | None = None,
             friction: float = 0.5, gripper: Any = None, contacts_per_set: int = 3,
             sampler_options: dict | None = None, decompose: bool = False,
             decompose_options: dict | None = None, timeout: float | None = None,
             overwrite: bool = False, max_tasks_per_child: int | None = 100,
             progress: bool = True) -> DatasetSummary:
    """Sample and score grasps on every object and write a dataset folder.

    Parameters
    ----------
    objects : path-like or iterable of path-like
        Mesh files, folders, glob patterns and manifest files (module docstring).
    out_dir : path-like
        The dataset folder (created if missing; resumed if it holds a dataset).
    grasps_per_object : int
        ``count`` passed to the sampler: collision-free grasps wanted per object
        (antipodal; fewer when the object has fewer) or contact sets per object.
    sampler : {"antipodal", "contacts"}
        :func:`meshgrasp.sample_antipodal_grasps` with a parallel-jaw gripper, or
        :func:`meshgrasp.sample_contact_sets` with ``contacts_per_set`` contacts.
    workers : int
        Worker processes (process executor; local Dask cluster size).
    executor : {"process", "dask", "serial"}
        Where objects run (module docstring).
    scheduler : str, distributed.Client, cluster or None
        Dask only: the scheduler address or client; None starts a local cluster.
    seed : int
        Global seed (>= 0); each object's generator derives from it and the object's key.
    scale : float, optional
        Source units to metres for objects without their own scale (default 1).
    friction : float
        Friction coefficient for objects without their own.
    gripper : ParallelJawGripper or dict, optional
        The gripper (antipodal sampler); default ``ParallelJawGripper()``.
    contacts_per_set : int
        Contacts per set for the contacts sampler.
    sampler_options : dict, optional
        Extra JSON-able keyword arguments for the sampler (e.g. ``approach_angles``).
    decompose : bool
        Convex decomposition with CoACD at load (cached); see :func:`meshgrasp.load_object`.
    decompose_options : dict, optional
        Passed to :func:`meshgrasp.load_object`.
    timeout : float, optional
        Seconds allowed per object (module docstring); None: no limit.
    overwrite : bool
        Regenerate every object even when the folder holds files made with other
        parameters (their files are deleted first).
    max_tasks_per_child : int or None
        Objects a worker process handles before it is replaced (process executor).
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    DatasetSummary

    Raises
    ------
    ValueError
        Bad parameters, or (without ``overwrite``) ``out_dir`` holds grasps made with other
        parameters.
    """
    from meshgrasp._checks import check_int, check_positive

    grasps_per_object = check_int("grasps_per_object", grasps_per_object, minimum=1)
    workers = check_int("workers", workers, minimum=1)
    seed = check_int("seed", seed, minimum=0)
    contacts_per_set = check_int("contacts_per_set", contacts_per_set, minimum=1)
    if sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {SAMPLERS}, got {sampler!r}")
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise ValueError("scheduler is only used with executor='dask'")
    if timeout is not None:
        timeout = check_positive("timeout", timeout)
    if max_tasks_per_child is not None:
        max_tasks_per_child = check_int("max_tasks_per_child", max_tasks_per_child, minimum=1)
    gripper_dict = None
    if sampler == "antipodal":
        from meshgrasp.grippers import ParallelJawGripper

        if gripper is None:
            gripper = ParallelJawGripper()
        elif isinstance(gripper, dict):
            gripper = ParallelJawGripper.from_dict(gripper)
        gripper_dict = gripper.to_dict()
    params = {"sampler": sampler, "grasps_per_object": grasps_per_object, "seed": seed,
              "gripper": gripper_dict, "decompose": bool(decompose),
              "decompose_options": dict(decompose_options or {}),
              "sampler_options": dict(sampler_options or {}),
              "contacts_per_set": contacts_per_set if sampler == "contacts" else None}
    # Round-trip through JSON so comparisons with stored params see the same types.
    params = json.loads(json.dumps(params))
    specs = resolve_objects(objects, scale=scale, friction=friction)
    if not specs:
        raise ValueError("objects: no objects given")

    out = pathlib.Path(out_dir)
    grasp_dir = out / "grasps"
    grasp_dir.mkdir(parents=True, exist_ok=True)
    with _folder_lock(out):
        return _generate_locked(specs, out, params, workers=workers, executor=executor,
                                scheduler=scheduler, timeout=timeout, overwrite=overwrite,
                                max_tasks_per_child=max_tasks_per_child, progress=progress)


@contextlib.contextmanager
def _folder_lock(out: pathlib.Path) -> Iterator[None]:
    """One run per dataset folder: ``DIR/.lock`` holds the running process's id."""
    lock = out / ".lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and _alive(pid):
                raise ValueError(f"{out} is in use by another generate run (process {pid}); "
                                 f"if it is gone, delete {lock}") from None
            lock.unlink(missing_ok=True)  # left by a killed run
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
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


def _generate_locked(specs: list[ObjectSpec], out: pathlib.Path, params: dict, *,
                     workers: int, executor: str, scheduler: Any, timeout: float | None,
                     overwrite: bool, max_tasks_per_child: int | None,
                     progress: bool) -> DatasetSummary:
    seed = params["seed"]
    grasp_dir = out / "grasps"
    for stale in grasp_dir.glob(".*.tmp"):  # left by a killed run: never a finished file
        stale.unlink(missing_ok=True)
    old = _read_manifest(out)
    if old is not None and not overwrite and old.get("params") != params:
        raise ValueError(
            f"{out} holds a dataset made with other parameters "
            f"({'; '.join(_differences(old.get('params', {}), params))}); "
            "pass overwrite=True (--overwrite) to regenerate it, or use another folder")

    entries: dict[str, dict] = {}
    if old is not None and not overwrite:
        entries = {e["key"]: e for e in old.get("objects", [])}
    tasks: list[_Task] = []
    mismatched: list[str] = []
    skipped = 0
    for spec in specs:
        path = grasp_dir / spec.output_name
        entry = {"key": spec.key, "file": spec.file, "scale": spec.scale,
                 "friction": spec.friction, "output": f"grasps/{spec.output_name}"}
        previous = entries.get(spec.key, {})
        if path.exists() and overwrite:
            path.unlink()
        if path.exists():
            stored = _stored_params(path)
            expected = _file_params(spec, params)
            stored = {k: v for k, v in stored.items() if k in expected}
            if stored != expected:
                mismatched.append(f"{spec.key} ({'; '.join(_differences(stored, expected))})")
                continue
            skipped += 1
            entries[spec.key] = {**previous, **entry, "status": "done"}
        else:
            entries[spec.key] = {**entry, "status": "pending"}
            tasks.append(_Task(spec=spec, params=params, out_path=str(path), timeout=timeout))
    if mismatched:
        raise ValueError(f"{out} holds grasp files made with other parameters: "
                         f"{', '.join(mismatched[:5])}{' ...' if len(mismatched) > 5 else ''}; "
                         "pass overwrite=True (--overwrite) to regenerate them")

    manifest = {"format": FORMAT, "params": params, "seed": seed,
                "created": (old or {}).get("created", _now()) if not overwrite else _now(),
                "updated": _now(), "versions": _versions(),
                "run": {"workers": workers, "executor": executor, "timeout": timeout,
                        "started": _now()},
                "objects": []}

    last_write = [0.0]

    def write_manifest(force: bool = True) -> None:
        # Throttled while running: a big manifest rewritten per object would cost more
        # than the objects; it is a record, the grasp files are the truth on resume.
        if not force and time.monotonic() - last_write[0] < MANIFEST_INTERVAL:
            return
        manifest["updated"] = _now()
        manifest["objects"] = [entries[k] for k in sorted(entries)]
        _atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=1) + "\n")
        last_write[0] = time.monotonic()

    failures_path = out / "failures.jsonl"
    if overwrite:
        failures_path.unlink(missing_ok=True)
    write_manifest()

    counts = {"done": 0, "failed": 0, "timeout": 0, "crashed": 0, "grasps": 0, "fc": 0,
              "warned": 0}
    stage_seconds: dict[str, float] = {}
    failures: list[dict] = []
    started = time.perf_counter()
    bar = _progress_bar(len(tasks), progress)
    if skipped:
        logger.info("%d of %d objects already done in %s", skipped, len(specs), out)

    def on_result(result: dict) -> None:
        key = result["key"]
        entry = entries[key]
        for stale in ("error_type", "message", "warnings", "num_grasps", "num_force_closure",
                      "sampler_stats", "seconds"):  # from an earlier attempt
            entry.pop(stale, None)
        entry.update({k: v for k, v in result.items() if k not in ("key", "traceback")})
        status = result["status"]
        if status == "done":
            counts["done"] += 1
            counts["grasps"] += result["num_grasps"]
            counts["fc"] += result["num_force_closure"]
            counts["warned"] += bool(result.get("warnings"))
            sampler_seconds = (result.get("sampler_stats") or {}).get("seconds", {})
            stages = {**result["seconds"], **{f"sampling/{k}": v for k, v in
                                               sampler_seconds.items() if k != "total"}}
            for stage, s in stages.items():
                stage_seconds[stage] = stage_seconds.get(stage, 0.0) + s
        else:
            counts[status] += 1
            record = {"key": key, "file": entry["file"], "status": status,
                      "error_type": result["error_type"], "message": result["message"],
                      "time": _now()}
            failures.append(record)
            with open(failures_path, "a") as fh:
                fh.write(json.dumps(record) + "\n")
            logger.warning("%s %s: %s: %s", key, status, result["error_type"],
                           result["message"])
        write_manifest(force=False)
        if bar is not None:
            elapsed = time.perf_counter() - started
            bar.set_postfix_str(f"{counts['grasps'] / max(elapsed, 1e-9):.0f} grasps/s, "
                                f"{len(failures)} failed", refresh=False)
            bar.update(1)

    try:
        _run_tasks(tasks, executor=executor, workers=workers, scheduler=scheduler,
                   max_tasks_per_child=max_tasks_per_child, on_result=on_result)
    finally:
        write_manifest()
        if bar is not None:
            bar.close()
    return DatasetSummary(out_dir=out, objects=len(specs), done=counts["done"], skipped=skipped,
                          failed=counts["failed"], timeouts=counts["timeout"],
                          crashed=counts["crashed"], grasps=counts["grasps"],
                          force_closure=counts["fc"], seconds=time.perf_counter() - started,
                          stage_seconds=stage_seconds, failures=tuple(failures),
                          warned=counts["warned"])


def _progress_bar(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="obj", file=sys.stderr, desc="objects", dynamic_ncols=True)


# -------------------------------------------------------------------------------- load
def _finished_files(out_dir: pathlib.Path) -> list[tuple[str, pathlib.Path]]:
    manifest = _read_manifest(out_dir)
    if manifest is None:
        raise FileNotFoundError(f"{out_dir} holds no dataset (no manifest.json)")
    found = []
    for entry in manifest["objects"]:
        path = out_dir / entry["output"]
        if path.is_file():  # files are atomic: one that exists is finished
            found.append((entry["key"], path))
    return found


def load(out_dir: str | os.PathLike, *, format: str = "numpy") -> Any:
    """Every grasp of a dataset as one table, objects in key order, grasps in file order.

    Parameters
    ----------
    out_dir : path-like
        A folder written by :func:`generate`.
    format : {"numpy", "pandas"}
        ``"numpy"``: a dict of numpy columns (no extra dependency). ``"pandas"``: a
        ``pandas.DataFrame`` (pandas must be installed) with ``pose``, ``contacts`` and
        ``normals`` as flattened per-row arrays.

    Returns
    -------
    dict of str to numpy.ndarray, or pandas.DataFrame
        Columns, N = total grasps: ``object`` (N,) str (the key), ``grasp`` (N,) int (index
        in its file), ``scale`` (N,) and ``friction`` (N,) float, ``force_closure`` (N,) bool,
        ``epsilon`` (N,) float, ``contacts`` (N, k, 3), ``normals`` (N, k, 3) and, for jaw
        grasps, ``pose`` (N, 4, 4) (object from gripper) and ``width`` (N,), metres.
    """
    import numpy as np

    from meshgrasp.graspfile import read_grasp_file
    from meshgrasp.grasps import Grasps

    if format not in ("numpy", "pandas"):
        raise ValueError(f"format must be 'numpy' or 'pandas', got {format!r}")
    out = pathlib.Path(out_dir)
    parts: dict[str, list[np.ndarray]] = {}
    for key, path in _finished_files(out):
        gf = read_grasp_file(path)
        g, n = gf.grasps, len(gf.grasps)
        cols = {"object": np.full(n, key, dtype=object), "grasp": np.arange(n),
                "scale": np.full(n, gf.object_info["scale"]),
                "friction": np.full(n, gf.object_info.get("friction", np.nan)),
                "force_closure": g.force_closure, "epsilon": g.epsilon,
                "contacts": g.contacts, "normals": g.normals}
        if isinstance(g, Grasps):
            cols["pose"], cols["width"] = g.poses, g.widths
        for name, col in cols.items():
            parts.setdefault(name, []).append(col)
    if not parts:
        raise ValueError(f"{out} holds no finished grasp files")
    table = {name: np.concatenate(cols) for name, cols in parts.items()}
    table["object"] = table["object"].astype(str)
    if format == "numpy":
        return table
    try:
        import pandas as pd
    except ImportError as exc:
        raise ImportError("format='pandas' needs pandas: pip install pandas") from exc
    n = len(table["epsilon"])
    return pd.DataFrame({k: (list(v.reshape(n, -1)) if v.ndim > 1 else v)
                         for k, v in table.items()})


def export_parquet(out_dir: str | os.PathLike, path: str | os.PathLike) -> pathlib.Path:
    """Write every grasp of a dataset to one Parquet file (for pandas, polars, DuckDB).

    Columns are those of :func:`load`; ``pose`` (row-major 4 x 4), ``contacts`` and
    ``normals`` (k x 3, row-major) are fixed-size lists of float64 (``pose`` has 16).
    Needs pyarrow (``pip install 'meshgrasp[parquet]'``). Written atomically.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("export_parquet needs pyarrow: pip install 'meshgrasp[parquet]'") \
            from exc
    table = load(out_dir)
    n = len(table["epsilon"])
    arrays = {}
    for name, col in table.items():
        if name == "object":
            arrays[name] = pa.array(col.tolist(), type=pa.string()).dictionary_encode()
        elif col.ndim > 1:
            flat = col.reshape(n, -1)
            arrays[name] = pa.FixedSizeListArray.from_arrays(
                pa.array(flat.ravel(), type=pa.float64()), flat.shape[1])
        else:
            arrays[name] = pa.array(col)
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        pq.write_table(pa.table(arrays), tmp)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    return path
