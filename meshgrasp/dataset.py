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

import dataclasses
import json
import os
import pathlib
from typing import Any

from meshgrasp import executors
from meshgrasp._dataset_folder import FORMAT, _folder_lock
from meshgrasp._dataset_run import DatasetSummary, _generate_locked
from meshgrasp._dataset_tables import (
    contact_pair_ids,
    export_parquet,
    filter_rows,
    grasp_files,
    load,
    mesh_roots,
)
from meshgrasp._dataset_worker import object_seed
from meshgrasp.objectsets import ObjectSpec, resolve_objects
from meshgrasp.outputs import check_output_folder

__all__ = ["FORMAT", "ObjectSpec", "DatasetSummary", "resolve_objects", "object_seed", "generate",
           "load", "export_parquet", "filter_rows", "contact_pair_ids", "mesh_roots",
           "grasp_files"]

SAMPLERS = ("antipodal", "contacts")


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
    from meshgrasp.contact_sets import sample_contact_sets
    from meshgrasp.sampling import sample_antipodal_grasps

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
    needs friction cones (> 0); the contacts sampler's rule is
    :func:`meshgrasp.contact_sets.check_contacts_per_set`."""
    from meshgrasp._checks import check_positive
    from meshgrasp.contact_sets import check_contacts_per_set  # imports numpy: not at the top

    if sampler == "antipodal":
        return check_positive("friction", friction)
    mu = check_positive("friction", friction, allow_zero=True)
    torsion = sampler_options.get("torsion") or 0.0
    check_contacts_per_set(contacts_per_set, mu, torsion, name="contacts_per_set")
    return mu
