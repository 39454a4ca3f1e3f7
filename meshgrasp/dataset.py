"""Grasp datasets over object sets: resumable generation and one-table loading.

:func:`generate` samples and scores grasps on every object of a set
(:mod:`meshgrasp.objectsets`) on an executor (:mod:`meshgrasp.executors`) and writes one
HDF5 file per object in ACRONYM's layout (:mod:`meshgrasp.graspfile`); :func:`load` and
:func:`export_parquet` turn a dataset folder into one table.

Dataset folder
--------------
::

    DIR/manifest.json      parameters, package versions, seed, objects and their status
                           ("done", "no_grasps": finished, its file holds no grasp,
                           "pending", or a failure's status below), the mesh root the
                           files' ``object/file`` are relative to (``mesh_root``, and
                           ``mesh_root_relative`` to DIR) and the source of
                           ``object_in_gripper`` (``analytic:force_closure`` unless a
                           physics check ran) (rewritten atomically, at most every 2 s
                           and at the end)
    DIR/failures.jsonl     one JSON line per failed attempt: key, file, status
                           ("failed", "timeout", "crashed"), error_type, message
    DIR/grasps/KEY.h5      one grasp file per finished object ("/" in KEY becomes "__")
    DIR/.lock              while a run goes on (one run per folder; a stale lock left by
                           a killed run is taken over)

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
``failures.jsonl`` and the manifest and never stops the run; so is an object whose worker
dies (``"crashed"``) or that runs out of time (``timeout`` seconds per object, enforced in
the worker and by the parent: see :mod:`meshgrasp.executors`). Killing the main process
loses at most the objects in flight.

On a Dask cluster
-----------------
The workers read the meshes and write the grasp files themselves, so the output folder
and the meshes must be on a filesystem every worker sees at the same path (NFS, a
cluster filesystem, or one machine); paths are made absolute before they are sent, so a
relative ``out_dir`` means the same folder on every worker. The run follows the cluster
as it grows and shrinks, waits while no worker is connected (see
:mod:`meshgrasp.executors`), and ``manifest.json``'s ``run.workers`` records the most
workers that were connected at once (the pool's size for the process executor).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import hashlib
import json
import logging
import math
import os
import pathlib
import struct
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from typing import Any

from meshgrasp import executors
from meshgrasp.objectsets import ObjectSpec, resolve_objects
from meshgrasp.outputs import check_output_file, check_output_folder

# numpy and the meshing stack are imported inside functions: a spawned worker imports this
# module first and must set its thread-count variables before numpy/OpenMP start.

logger = logging.getLogger(__name__)

__all__ = ["ObjectSpec", "DatasetSummary", "resolve_objects", "object_seed", "generate",
           "load", "export_parquet", "filter_rows", "contact_pair_ids", "mesh_roots",
           "grasp_files"]

FORMAT = "meshgrasp-dataset/1"
#: What ``pose`` / ``grasps/transforms`` map, written into exported tables.
FRAME = ("object-from-gripper-base 4x4 (row-major in tables): +z approach, x closing, "
         "y = z cross x; the grasp centre at tcp_offset along +z (ACRONYM/GraspGen)")
UNITS = ("metres, kg; epsilon dimensionless (unit total normal force, torques divided by "
         "the object's characteristic length)")
# graspfile.SUCCESS_ANALYTIC (graspfile imports numpy: not at module level here)
_SUCCESS_ANALYTIC = "analytic:force_closure"
MANIFEST_INTERVAL = 2.0  # seconds between manifest rewrites while a run goes on
SAMPLERS = ("antipodal", "contacts")
FINISHED = ("done", "no_grasps")  # statuses of an object whose grasp file exists


def object_seed(seed: int, key: str) -> Any:
    """The ``numpy.random.SeedSequence`` of object ``key`` under the global ``seed``."""
    import numpy as np

    words = struct.unpack("<4I", hashlib.sha256(key.encode("utf-8")).digest()[:16])
    return np.random.SeedSequence([int(seed), *words])


# ------------------------------------------------------------------------------ worker
@dataclasses.dataclass(frozen=True)
class _Task:
    spec: ObjectSpec
    params: dict  # generate's output parameters; with the object's, what its file records
    out_path: str
    timeout: float | None


def _warm_up() -> None:
    """Run once per pool worker: the lazy imports of loading, sampling, scoring and
    writing, so that import time is not charged to the first object or its timeout."""
    import trimesh

    import meshgrasp.graspfile  # noqa: F401
    from meshgrasp.grippers import ParallelJawGripper
    from meshgrasp.objects import load_object
    from meshgrasp.sampling import sample_antipodal_grasps

    box = load_object(trimesh.creation.box(extents=(0.04, 0.04, 0.04)))
    sample_antipodal_grasps(box, ParallelJawGripper(), 1, rng=0)


def _file_params(spec: ObjectSpec, params: dict) -> dict:
    # the mesh relative to the dataset's mesh root: a dataset moved with its meshes
    # still resumes and loads
    return {**params, "key": spec.key, "mesh_file": spec.mesh_file, "scale": spec.scale,
            "friction": spec.friction}


def _run_object(task: _Task, work: Callable[[_Task, float], dict] | None = None) -> dict:
    """Load, sample, score and write one object; failures are returned, not raised.

    ``work`` replaces :func:`_generate_object` (tests inject slow or crashing work).
    """
    package_logger = logging.getLogger("meshgrasp")
    if executors.prepare_worker() and not package_logger.handlers:
        # No stray stderr lines from workers: warnings go to the manifest.
        package_logger.addHandler(logging.NullHandler())
    collector = _Collector()
    package_logger.addHandler(collector)
    start = time.perf_counter()
    try:
        with executors.time_limit(task.timeout):
            result = (work or _generate_object)(task, start)
    except executors.TaskTimeout:
        result = _failure(task.spec.key, "timeout", "TimeoutError",
                          f"object took more than {task.timeout:g} s", start)
    except Exception as exc:  # a bad object is a value, never the end of the run
        logger.debug("object %s failed", task.spec.key, exc_info=True)
        result = _failure(task.spec.key, "failed", type(exc).__name__, str(exc) or repr(exc),
                          start, tb=traceback.format_exc(limit=-3))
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


def _generate_object(task: _Task, start: float) -> dict:
    import numpy as np

    from meshgrasp.graspfile import write_grasp_file
    from meshgrasp.objects import load_object

    spec, params = task.spec, task.params
    rng = np.random.default_rng(object_seed(params["seed"], spec.key))
    seconds: dict[str, float] = {}
    t = time.perf_counter()
    # the size warning checks the object against this run's gripper (contact sets: none)
    width = params["gripper"]["max_width"] if params["sampler"] == "antipodal" else None
    obj = load_object(spec.file, scale=spec.scale, decompose=params["decompose"],
                      decompose_options=params["decompose_options"] or None,
                      name=spec.key.rsplit("/", 1)[-1], gripper_width=width)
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
    extra = None
    if params.get("metrics"):  # generate --metrics: columns added to the staged file
        from meshgrasp.metric_columns import metric_columns, write_metric_columns

        t = time.perf_counter()
        extra = metric_columns(obj, gripper, grasps, tuple(params["metrics"]),
                               friction=spec.friction, density=params.get("density"),
                               torsion=options.get("torsion"),
                               num_edges=options.get("num_edges"), rng=rng)
        seconds["metrics"] = time.perf_counter() - t
    t = time.perf_counter()
    if params.get("physics"):  # label a hidden copy, then rename: no file without labels
        from meshgrasp.physics_labels import simulate_and_label

        out = pathlib.Path(task.out_path)
        staging = out.with_name(f".{out.name}.physics.h5")
        try:
            write_grasp_file(staging, grasps, obj=obj, gripper=gripper,
                             params=_file_params(spec, params))
            seconds["write"] = time.perf_counter() - t
            t = time.perf_counter()
            stats["num_held"] = simulate_and_label(
                staging, obj, gripper, grasps, protocol=params["physics"],
                seed=params["seed"], key=spec.key, friction=spec.friction)
            seconds["physics"] = time.perf_counter() - t
            if extra is not None:
                write_metric_columns(staging, *extra)
            os.replace(staging, out)
        finally:
            staging.unlink(missing_ok=True)
    elif extra is not None:  # no file without its metric columns
        out = pathlib.Path(task.out_path)
        staging = out.with_name(f".{out.name}.metrics.h5")
        try:
            write_grasp_file(staging, grasps, obj=obj, gripper=gripper,
                             params=_file_params(spec, params))
            write_metric_columns(staging, *extra)
            os.replace(staging, out)
        finally:
            staging.unlink(missing_ok=True)
        seconds["write"] = time.perf_counter() - t
    else:
        write_grasp_file(task.out_path, grasps, obj=obj, gripper=gripper,
                         params=_file_params(spec, params))
        seconds["write"] = time.perf_counter() - t
    seconds["total"] = time.perf_counter() - start
    # No grasp is a finished object (its file is written and resumes as done), but a
    # status of its own: nothing to train on, and often an object too big for the gripper.
    return {"key": spec.key, "status": "done" if len(grasps) else "no_grasps",
            "num_grasps": len(grasps),
            "num_force_closure": int(np.count_nonzero(grasps.force_closure)),
            "seconds": seconds, "sampler_stats": stats}


def _failure(key: str, status: str, error_type: str, message: str,
             start: float | None = None, tb: str | None = None) -> dict:
    out: dict[str, Any] = {"key": key, "status": status, "error_type": error_type,
                           "message": message}
    if start is not None:
        out["seconds"] = {"total": time.perf_counter() - start}
    if tb:
        out["traceback"] = tb
    return out


def _as_result(task: _Task, outcome: dict | executors.TaskFailure) -> dict:
    """An object's result dict from what the executor handed back."""
    if isinstance(outcome, executors.TaskFailure):
        return _failure(task.spec.key, outcome.status, outcome.error_type, outcome.message)
    return outcome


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


def _stored(path: pathlib.Path) -> tuple[dict, int]:
    """The parameters a grasp file was made with and how many grasps it holds."""
    import h5py

    with h5py.File(path, "r") as f:
        raw = f["meta/params"][()]
        count = len(f["grasps/qualities/epsilon"])
    return json.loads(raw.decode() if isinstance(raw, bytes) else raw), count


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
        Objects generated in this run with at least one grasp.
    no_grasps : int
        Objects generated in this run that have no grasp (status ``"no_grasps"``: the
        sampler found none, e.g. an object wider than the gripper opens; their files are
        written, with no grasps, and a resumed run skips them).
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
    no_grasp_keys : tuple of str
        The keys of this run's objects without grasps.
    warned : int
        Objects generated with warnings (e.g. an open mesh); the messages are in their
        manifest entries.
    dataset_grasps, dataset_force_closure : int or None
        Grasps, and of those in force closure, in the files of every finished object of
        the set (this run's and earlier runs'); None when the manifest lacks an earlier
        object's counts.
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
    no_grasps: int = 0
    no_grasp_keys: tuple = ()
    dataset_grasps: int | None = None
    dataset_force_closure: int | None = None

    @property
    def grasps_per_second(self) -> float:
        """Grasps written per wall-clock second in this run."""
        return self.grasps / self.seconds if self.seconds > 0 else 0.0

    def table(self) -> str:
        """A plain-text summary table.

        Rates of this run read ``n/a`` when it had nothing to rate (a resumed run with
        nothing left to do), not a misleading 0; a resumed run also shows the dataset's
        totals.
        """
        rows = [("objects", f"{self.objects}"), ("generated", f"{self.done}"),
                ("no grasps", f"{self.no_grasps}"),
                ("already done (skipped)", f"{self.skipped}"), ("failed", f"{self.failed}"),
                ("timed out", f"{self.timeouts}"), ("worker crashed", f"{self.crashed}"),
                ("with warnings", f"{self.warned}"),
                ("grasps written", f"{self.grasps}"),
                ("force closure", _percent(self.force_closure, self.grasps,
                                           "n/a (no grasps written in this run)")),
                ("wall time", f"{self.seconds:.1f} s"),
                ("grasps per second", f"{self.grasps_per_second:.1f}"
                 if self.done or self.no_grasps
                 else "n/a (no object generated in this run)")]
        if self.skipped and self.dataset_grasps is not None:
            rows += [("dataset grasps", f"{self.dataset_grasps} (finished objects)"),
                     ("dataset force closure",
                      _percent(self.dataset_force_closure or 0, self.dataset_grasps,
                               "n/a (no grasps)"))]
        width = max(len(r[0]) for r in rows)
        lines = [f"{name:<{width}}  {value}" for name, value in rows]
        lines += [f"  no grasps: {key}" for key in self.no_grasp_keys[:20]]
        if len(self.no_grasp_keys) > 20:
            lines.append(f"  ... and {len(self.no_grasp_keys) - 20} more without grasps "
                         "(status no_grasps in manifest.json)")
        lines += [f"  {f['status']}: {f['key']}: {f['error_type']}: {f['message']}"
                  for f in self.failures[:20]]
        if len(self.failures) > 20:
            lines.append(f"  ... and {len(self.failures) - 20} more in failures.jsonl")
        return "\n".join(lines)


def _percent(part: int, whole: int, none: str) -> str:
    return f"{part / whole:.1%}" if whole else none


# ---------------------------------------------------------------------------- generate
def generate(objects: Any, out_dir: str | os.PathLike, *, grasps_per_object: int = 200,
             sampler: str = "antipodal", workers: int = 1, executor: str = "process",
             scheduler: Any = None, seed: int = 0, scale: float | None = None,
             friction: float = 0.5, gripper: Any = None, contacts_per_set: int = 3,
             sampler_options: dict | None = None, decompose: bool = False,
             decompose_options: dict | None = None, timeout: float | None = None,
             overwrite: bool = False, max_tasks_per_child: int | None = 100,
             progress: bool = True, mesh_root: str | os.PathLike | None = None,
             density: float | None = None,
             physics: str | None = None, metrics: Any = None) -> DatasetSummary:
    """Sample and score grasps on every object and write a dataset folder.

    Parameters
    ----------
    objects : path-like or iterable of path-like
        Mesh files, folders, glob patterns and manifest files
        (:mod:`meshgrasp.objectsets`).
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
        Where objects run (:mod:`meshgrasp.executors`).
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
        Seconds allowed per object, enforced in the worker with a backstop in the parent
        (:mod:`meshgrasp.executors`); None: no limit.
    overwrite : bool
        Regenerate every object even when the folder holds files made with other
        parameters (their files are deleted first).
    max_tasks_per_child : int or None
        Objects a worker process handles before it is replaced (process executor).
    progress : bool
        Show a tqdm progress bar on stderr.
    mesh_root : path-like, optional
        The folder every grasp file's ``object/file`` is relative to (ACRONYM's
        ``load_mesh(f, mesh_root_dir=ROOT)``); default: the folder the objects were found
        under (a folder, glob root or manifest folder; the common folder of several).
        Recorded in the manifest as ``mesh_root`` and, relative to ``out_dir``,
        ``mesh_root_relative``.
    density : float, optional
        Object density, kg/m^3, stored with each file's volume as ACRONYM's
        ``object/density``, ``object/mass`` and ``object/inertia``; None stores none.
    physics : str, optional
        A protocol of :func:`meshgrasp.physics.simulate_grasps` (``"shake"``, ...): label
        every grasp in MuJoCo as well (:mod:`meshgrasp.physics_labels`; antipodal only).
    metrics : str or sequence of str, optional
        Extra quality columns, any of ``"robust"``, ``"resistance"``, ``"linf"`` (or one
        comma-separated string): :mod:`meshgrasp.metric_columns` (antipodal only).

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
    if executor not in executors.EXECUTORS:
        raise ValueError(f"executor must be one of {executors.EXECUTORS}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise ValueError("scheduler is only used with executor='dask'")
    if timeout is not None:
        timeout = check_positive("timeout", timeout)
    if max_tasks_per_child is not None:
        max_tasks_per_child = check_int("max_tasks_per_child", max_tasks_per_child, minimum=1)
    if scale is not None:
        scale = check_positive("scale", scale)
    if density is not None:
        density = check_positive("density", density)
    # The sampler's rules, checked here once: a bad value must stop the run before it
    # starts, not fail on every object.
    sampler_options = _check_sampler_options(sampler, sampler_options)
    friction = _check_friction(sampler, friction, contacts_per_set, sampler_options)
    gripper_dict = None
    if sampler == "antipodal":
        from meshgrasp.grippers import ParallelJawGripper

        if gripper is None:
            gripper = ParallelJawGripper()
        elif isinstance(gripper, dict):
            gripper = ParallelJawGripper.from_dict(gripper)
        gripper_dict = gripper.to_dict()
    # Output-affecting parameters: a resumed run must match them (workers, executor,
    # timeout and progress do not change any file).
    params = {"sampler": sampler, "grasps_per_object": grasps_per_object, "seed": seed,
              "gripper": gripper_dict, "decompose": bool(decompose),
              "decompose_options": dict(decompose_options or {}),
              "sampler_options": sampler_options,
              "contacts_per_set": contacts_per_set if sampler == "contacts" else None}
    if density is not None:
        params["density"] = density
    if metrics is not None:  # only then a key: older datasets keep matching
        from meshgrasp.metric_columns import check_metrics

        chosen = check_metrics(metrics)
        if chosen and sampler != "antipodal":
            raise ValueError("metrics need sampler='antipodal' (jaw grasps)")
        if chosen:
            params["metrics"] = list(chosen)
    if physics is not None:  # only then a key: older datasets keep matching
        from meshgrasp.physics_protocols import PROTOCOLS
        from meshgrasp.physics_scene import import_mujoco

        if physics not in PROTOCOLS:
            raise ValueError(f"physics must be one of {PROTOCOLS}, got {physics!r}")
        if sampler != "antipodal":
            raise ValueError("physics needs sampler='antipodal' (jaw grasps)")
        import_mujoco()
        params["physics"] = physics
        params["success_source"] = f"mujoco:{physics}"  # the manifest's object_in_gripper
    # Round-trip through JSON so comparisons with stored params see the same types.
    params = json.loads(json.dumps(params))
    specs = resolve_objects(objects, scale=scale, friction=friction)
    if not specs:
        raise ValueError("objects: no objects given")
    if mesh_root is not None:
        root = pathlib.Path(mesh_root)
        if not root.is_dir():
            raise ValueError(f"mesh_root must be an existing folder, got {mesh_root!r}")
        root = root.resolve()
    else:
        root = pathlib.Path(os.path.commonpath([s.root or os.path.dirname(s.file)
                                                for s in specs]))
    specs = [dataclasses.replace(s, root=str(root)) for s in specs]
    for spec in specs:  # a manifest's own friction must follow the same rules
        if spec.friction != friction:
            try:
                _check_friction(sampler, spec.friction, contacts_per_set, sampler_options)
            except ValueError as exc:
                raise ValueError(f"objects: {spec.key} ({spec.file}): {exc}") from None

    # Absolute: tasks carry their output paths to workers that may run elsewhere (Dask).
    out = check_output_folder("out_dir", out_dir).absolute()
    grasp_dir = out / "grasps"
    grasp_dir.mkdir(parents=True, exist_ok=True)
    with _folder_lock(out):
        return _generate_locked(specs, out, params, workers=workers, executor=executor,
                                scheduler=scheduler, timeout=timeout, overwrite=overwrite,
                                max_tasks_per_child=max_tasks_per_child, progress=progress)


# Arguments generate passes to each sampler itself (not allowed in sampler_options).
_SAMPLER_OWN_ARGS = {"antipodal": {"obj", "gripper", "count", "friction", "rng", "return_stats"},
                     "contacts": {"obj", "num_contacts", "count", "friction", "rng"}}


def _check_sampler_options(sampler: str, options: dict | None) -> dict:
    """``options`` checked against the sampler's signature (names; ``num_edges`` and
    ``torsion`` values), as a new dict."""
    import inspect

    from meshgrasp._checks import check_int, check_positive
    from meshgrasp.sampling import sample_antipodal_grasps, sample_contact_sets

    options = dict(options or {})
    function = sample_antipodal_grasps if sampler == "antipodal" else sample_contact_sets
    allowed = set(inspect.signature(function).parameters) - _SAMPLER_OWN_ARGS[sampler]
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"sampler_options: {', '.join(map(repr, unknown))} not accepted by "
                         f"the {sampler} sampler (accepted: {', '.join(sorted(allowed))})")
    if "num_edges" in options:
        check_int("num_edges", options["num_edges"], minimum=3)
    if options.get("torsion") is not None:
        check_positive("torsion", options["torsion"], allow_zero=sampler == "contacts")
    return options


def _check_friction(sampler: str, friction: Any, contacts_per_set: int,
                    sampler_options: dict) -> float:
    """``friction`` as a float, checked against the sampler's rules: the antipodal sampler
    needs friction cones (> 0); the contacts sampler takes 0 (frictionless fixtures) with
    at least 7 contacts, else at least 3 (2 with torsion), as
    :func:`meshgrasp.sampling.sample_contact_sets` requires."""
    from meshgrasp._checks import check_positive

    if sampler == "antipodal":
        return check_positive("friction", friction)
    mu = check_positive("friction", friction, allow_zero=True)
    if mu == 0.0 and contacts_per_set < 7:
        raise ValueError(f"contacts_per_set must be >= 7 for frictionless contacts "
                         f"(friction=0): fewer can never be in form closure, "
                         f"got {contacts_per_set}")
    torsion = sampler_options.get("torsion") or 0.0
    if mu > 0.0 and contacts_per_set < (2 if torsion > 0 else 3):
        raise ValueError(f"contacts_per_set must be >= 3 for point contacts with friction "
                         f"(>= 2 with torsion > 0), got {contacts_per_set}")
    return mu


@contextlib.contextmanager
def _folder_lock(out: pathlib.Path) -> Iterator[None]:
    """One run per dataset folder: ``DIR/.lock`` holds the running process's id."""
    lock = out / ".lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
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


def _plan(specs: list[ObjectSpec], out: pathlib.Path, params: dict, entries: dict[str, dict],
          timeout: float | None) -> tuple[dict[str, dict], list[_Task], int]:
    """Manifest entries of ``specs`` and the tasks still to run.

    An object whose grasp file exists is finished, "done" or "no_grasps" (``ValueError``
    when a file was made with other parameters); the others are pending. ``entries`` (from
    an earlier manifest) keep the records of finished objects. Returns the entries, the
    tasks and the count finished.
    """
    planned: dict[str, dict] = dict(entries)
    tasks: list[_Task] = []
    mismatched: list[str] = []
    for spec in specs:
        path = out / "grasps" / spec.output_name
        entry = {"key": spec.key, "file": spec.file, "mesh_file": spec.mesh_file,
                 "scale": spec.scale,
                 "friction": spec.friction, "output": f"grasps/{spec.output_name}"}
        if not path.exists():
            planned[spec.key] = {**entry, "status": "pending"}
            tasks.append(_Task(spec=spec, params=params, out_path=str(path), timeout=timeout))
            continue
        expected = _file_params(spec, params)
        stored_params, count = _stored(path)
        stored = {k: v for k, v in stored_params.items() if k in expected}
        if stored != expected:
            mismatched.append(f"{spec.key} ({'; '.join(_differences(stored, expected))})")
        planned[spec.key] = {**entries.get(spec.key, {}), **entry,
                             "status": "done" if count else "no_grasps"}
    if mismatched:
        raise ValueError(f"{out} holds grasp files made with other parameters: "
                         f"{', '.join(mismatched[:5])}{' ...' if len(mismatched) > 5 else ''}; "
                         "pass overwrite=True to regenerate them")
    return planned, tasks, len(specs) - len(tasks)


def _updated_entry(entry: dict, result: dict) -> dict:
    """An object's manifest entry after an attempt: the attempt's result replaces the
    result fields of any earlier one."""
    stale = ("error_type", "message", "warnings", "num_grasps", "num_force_closure",
             "sampler_stats", "seconds")
    kept = {k: v for k, v in entry.items() if k not in stale}
    return {**kept, **{k: v for k, v in result.items() if k not in ("key", "traceback")}}


class _Tally:
    """Counts of a run, from the objects' results as they arrive."""

    def __init__(self) -> None:
        self.counts = {"done": 0, "no_grasps": 0, "failed": 0, "timeout": 0, "crashed": 0}
        self.no_grasp_keys: list[str] = []
        self.grasps = self.force_closure = self.warned = 0
        self.stage_seconds: dict[str, float] = {}
        self.failures: list[dict] = []

    def add(self, result: dict, record: dict | None) -> None:
        """Count ``result``; ``record`` is its failure record (None when done)."""
        self.counts[result["status"]] += 1
        if record is not None:
            self.failures.append(record)
            return
        if result["status"] == "no_grasps":
            self.no_grasp_keys.append(result["key"])
        self.grasps += result["num_grasps"]
        self.force_closure += result["num_force_closure"]
        self.warned += bool(result.get("warnings"))
        sampler_seconds = (result.get("sampler_stats") or {}).get("seconds", {})
        stages = {**result["seconds"], **{f"sampling/{k}": v for k, v in
                                           sampler_seconds.items() if k != "total"}}
        for stage, s in stages.items():
            self.stage_seconds[stage] = self.stage_seconds.get(stage, 0.0) + s

    def summary(self, out: pathlib.Path, objects: int, skipped: int, seconds: float,
                finished: list[dict]) -> DatasetSummary:
        """The run's summary; ``finished`` are the manifest entries of the set's finished
        objects (their counts give the dataset totals)."""
        c = self.counts
        totals: list[int | None] = [None, None]
        if all("num_grasps" in e and "num_force_closure" in e for e in finished):
            totals = [sum(e["num_grasps"] for e in finished),
                      sum(e["num_force_closure"] for e in finished)]
        return DatasetSummary(out_dir=out, objects=objects, done=c["done"],
                              no_grasps=c["no_grasps"], no_grasp_keys=tuple(self.no_grasp_keys),
                              skipped=skipped,
                              failed=c["failed"], timeouts=c["timeout"], crashed=c["crashed"],
                              grasps=self.grasps, force_closure=self.force_closure,
                              seconds=seconds, stage_seconds=self.stage_seconds,
                              failures=tuple(self.failures), warned=self.warned,
                              dataset_grasps=totals[0], dataset_force_closure=totals[1])


def _generate_locked(specs: list[ObjectSpec], out: pathlib.Path, params: dict, *,
                     workers: int, executor: str, scheduler: Any, timeout: float | None,
                     overwrite: bool, max_tasks_per_child: int | None,
                     progress: bool) -> DatasetSummary:
    for stale in (out / "grasps").glob(".*.tmp"):  # left by a killed run: never finished
        stale.unlink(missing_ok=True)
    old = _read_manifest(out)
    failures_path = out / "failures.jsonl"
    if overwrite:
        old = None
        failures_path.unlink(missing_ok=True)
        for spec in specs:
            (out / "grasps" / spec.output_name).unlink(missing_ok=True)
    elif old is not None and old.get("params") != params:
        raise ValueError(
            f"{out} holds a dataset made with other parameters "
            f"({'; '.join(_differences(old.get('params', {}), params))}); "
            "pass overwrite=True to regenerate it, or use another folder")
    entries, tasks, skipped = _plan(specs, out, params,
                                    {e["key"]: e for e in (old or {}).get("objects", [])},
                                    timeout)

    mesh_root = pathlib.Path(specs[0].root)
    manifest = {"format": FORMAT, "params": params, "seed": params["seed"],
                "mesh_root": str(mesh_root),
                "mesh_root_relative": pathlib.Path(
                    os.path.relpath(mesh_root, out.resolve())).as_posix(),
                "object_in_gripper": params.get("success_source", _SUCCESS_ANALYTIC),
                "created": (old or {}).get("created", _now()), "updated": _now(),
                "versions": _versions(),
                # workers: the pool's size, or the most Dask workers connected at once
                "run": {"workers": workers if executor != "dask" else 0,
                        "executor": executor, "timeout": timeout, "started": _now()},
                "objects": []}
    last_write = [0.0]

    def write_manifest(force: bool = True) -> None:
        # Throttled while running: a big manifest rewritten per object would cost more
        # than the objects; it is a record, the grasp files are the truth on resume.
        if not force and time.monotonic() - last_write[0] < MANIFEST_INTERVAL:
            return
        manifest["updated"] = _now()
        manifest["objects"] = [entries[k] for k in sorted(entries)]
        with _atomic_path(out / "manifest.json") as tmp:
            pathlib.Path(tmp).write_text(json.dumps(manifest, indent=1) + "\n")
        last_write[0] = time.monotonic()

    write_manifest()
    tally = _Tally()
    started = time.perf_counter()
    bar = _progress_bar(len(specs), skipped, progress)
    if skipped:
        logger.info("%d of %d objects already done in %s", skipped, len(specs), out)

    def on_result(task: _Task, outcome: dict | executors.TaskFailure) -> None:
        result = _as_result(task, outcome)
        key, status = result["key"], result["status"]
        entries[key] = _updated_entry(entries[key], result)
        record = None
        if status not in FINISHED:
            record = {"key": key, "file": task.spec.file, "status": status,
                      "error_type": result["error_type"], "message": result["message"],
                      "time": _now()}
            with open(failures_path, "a") as fh:
                fh.write(json.dumps(record) + "\n")
            logger.warning("%s %s: %s: %s", key, status, result["error_type"],
                           result["message"])
        tally.add(result, record)
        write_manifest(force=False)
        if bar is not None:
            show_postfix(refresh=False)
            bar.update(1)

    connected = [0]  # Dask: workers connected now

    def show_postfix(refresh: bool) -> None:
        rate = tally.grasps / max(time.perf_counter() - started, 1e-9)
        cluster = f", {connected[0]} workers" if executor == "dask" else ""
        bar.set_postfix_str(f"{rate:.0f} grasps/s, {len(tally.failures)} failed{cluster}",
                            refresh=refresh)

    def on_workers(count: int) -> None:
        connected[0] = count
        run = manifest["run"]
        run["workers"] = max(run["workers"], count) if executor == "dask" else count
        if bar is not None:
            show_postfix(refresh=True)

    try:
        # Log lines (a lost cluster, a bad object) go above the bar, not through it.
        with _logging_above(bar):
            executors.run_tasks(tasks, _run_object, on_result=on_result, executor=executor,
                                workers=workers, scheduler=scheduler,
                                max_tasks_per_child=max_tasks_per_child, timeout=timeout,
                                warmup=_warm_up, on_workers=on_workers)
    finally:
        write_manifest()
        if bar is not None:
            bar.close()
    if old is not None and old.get("object_in_gripper") not in (
            None, manifest["object_in_gripper"]):
        # `meshgrasp simulate` relabelled files this run kept: name each file's source
        from meshgrasp.physics_labels import update_manifest

        update_manifest(out)
    finished = [entries[s.key] for s in specs if entries[s.key].get("status") in FINISHED]
    return tally.summary(out, len(specs), skipped, time.perf_counter() - started, finished)


def _logging_above(bar: Any) -> Any:
    """While ``bar`` is shown, the root logger's console lines are written above it."""
    if bar is None:
        return contextlib.nullcontext()
    from tqdm.contrib.logging import logging_redirect_tqdm

    return logging_redirect_tqdm()


def _progress_bar(total: int, done: int, enabled: bool) -> Any:
    """A tqdm bar on stderr: objects done of ``total`` (``done`` before this run, which
    tqdm leaves out of the rate and ETA), objects per second, elapsed and ETA."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="obj", file=sys.stderr, desc="objects",
                dynamic_ncols=True)


# -------------------------------------------------------------------------------- load
def _finished_files(out_dir: pathlib.Path) -> tuple[dict, list[tuple[str, pathlib.Path]]]:
    """The dataset's manifest and ``(key, grasp file)`` of its finished objects."""
    manifest = _read_manifest(out_dir)
    if manifest is None:
        raise FileNotFoundError(f"{out_dir} holds no dataset (no manifest.json)")
    found = []
    for entry in manifest["objects"]:
        path = out_dir / entry["output"]
        if path.is_file():  # files are atomic: one that exists is finished
            found.append((entry["key"], path))
    return manifest, found


def grasp_files(out_dir: str | os.PathLike) -> list[tuple[str, pathlib.Path]]:
    """``(key, grasp file)`` of a dataset's finished objects, in the manifest's (key) order.

    Raises
    ------
    FileNotFoundError
        When ``out_dir`` holds no dataset (no manifest.json).
    """
    return _finished_files(pathlib.Path(out_dir))[1]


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

    from meshgrasp.graspfile import read_grasp_file
    from meshgrasp.grasps import Grasps

    out = pathlib.Path(out_dir)
    parts: dict[str, list[np.ndarray]] = {}
    manifest, finished = _finished_files(out)
    for key, path in finished:
        gf = read_grasp_file(path)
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
            from meshgrasp.metric_columns import read_metric_columns

            cols.update(read_metric_columns(path))
        for name, col in cols.items():
            parts.setdefault(name, []).append(col)
    if not parts:  # nothing finished yet (or every object failed): no rows, same columns
        return _empty_table(manifest["params"])
    table = {name: np.concatenate(cols) for name, cols in parts.items()}
    table["object"] = table["object"].astype(str)
    return table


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


def filter_rows(table: dict[str, Any], *, only_closure: bool = False,
                min_epsilon: float | None = None) -> dict[str, Any]:
    """The rows of a :func:`load` table that pass the export filters.

    Parameters
    ----------
    table : dict of str to numpy.ndarray
    only_closure : bool
        Keep force-closure grasps only.
    min_epsilon : float, optional
        Keep grasps with ``epsilon >= min_epsilon`` only (>= 0).
    """
    import numpy as np

    from meshgrasp._checks import check_positive

    keep = np.ones(len(table["epsilon"]), dtype=bool)
    if only_closure:
        keep &= np.asarray(table["force_closure"], dtype=bool)
    if min_epsilon is not None:
        keep &= np.asarray(table["epsilon"]) >= check_positive("min_epsilon", min_epsilon,
                                                                allow_zero=True)
    return {name: col[keep] for name, col in table.items()}


def _empty_table(params: dict) -> dict[str, Any]:
    """The columns of :func:`load` with no rows, shaped by the dataset's parameters."""
    import numpy as np

    jaw = params["sampler"] == "antipodal"
    k = 2 if jaw else int(params["contacts_per_set"])
    table = {"object": np.array([], dtype=str), "grasp": np.arange(0),
             "pair": np.arange(0), "scale": np.zeros(0), "friction": np.zeros(0),
             "force_closure": np.zeros(0, dtype=bool),
             "object_in_gripper": np.zeros(0, dtype=bool), "epsilon": np.zeros(0),
             "contacts": np.zeros((0, k, 3)), "normals": np.zeros((0, k, 3))}
    if jaw:
        table["pose"], table["width"] = np.zeros((0, 4, 4)), np.zeros(0)
        table["tcp_offset"] = np.zeros(0)
    if params.get("metrics"):
        from meshgrasp.metric_columns import COLUMNS

        table.update({c: np.zeros(0) for m in params["metrics"] for c in COLUMNS[m]})
    return table


def export_parquet(out_dir: str | os.PathLike, path: str | os.PathLike, *,
                   only_closure: bool = False,
                   min_epsilon: float | None = None) -> pathlib.Path:
    """Write every grasp of a dataset to one Parquet file (for pandas, polars, DuckDB).

    Columns are those of :func:`load`; ``pose`` (row-major 4 x 4), ``contacts`` and
    ``normals`` (k x 3, row-major) are fixed-size lists of float64 (``pose`` has 16;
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
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("export_parquet needs pyarrow: pip install 'meshgrasp[parquet]'") \
            from exc
    path = check_output_file("path", path)  # before the dataset is read
    table = filter_rows(load(out_dir), only_closure=only_closure, min_epsilon=min_epsilon)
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
                "meshgrasp:gripper": json.dumps(params.get("gripper"), sort_keys=True),
                "meshgrasp:mesh_root": str(manifest.get("mesh_root", "")),
                "meshgrasp:object_in_gripper": str(manifest.get("object_in_gripper",
                                                                _SUCCESS_ANALYTIC)),
                "meshgrasp:params": json.dumps(params, sort_keys=True)}
    with _atomic_path(path) as tmp:
        pq.write_table(pa.table(arrays).replace_schema_metadata(metadata), tmp)
    return path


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
