"""Grasp datasets over object sets: resumable generation and one-table loading.

:func:`generate` samples and scores grasps on every object of a set
(:mod:`meshgrasp.dataset.objectsets`) on an executor
(:mod:`meshgrasp.dataset.executors`) and writes one HDF5 file per object in ACRONYM's
layout (:mod:`meshgrasp.formats.graspfile`); :func:`load` and
:func:`export_parquet` turn a dataset folder into one table; :func:`example_dataset`
writes a tiny one (boxes, a few grasps each) for examples and quick tries.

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

Grasp files and their meshes
----------------------------
:func:`list_grasp_files` lists the grasp files of a dataset folder, a folder of grasp
files or one file, and :func:`resolve_mesh` finds the mesh a grasp file names (its search
order is documented there); every command (``view``, ``evaluate``, ``simulate``) uses
these two. :func:`simulate_dataset` adds physics labels to every grasp file of a dataset
(``meshgrasp simulate``).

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
the worker and by the parent: see :mod:`meshgrasp.dataset.executors`). Killing the main process
loses at most the objects in flight.

On a Dask cluster
-----------------
The workers read the meshes and write the grasp files themselves, so the output folder
and the meshes must be on a filesystem every worker sees at the same path (NFS, a
cluster filesystem, or one machine); paths are made absolute before they are sent, so a
relative ``out_dir`` means the same folder on every worker. The run follows the cluster
as it grows and shrinks, waits while no worker is connected (see
:mod:`meshgrasp.dataset.executors`), and ``manifest.json``'s ``run.workers`` records the most
workers that were connected at once (the pool's size for the process executor).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
from typing import Any

from meshgrasp._lazy import attach
from meshgrasp.dataset._run import DatasetSummary, _generate_locked
from meshgrasp.dataset._worker import WORKER_MODULES
from meshgrasp.dataset.example import example_dataset
from meshgrasp.dataset.executors import start_forkserver
from meshgrasp.dataset.folder import (
    FORMAT,
    RENAMED_PARAMS,
    folder_lock,
    list_grasp_files,
    mesh_roots,
    object_seed,
    resolve_mesh,
)
from meshgrasp.dataset.objectsets import ObjectSpec, resolve_objects
from meshgrasp.dataset.options import SAMPLERS, GenerateOptions, check_friction
from meshgrasp.dataset.simulate import SimulationSummary, simulate_dataset
from meshgrasp.dataset.tables import (
    contact_pair_ids,
    export_parquet,
    filter_rows,
    grasp_files,
    load,
)
from meshgrasp.outputs import check_output_folder

__all__ = ["FORMAT", "SAMPLERS", "ObjectSpec", "GenerateOptions", "DatasetSummary",
           "resolve_objects", "object_seed", "generate", "load", "export_parquet",
           "filter_rows", "contact_pair_ids", "mesh_roots", "grasp_files", "list_grasp_files",
           "resolve_mesh", "simulate_dataset", "SimulationSummary", "example_dataset"]

#: the submodules (meshgrasp.dataset.exports, ...) on first access after `import meshgrasp`
__getattr__, __dir__ = attach(globals(), {})

# ---------------------------------------------------------------------------- generate
def generate(objects: Any, out_dir: str | os.PathLike, *,
             options: GenerateOptions | None = None, **keywords: Any) -> DatasetSummary:
    """Sample and score grasps on every object and write a dataset folder.

    Parameters
    ----------
    objects : path-like or iterable of path-like
        Mesh files, folders, glob patterns and manifest files
        (:mod:`meshgrasp.dataset.objectsets`).
    out_dir : path-like
        The dataset folder (created if missing; resumed if it holds a dataset).
    options : GenerateOptions, optional
        The run's options, checked once; keywords given as well replace its fields.
    **keywords
        Any field of :class:`GenerateOptions`, with its default when not given:
        ``grasps_per_object=200``, ``sampler="antipodal"``, ``contacts=3``,
        ``gripper=None``, ``seed=0``, ``scale=None``, ``friction=0.5``,
        ``sampler_options=None``, ``decompose=False``, ``decompose_options=None``,
        ``density=None``, ``physics=None``, ``physics_hull=False``, ``physics_trials=1``,
        ``physics_also=None``, ``metrics=None``, ``mesh_root=None``,
        ``workers=1``, ``executor="process"``, ``scheduler=None``, ``timeout=None``,
        ``overwrite=False``, ``max_tasks_per_child=100``, ``progress=True``.

    Returns
    -------
    DatasetSummary

    Raises
    ------
    TypeError
        A keyword that is not a field of :class:`GenerateOptions`.
    ValueError
        Bad parameters, or (without ``overwrite``) ``out_dir`` holds grasps made with other
        parameters.

    Examples
    --------
    A script calls it under ``if __name__ == "__main__":`` (the default executor's workers
    are processes that import the script first); ``executor="serial"`` runs here:

    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import generate
    >>> from meshgrasp.dataset import load
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     mesh = pathlib.Path(tmp) / "box.obj"
    ...     _ = trimesh.creation.box(extents=(0.05, 0.04, 0.1)).export(mesh)
    ...     summary = generate(mesh, pathlib.Path(tmp) / "data", grasps_per_object=10,
    ...                        executor="serial", progress=False)
    ...     columns = load(pathlib.Path(tmp) / "data")
    >>> summary.done, summary.grasps, columns["pose"].shape, columns["epsilon"].shape
    (1, 10, (10, 4, 4), (10,))
    """
    options = _options(options, keywords)
    if options.executor == "process":  # its imports overlap the objects' resolution
        start_forkserver(WORKER_MODULES)
    specs = resolve_objects(objects, scale=options.scale, friction=options.friction)
    if not specs:
        raise ValueError("objects: no objects given")
    if options.mesh_root is not None:
        root = pathlib.Path(options.mesh_root)
    else:
        root = pathlib.Path(os.path.commonpath([s.root or os.path.dirname(s.file)
                                                for s in specs]))
    specs = [dataclasses.replace(s, root=str(root)) for s in specs]
    for spec in specs:  # a manifest's own friction must follow the same rules
        if spec.friction != options.friction:
            try:
                check_friction(options, spec.friction)
            except ValueError as exc:
                raise ValueError(f"objects: {spec.key} ({spec.file}): {exc}") from None

    # Absolute: tasks carry their output paths to workers that may run elsewhere (Dask).
    out = check_output_folder("out_dir", out_dir).absolute()
    grasp_dir = out / "grasps"
    grasp_dir.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        return _generate_locked(specs, out, options)


def _options(options: GenerateOptions | None, keywords: dict[str, Any]) -> GenerateOptions:
    """``options`` with ``keywords`` replacing its fields (checked once, when built)."""
    fields = {f.name for f in dataclasses.fields(GenerateOptions)}
    for name in keywords:
        if name not in fields:
            hint = f" (now {RENAMED_PARAMS[name]!r})" if name in RENAMED_PARAMS else ""
            raise TypeError(f"generate() got an unexpected keyword argument {name!r}{hint}")
    if options is None:
        return GenerateOptions(**keywords)
    if not isinstance(options, GenerateOptions):
        raise TypeError(f"options must be a GenerateOptions, got {type(options).__name__}")
    return dataclasses.replace(options, **keywords) if keywords else options
