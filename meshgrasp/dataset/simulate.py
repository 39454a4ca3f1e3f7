"""Physics labels for a whole dataset (private; exported by :mod:`meshgrasp.dataset`):
what ``meshgrasp simulate`` runs.

Every grasp file of a source (:func:`meshgrasp.dataset.list_grasp_files`) is labelled by
:func:`meshgrasp.dataset.physics_labels.label_grasp_file` on an executor; a file that fails is
recorded as a value and the others go on. When the files belong to a dataset folder, the
folder is locked against a ``generate`` run meanwhile and its manifest records the labels'
source afterwards (:func:`update_manifest`).

``physics_labels`` (numpy, MuJoCo's scene) is imported inside the functions: a spawned
worker imports this module to find :func:`_label` and sets its thread counts before numpy
loads (:func:`meshgrasp.dataset.executors.prepare_worker`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import pathlib
from collections.abc import Callable
from typing import Any

from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset import executors
from meshgrasp.dataset.folder import _SUCCESS_ANALYTIC as ANALYTIC
from meshgrasp.dataset.folder import (
    FINISHED,
    _atomic_path,
    _now,
    _read_manifest,
    folder_lock,
    list_grasp_files,
)

__all__ = ["SimulationSummary", "simulate_dataset", "dataset_folder", "update_manifest"]

logger = logging.getLogger("meshgrasp.dataset")


@dataclasses.dataclass(frozen=True)
class SimulationSummary:
    """What a :func:`simulate_dataset` run did.

    Attributes
    ----------
    source : pathlib.Path
        The dataset folder, folder of grasp files or grasp file labelled.
    folder : pathlib.Path or None
        The dataset folder whose manifest was updated (None: the files belong to none).
    protocol : str
        The verdict's protocol.
    labelled : tuple of pathlib.Path
        Files that got new labels in this run.
    skipped : tuple of pathlib.Path
        Files that already held labels made with the same settings.
    failures : tuple of dict
        One per file that failed: ``key``, ``file``, ``status`` (``"failed"``,
        ``"timeout"``, ``"crashed"``), ``error_type``, ``message`` (naming the file).
    grasps : int
        Grasps in the labelled and skipped files.
    held : int
        Of those, grasps held (the verdict).
    simulated : int
        Grasps simulated in this run (those of the labelled files).
    seconds : float
        Seconds spent labelling, summed over the labelled files.
    """

    source: pathlib.Path
    folder: pathlib.Path | None
    protocol: str
    labelled: tuple[pathlib.Path, ...]
    skipped: tuple[pathlib.Path, ...]
    failures: tuple[dict[str, Any], ...]
    grasps: int
    held: int
    simulated: int
    seconds: float

    @property
    def ok(self) -> bool:
        """True when no file failed."""
        return not self.failures

    @property
    def rate(self) -> float | None:
        """Grasps simulated per second of labelling, None when nothing was simulated."""
        return self.simulated / self.seconds if self.seconds > 0 else None


@dataclasses.dataclass(frozen=True)
class _Task:
    path: str
    key: str
    options: dict


def _label(task: _Task) -> dict:
    """Label one file; failures are returned as values (a broken object never stops a run)."""
    import traceback

    from meshgrasp.dataset.physics_labels import label_grasp_file

    try:
        return {"key": task.key, **label_grasp_file(task.path, key=task.key, **task.options)}
    except Exception as exc:
        message = str(exc) or repr(exc)
        if task.path not in message:  # name the file (h5py's own errors name none)
            message = f"{task.path}: {message}"
        return {"key": task.key, "status": "failed", "error_type": type(exc).__name__,
                "message": message, "traceback": traceback.format_exc(limit=-3)}


def simulate_dataset(source: str | os.PathLike, *, protocol: str = "shake", trials: int = 1,
                     also: Any = None, workers: int = 1, seed: int = 0,
                     mass: float | None = None, force_limit: float | None = None,
                     mesh_root: str | os.PathLike | None = None, overwrite: bool = False,
                     hull: bool = False,
                     on_failure: Callable[[dict[str, Any]], None] | None = None,
                     ) -> SimulationSummary:
    """Simulate every grasp of a dataset (or of one grasp file) in MuJoCo and store the
    labels in its files: what ``meshgrasp simulate`` does.

    Parameters
    ----------
    source : path-like
        A dataset folder, a folder of grasp files or one grasp file
        (:func:`meshgrasp.dataset.list_grasp_files`; each file's generator derives from
        ``seed`` and its key).
    protocol : str
        The verdict's protocol (:data:`meshgrasp.physics.simulate.PROTOCOLS`).
    trials : int
        Trials per grasp, 1 to :data:`meshgrasp.dataset.physics_labels.MAX_TRIALS`.
    also : sequence of str or str, optional
        Other protocols whose trials count in ``physics_held_fraction`` only.
    workers : int
        Worker processes, 1 to :data:`meshgrasp.limits.MAX_WORKERS` (1: in this process).
    seed : int
        Global seed of the pose noise, >= 0.
    mass, force_limit : float, optional
        Object mass (kg) and squeezing force per finger (N), > 0; defaults of
        :func:`meshgrasp.physics.simulate.simulate_grasps`.
    mesh_root : path-like, optional
        The folder the files' object paths are relative to
        (:func:`meshgrasp.dataset.resolve_mesh`).
    overwrite : bool
        Simulate again even where labels made with the same settings exist.
    hull : bool
        Simulate non-convex objects as their convex hull instead of their convex parts.
    on_failure : callable, optional
        Called with each failure (a dict as in ``failures``) as it happens.

    Returns
    -------
    SimulationSummary

    Raises
    ------
    ValueError
        Bad parameters (``mesh_root`` not a folder too), no grasp file in ``source``, or
        its dataset folder in use by another run.
    FileNotFoundError
        When ``source`` is neither a file nor a folder.
    ImportError
        When MuJoCo is not installed (with the install hint).

    Examples
    --------
    >>> from meshgrasp.dataset import simulate_dataset
    >>> simulate_dataset("/nowhere/data", workers=0)
    Traceback (most recent call last):
    ...
    ValueError: workers must be ...
    """
    from meshgrasp._checks import check_folder, check_int, check_positive
    from meshgrasp.dataset.physics_labels import check_also, check_trials
    from meshgrasp.limits import MAX_WORKERS
    from meshgrasp.physics.protocols import PROTOCOLS
    from meshgrasp.physics.scene import import_mujoco

    if not isinstance(protocol, str) or protocol not in PROTOCOLS:  # not a failure per file
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    workers = check_int("workers", workers, minimum=1, maximum=MAX_WORKERS)
    seed = check_int("seed", seed, minimum=0)
    if mass is not None:
        check_positive("mass", mass, unit="kg")
    if force_limit is not None:
        check_positive("force_limit", force_limit, unit="N")
    if mesh_root is not None:
        check_folder("mesh_root", mesh_root)
    trials, also = check_trials(trials), check_also(also, protocol)  # before any file
    import_mujoco()  # the install hint before any work
    from meshgrasp.dataset.objectsets import MESH_SUFFIXES

    src = pathlib.Path(source)
    if src.suffix.lower() in MESH_SUFFIXES and src.is_file():  # a usage error, not a file's
        raise ValueError(f"source: {source} is a mesh, not a grasp file: make grasps on it "
                         f"first (meshgrasp generate {source} --out DIR), then simulate DIR")
    files = list_grasp_files(source)
    if not files:
        raise ValueError(f"source: no grasp files (.h5, .hdf5) under {source}")
    options = {"protocol": protocol, "seed": seed, "mass": mass, "force_limit": force_limit,
               "mesh_root": mesh_root, "overwrite": bool(overwrite), "hull": bool(hull),
               "trials": trials, "also": also}
    tasks = [_Task(str(path), key, options) for key, path in files]
    results: list[tuple[_Task, dict]] = []

    def on_result(task: _Task, outcome: Any) -> None:
        if isinstance(outcome, executors.TaskFailure):
            outcome = {"key": task.key, "status": outcome.status,
                       "error_type": outcome.error_type,
                       "message": f"{task.path}: {outcome.message}"}
        results.append((task, outcome))
        if outcome["status"] not in ("done", "skipped") and on_failure is not None:
            on_failure(_failure(task, outcome))

    folder = dataset_folder(source)
    with folder_lock(folder, "simulate") if folder is not None else contextlib.nullcontext():
        executors.run_tasks(tasks, _label, on_result=on_result,
                            executor="serial" if workers == 1 else "process",
                            workers=workers)
        if folder is not None:
            update_manifest(folder)
    done = [r for _, r in results if r["status"] == "done"]
    kept = [r for _, r in results if r["status"] == "skipped"]
    return SimulationSummary(
        source=pathlib.Path(source), folder=folder, protocol=protocol,
        labelled=tuple(pathlib.Path(t.path) for t, r in results if r["status"] == "done"),
        skipped=tuple(pathlib.Path(t.path) for t, r in results if r["status"] == "skipped"),
        failures=tuple(_failure(t, r) for t, r in results
                       if r["status"] not in ("done", "skipped")),
        grasps=sum(r["num_grasps"] for r in done + kept),
        held=sum(r["num_held"] for r in done + kept),
        simulated=sum(r["num_grasps"] for r in done),
        seconds=float(sum(r["seconds"] for r in done)))


def _failure(task: _Task, outcome: dict) -> dict[str, Any]:
    """A failed file's record: key, file, status, error_type, message."""
    return {"key": task.key, "file": task.path, "status": outcome["status"],
            "error_type": outcome.get("error_type"), "message": outcome.get("message")}


def dataset_folder(source: str | os.PathLike) -> pathlib.Path | None:
    """The dataset folder (the one holding ``manifest.json``) that ``source``, a dataset
    folder or a grasp file under its ``grasps/`` folder, belongs to; None otherwise."""
    src = pathlib.Path(source).resolve()
    if src.is_dir():
        return src if (src / "manifest.json").is_file() else None
    for folder in src.parents:
        if folder.name == "grasps" and (folder.parent / "manifest.json").is_file():
            return folder.parent
    return None


def update_manifest(folder: str | os.PathLike) -> dict[str, Any]:
    """Record in ``DIR/manifest.json`` where each finished object's success label comes from.

    Each finished object's entry gets ``object_in_gripper`` (its file's label source:
    ``"mujoco:<protocol>"`` or ``"analytic:force_closure"``) and, when the file holds
    physics labels, ``num_held``; the manifest's own ``object_in_gripper`` becomes the one
    source they share, or ``"mixed"`` when they differ (some files not simulated, or
    simulated with different protocols); files without grasps do not count. The manifest
    is rewritten atomically; the generation parameters (``params``) are left as they are,
    so ``generate`` still resumes.

    Parameters
    ----------
    folder : path-like
        A dataset folder (from :func:`meshgrasp.dataset.generate`).

    Returns
    -------
    dict
        The manifest written.

    Raises
    ------
    FileNotFoundError
        When ``folder`` holds no ``manifest.json``.
    """
    import h5py
    import numpy as np

    from meshgrasp.dataset.physics_labels import LABEL

    folder = pathlib.Path(folder)
    manifest = _read_manifest(folder)
    if manifest is None:
        raise FileNotFoundError(f"{folder} holds no dataset (no manifest.json)")
    sources = set()
    for entry in manifest.get("objects", []):
        path = folder / str(entry.get("output", ""))
        if entry.get("status") not in FINISHED or not entry.get("output") \
                or not path.is_file():
            continue
        try:
            with h5py.File(path, "r") as f:
                source = (str(f[LABEL].attrs.get("source", ANALYTIC)) if LABEL in f
                          else ANALYTIC)
                held = f["grasps/qualities/physics_held"][()] \
                    if "grasps/qualities/physics_held" in f else None
                empty = len(f["grasps/qualities/epsilon"]) == 0
        except (OSError, KeyError) as exc:  # a corrupt file: simulate reports it failed
            logger.warning("%s: not a readable grasp file (%s); its manifest entry is left "
                           "as it was", path, exc)
            continue
        entry["object_in_gripper"] = source
        if held is not None:
            entry["num_held"] = int(np.count_nonzero(held))
        else:
            entry.pop("num_held", None)
        if not empty:  # a file without grasps has no labels to disagree with
            sources.add(source)
    if sources:
        manifest["object_in_gripper"] = sources.pop() if len(sources) == 1 else "mixed"
    manifest["updated"] = _now()
    with _atomic_path(folder / "manifest.json") as tmp:
        pathlib.Path(tmp).write_text(json_dumps(manifest, indent=1) + "\n")
    return manifest
