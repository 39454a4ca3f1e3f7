"""One locked run of :func:`meshgrasp.dataset.generate` (private): plan the objects left,
run them on the executor, keep the manifest and ``failures.jsonl`` current, report
progress, and summarise (:class:`DatasetSummary`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import pathlib
import sys
import time
from typing import Any

from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset import executors
from meshgrasp.dataset._worker import (
    WORKER_MODULES,
    _as_result,
    _file_params,
    _run_object,
    _Task,
    _warm_up,
)
from meshgrasp.dataset.folder import (
    _SUCCESS_ANALYTIC,
    FINISHED,
    FORMAT,
    MANIFEST_INTERVAL,
    _atomic_path,
    _differences,
    _now,
    _read_manifest,
    _stored,
    _versions,
)
from meshgrasp.dataset.objectsets import ObjectSpec
from meshgrasp.dataset.options import GenerateOptions

logger = logging.getLogger("meshgrasp.dataset")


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
    warnings : tuple of (str, str)
        ``(key, first warning)`` of each of this run's objects with warnings (a size hint:
        not in metres, wider than the gripper opens), which :meth:`table` shows beside
        the objects without grasps.
    dataset_grasps, dataset_force_closure : int or None
        Grasps, and of those in force closure, in the files of every finished object of
        the set (this run's and earlier runs'); None when the manifest lacks an earlier
        object's counts.
    held : int or None
        Of the grasps written in this run, those the physics check held (``physics``:
        ``generate --physics``); None without it.
    startup_seconds : float or None
        Wall seconds from the run's start until its first object began in a worker: the
        workers' start, imports and warm-up, paid once per run (and again per
        ``max_tasks_per_child`` objects), not per object; part of ``seconds``. None when
        no object ran.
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
    warnings: tuple = ()
    dataset_grasps: int | None = None
    dataset_force_closure: int | None = None
    startup_seconds: float | None = None
    held: int | None = None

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
                                           "n/a (no grasps written in this run)"))]
        if self.held is not None:  # generate --physics
            rows.append(("physics held", _percent(self.held, self.grasps,
                                                  "n/a (no grasps written in this run)")))
        rows += [("wall time", f"{self.seconds:.1f} s"
                 + (f" (start-up {self.startup_seconds:.1f} s)"
                    if self.startup_seconds is not None else "")),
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
        why = dict(self.warnings)
        lines += [f"  no grasps: {key}" + (f": {why[key]}" if key in why else "")
                  for key in self.no_grasp_keys[:20]]
        if len(self.no_grasp_keys) > 20:
            lines.append(f"  ... and {len(self.no_grasp_keys) - 20} more without grasps "
                         "(status no_grasps and their warnings in manifest.json)")
        warned = [(k, m) for k, m in self.warnings if k not in set(self.no_grasp_keys)]
        lines += [f"  warning: {key}: {message}" for key, message in warned[:20]]
        if len(warned) > 20:
            lines.append(f"  ... and {len(warned) - 20} more objects with warnings (their "
                         "entries in manifest.json)")
        lines += [f"  {f['status']}: {f['key']}: {f['error_type']}: {f['message']}"
                  for f in self.failures[:20]]
        if len(self.failures) > 20:
            lines.append(f"  ... and {len(self.failures) - 20} more in failures.jsonl")
        return "\n".join(lines)


def _percent(part: int, whole: int, none: str) -> str:
    return f"{part / whole:.1%}" if whole else none


def _plan(specs: list[ObjectSpec], out: pathlib.Path, params: dict, entries: dict[str, dict],
          timeout: float | None) -> tuple[dict[str, dict], list[_Task], int]:
    """Manifest entries of ``specs`` and the tasks still to run.

    An object whose grasp file exists is finished, "done" or "no_grasps" (``ValueError``
    when a file was made with other parameters); the others are pending, as is one whose
    file cannot be read (not HDF5, truncated: removed with a warning naming it).
    ``entries`` (from an earlier manifest) keep the records of finished objects. Returns
    the entries, the tasks and the count finished.
    """
    planned: dict[str, dict] = dict(entries)
    tasks: list[_Task] = []
    mismatched: list[str] = []
    for spec in specs:
        path = out / "grasps" / spec.output_name
        entry = {"key": spec.key, "file": spec.file, "mesh_file": spec.mesh_file,
                 "scale": spec.scale,
                 "friction": spec.friction, "output": f"grasps/{spec.output_name}"}
        stored_params: dict = {}
        count = 0
        if path.exists():
            try:
                stored_params, count = _stored(path)
            except ValueError as exc:  # not HDF5, truncated, damaged: never finished
                logger.warning("%s; removed it: %s will be generated again", exc, spec.key)
                path.unlink()
        if not path.exists():
            planned[spec.key] = {**entry, "status": "pending"}
            tasks.append(_Task(spec=spec, params=params, out_path=str(path), timeout=timeout))
            continue
        expected = _file_params(spec, params)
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
    return {**kept, **{k: v for k, v in result.items()
                       if k not in ("key", "traceback", "started")}}


class _Tally:
    """Counts of a run, from the objects' results as they arrive."""

    def __init__(self) -> None:
        self.counts = {"done": 0, "no_grasps": 0, "failed": 0, "timeout": 0, "crashed": 0}
        self.no_grasp_keys: list[str] = []
        self.warnings: list[tuple[str, str]] = []
        self.grasps = self.force_closure = self.warned = 0
        self.held: int | None = None  # grasps the physics check held, when it ran
        self.stage_seconds: dict[str, float] = {}
        self.failures: list[dict] = []
        self.first_start: float | None = None  # time.time() the first object began

    def add(self, result: dict, record: dict | None) -> None:
        """Count ``result``; ``record`` is its failure record (None when done)."""
        self.counts[result["status"]] += 1
        if "started" in result:
            began = float(result["started"])
            self.first_start = began if self.first_start is None else min(self.first_start,
                                                                            began)
        if record is not None:
            self.failures.append(record)
            return
        if result["status"] == "no_grasps":
            self.no_grasp_keys.append(result["key"])
        self.grasps += result["num_grasps"]
        self.force_closure += result["num_force_closure"]
        held = (result.get("sampler_stats") or {}).get("num_held")
        if held is not None:
            self.held = (self.held or 0) + int(held)
        self.warned += bool(result.get("warnings"))
        if result.get("warnings"):
            self.warnings.append((result["key"], str(result["warnings"][0])))
        sampler_seconds = (result.get("sampler_stats") or {}).get("seconds", {})
        stages = {**result["seconds"], **{f"sampling/{k}": v for k, v in
                                           sampler_seconds.items() if k != "total"}}
        for stage, s in stages.items():
            self.stage_seconds[stage] = self.stage_seconds.get(stage, 0.0) + s

    def summary(self, out: pathlib.Path, objects: int, skipped: int, seconds: float,
                finished: list[dict], started_at: float | None = None) -> DatasetSummary:
        """The run's summary; ``finished`` are the manifest entries of the set's finished
        objects (their counts give the dataset totals); ``started_at`` is the run's
        ``time.time()`` at its start (for ``startup_seconds``)."""
        c = self.counts
        startup = (None if started_at is None or self.first_start is None
                   else max(0.0, self.first_start - started_at))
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
                              warnings=tuple(self.warnings),
                              dataset_grasps=totals[0], dataset_force_closure=totals[1],
                              startup_seconds=startup, held=self.held)


def _generate_locked(specs: list[ObjectSpec], out: pathlib.Path,
                     options: GenerateOptions) -> DatasetSummary:
    params, executor, timeout = options.params(), options.executor, options.timeout
    for stale in (out / "grasps").glob(".*.tmp"):  # left by a killed run: never finished
        stale.unlink(missing_ok=True)
    old = _read_manifest(out)
    failures_path = out / "failures.jsonl"
    if options.overwrite:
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
                "run": {"workers": options.workers if executor != "dask" else 0,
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
            pathlib.Path(tmp).write_text(json_dumps(manifest, indent=1) + "\n")
        last_write[0] = time.monotonic()

    write_manifest()
    tally = _Tally()
    started = time.perf_counter()
    started_at = time.time()
    bar = _progress_bar(len(specs), skipped, options.progress)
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
                fh.write(json_dumps(record) + "\n")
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
                                workers=options.workers, scheduler=options.scheduler,
                                max_tasks_per_child=options.max_tasks_per_child,
                                timeout=timeout, warmup=_warm_up, on_workers=on_workers,
                                preload=WORKER_MODULES)
    finally:
        write_manifest()
        if bar is not None:
            bar.close()
    if old is not None and old.get("object_in_gripper") not in (
            None, manifest["object_in_gripper"]):
        # `meshgrasp simulate` relabelled files this run kept: name each file's source
        # (late: it reads the files with h5py; only when needed)
        from meshgrasp.dataset.simulate import update_manifest

        update_manifest(out)
    finished = [entries[s.key] for s in specs if entries[s.key].get("status") in FINISHED]
    return tally.summary(out, len(specs), skipped, time.perf_counter() - started, finished,
                         started_at)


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
