"""The per-object work of :func:`meshgrasp.dataset.generate` (private): load, sample,
score and write one object in a worker; a failure is returned as a value, never raised.

numpy and the meshing stack are imported inside the functions, on first use: a worker
starts with one OpenMP/BLAS thread (:mod:`meshgrasp.dataset.executors`), and a forkserver
imports :data:`WORKER_MODULES` once for all workers.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import pathlib
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from meshgrasp.dataset import executors
from meshgrasp.dataset.folder import object_seed
from meshgrasp.dataset.objectsets import ObjectSpec

logger = logging.getLogger("meshgrasp.dataset")


# ------------------------------------------------------------------------------ worker
@dataclasses.dataclass(frozen=True)
class _Task:
    spec: ObjectSpec
    params: dict  # generate's output parameters; with the object's, what its file records
    out_path: str
    timeout: float | None


#: What every worker imports (loading, sampling, scoring, writing): the process pool's
#: forkserver imports them once for all of a run's workers (``executors.start_forkserver``).
WORKER_MODULES = ("trimesh", "h5py", "fcl", "scipy.spatial", "meshgrasp.dataset._worker",
                  "meshgrasp.formats.graspfile", "meshgrasp.gripper.parallel_jaw",
                  "meshgrasp.mesh.objects", "meshgrasp.sampling.antipodal")


def _one_union_thread() -> None:
    """Start manifold3d's thread pool (TBB) with one thread in this process.

    TBB sizes its pool once, at the first union, by the CPUs the process may run on. A
    pool worker (one of as many as there are cores) would get a second thread, which
    takes about 10 ms of CPU per VHACD object from the other workers for no gain in wall
    time (the union's output is the same with one thread). So the first union runs here,
    on one CPU, and the process may use all of them again afterwards. Where the platform
    has no CPU affinity (macOS, Windows) or the process has one CPU, nothing is done.
    """
    if not hasattr(os, "sched_setaffinity"):
        return
    cpus = os.sched_getaffinity(0)
    if len(cpus) < 2:
        return
    os.sched_setaffinity(0, {min(cpus)})
    try:
        import manifold3d

        cube = manifold3d.Manifold.cube((1.0, 1.0, 1.0))
        (cube + cube.translate((0.5, 0.0, 0.0))).num_vert()
    except Exception:  # manifold3d missing or failing: the repair reports it per object
        logger.debug("no manifold3d union at worker start", exc_info=True)
    finally:
        os.sched_setaffinity(0, cpus)


def _warm_up() -> None:
    """Run once per pool worker: manifold3d's pool with one thread
    (:func:`_one_union_thread`), then the lazy imports of loading, sampling, scoring and
    writing, so that import time is not charged to the first object or its timeout."""
    _one_union_thread()
    import trimesh

    import meshgrasp.formats.graspfile  # noqa: F401
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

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
    started = time.time()  # the run's start-up ends when its first object begins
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
    result["started"] = started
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


def _check_deadline(task: _Task, start: float) -> None:
    """Raise :class:`~meshgrasp.dataset.executors.TaskTimeout` once the object has taken
    longer than its timeout (``start``: ``time.perf_counter()`` at its start).

    Called before the object's file is written: :func:`executors.time_limit` stops an
    object at its deadline only in a process's main thread, and a Dask worker runs tasks
    in other threads, where a task the run gave up on (``timeout``) cannot be stopped. So
    an object over its time never writes a file, whatever ran it: a resumed run does not
    take it for finished, and the dataset is the process pool's.
    """
    if task.timeout is not None and time.perf_counter() - start > task.timeout:
        raise executors.TaskTimeout


def _generate_object(task: _Task, start: float) -> dict:
    import numpy as np

    from meshgrasp.formats.graspfile import write_grasp_file
    from meshgrasp.mesh.objects import load_object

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
        from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
        from meshgrasp.sampling.antipodal import sample_antipodal_grasps

        gripper: Any = ParallelJawGripper.from_dict(params["gripper"])
        sampled: Any = sample_antipodal_grasps(
            obj, gripper, params["grasps_per_object"], friction=spec.friction, rng=rng,
            return_stats=True, **options)
        grasps, sampling_stats = sampled
        stats = sampling_stats.to_dict()
    else:
        from meshgrasp.sampling.contact_sets import sample_contact_sets

        gripper = None
        grasps = sample_contact_sets(obj, params["contacts"],
                                     params["grasps_per_object"], friction=spec.friction,
                                     rng=rng, **options)
    seconds["sampling"] = time.perf_counter() - t
    extra = None
    if params.get("metrics"):  # generate --metrics: columns added to the staged file
        from meshgrasp.dataset.metric_columns import metric_columns, write_metric_columns

        t = time.perf_counter()
        extra = metric_columns(obj, gripper, grasps, tuple(params["metrics"]),
                               friction=spec.friction, density=params.get("density"),
                               torsion=options.get("torsion"),
                               num_edges=options.get("num_edges"), rng=rng)
        seconds["metrics"] = time.perf_counter() - t
    _check_deadline(task, start)
    t = time.perf_counter()
    if params.get("physics"):  # label a hidden copy, then rename: no file without labels
        # late: only when simulating (physics_labels imports numpy and MuJoCo's scene)
        from meshgrasp.dataset.physics_labels import physics_decompose_options, simulate_and_label

        out = pathlib.Path(task.out_path)
        staging = out.with_name(f".{out.name}.physics.h5")
        try:
            write_grasp_file(staging, grasps, obj=obj, gripper=gripper,
                             params=_file_params(spec, params))
            seconds["write"] = time.perf_counter() - t
            t = time.perf_counter()
            stats["num_held"] = simulate_and_label(
                staging, obj, gripper, grasps, protocol=params["physics"],
                seed=params["seed"], key=spec.key, friction=spec.friction,
                hull=bool(params.get("physics_hull", False)),
                decompose_options=physics_decompose_options(params),
                trials=int(params.get("physics_trials", 1)),
                also=tuple(params.get("physics_also") or ()))
            seconds["physics"] = time.perf_counter() - t
            if extra is not None:
                write_metric_columns(staging, *extra)
            _check_deadline(task, start)  # the simulation may have run past it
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
