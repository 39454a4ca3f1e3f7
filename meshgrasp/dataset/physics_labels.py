"""Physics labels in grasp files: written beside the analytic scores, and the files labelled.

Layout added to a grasp file (:mod:`meshgrasp.formats.graspfile`) by :func:`write_physics_labels`:

=============================================  ==========================================
``grasps/qualities/flex/object_in_gripper``    (n,) int64, 1 = held; where ACRONYM's
                                               loader reads its FleX label; attr
                                               ``source`` = ``"mujoco:<protocol>"``;
                                               only where it is absent or meshgrasp's
                                               (has a ``source``): FleX's stays
``grasps/qualities/physics_held``              (n,) bool: the verdict (the first trial)
``grasps/qualities/physics_held_fraction``     (n,) float64 in [0, 1]: the share of the
                                               ``trials`` (pose-noise draws) that held;
                                               the verdict as 0 / 1 after one trial
``grasps/qualities/physics_drift``             (n,) float64, metres
``grasps/qualities/physics_rotation``          (n,) float64, radians
``grasps/qualities/physics_time_of_loss``      (n,) float64, seconds (NaN: held)
``grasps/qualities/physics_contacts``          (n, 2) int64, per finger at the end
``grasps/qualities`` attr ``physics_params``   JSON of the settings (protocol, friction,
                                               mass, force limit, noise, seed, solver,
                                               convex parts or hull, trials when > 1)
=============================================  ==========================================

Files of both layouts are labelled: meshgrasp's own grasp files and ACRONYM's
(``grasps/transforms``, ``object/file``, ``object/scale``, ``gripper/type``, FleX labels
under ``grasps/qualities/flex/``). An ACRONYM file keeps every FleX column as it is; the
MuJoCo labels go beside them as ``grasps/qualities/physics_*``.

The file is rewritten atomically (a copy beside it gets the labels, then replaces it), so an
interrupted run leaves each file either with its old contents or with all the new labels.
:func:`label_grasp_file` labels one file and skips a file that already holds labels made
with the same settings (what makes ``meshgrasp simulate`` resumable).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import time
from typing import Any

import numpy as np

from meshgrasp._files import edit_hdf5, open_hdf5
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset.folder import object_seed, resolve_mesh
from meshgrasp.formats.graspfile import read_grasp_file
from meshgrasp.formats.posefiles import read_acronym
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics import simulate as physics
from meshgrasp.physics.protocols import MAX_TRIALS
from meshgrasp.physics.scene import SimOptions
from meshgrasp.physics.simulate import PhysicsResults

__all__ = ["COLUMNS", "LABEL", "MAX_TRIALS", "grasp_file_layout", "label_grasp_file",
           "label_params", "physics_decompose_options", "read_physics_labels",
           "simulate_and_label", "simulate_trials", "write_physics_labels"]


LABEL = "grasps/qualities/flex/object_in_gripper"
COLUMNS = ("held", "held_fraction", "drift", "rotation", "time_of_loss", "contacts")


def write_physics_labels(path: str | os.PathLike, results: PhysicsResults,
                         params: dict[str, Any]) -> pathlib.Path:
    """Add (or replace) the physics labels of ``results`` in the grasp file ``path``.

    Parameters
    ----------
    path : path-like
        A grasp file of parallel-jaw grasps with as many grasps as ``results`` has rows.
    results : PhysicsResults
    params : dict
        JSON-able settings stored as the ``physics_params`` attribute.

    Notes
    -----
    ``flex/object_in_gripper`` is written only where it is absent or was written by
    meshgrasp (it has a ``source`` attribute, or the file is a meshgrasp grasp file): in
    an ACRONYM file it is FleX's label, and it stays, as does everything else under
    ``flex/``.
    """
    path = pathlib.Path(path)
    text = json_dumps(params, sort_keys=True)
    with edit_hdf5(path) as f:  # in memory, one atomic write: a full disk is one OSError
        n = len(f["grasps/qualities/epsilon"] if "grasps/qualities/epsilon" in f
                else f["grasps/transforms"])
        if n != len(results):
            raise ValueError(f"results has {len(results)} rows but {path} holds {n} "
                             "grasps")
        q = f.require_group("grasps/qualities")
        for name in (f"grasps/qualities/physics_{c}" for c in COLUMNS):
            if name in f:
                del f[name]
        # never FleX's own label: ours carry a source (or sit in a meshgrasp file, whose
        # flex label meshgrasp wrote, with or without one)
        if LABEL not in f or "source" in f[LABEL].attrs or "meta/meshgrasp_version" in f:
            if LABEL in f:
                del f[LABEL]
            label = f.create_dataset(LABEL, data=results.held.astype(np.int64))
            label.attrs["source"] = results.source
        for column in COLUMNS:
            data = results.fraction if column == "held_fraction" else getattr(results,
                                                                               column)
            q.create_dataset(f"physics_{column}", data=data)
        q.attrs["physics_params"] = text
    return path


def read_physics_labels(path: str | os.PathLike) -> tuple[PhysicsResults, dict] | None:
    """The physics labels stored in ``path`` and their settings, or None when it has none."""
    with open_hdf5(path) as f:
        if "grasps/qualities" not in f:
            return None
        q = f["grasps/qualities"]
        if "physics_held" not in q or "physics_params" not in q.attrs:
            return None
        params = json.loads(q.attrs["physics_params"])
        columns = {c: q[f"physics_{c}"][()] for c in COLUMNS if f"physics_{c}" in q}
    columns["held"] = columns["held"].astype(bool)
    if "held_fraction" in columns:  # labels written before it existed: one trial
        columns["held_fraction"] = columns["held_fraction"].astype(np.float64)
    return PhysicsResults(protocol=params.get("protocol", ""), **columns), params


def grasp_file_layout(path: str | os.PathLike) -> str:
    """``"meshgrasp"`` for a meshgrasp grasp file, ``"acronym"`` for one of ACRONYM's.

    Raises
    ------
    ValueError
        When ``path`` is not an HDF5 file, or holds neither layout (naming the file).
    """
    with open_hdf5(path) as f:
        if "grasps/qualities/epsilon" in f and "grasps/contacts" in f:
            return "meshgrasp"
        if "grasps/transforms" in f and "object/file" in f:
            return "acronym"
    raise ValueError(f"{path} is neither a meshgrasp nor an ACRONYM grasp file (it needs "
                     "grasps/transforms and object/file)")


def physics_decompose_options(params: dict[str, Any]) -> dict[str, Any]:
    """The CoACD options a grasp file's object is simulated with: those it was generated
    with (``meta/params``, when it was decomposed), else the defaults (``{}``)."""
    if params.get("decompose"):
        return dict(params.get("decompose_options") or {})
    return {}


def label_grasp_file(path: str | os.PathLike, *, protocol: str = "shake",
                     seed: int = 0, key: str | None = None, mass: float | None = None,
                     force_limit: float | None = None, friction: float | None = None,
                     mesh_root: Any = None, overwrite: bool = False,
                     hull: bool = False, trials: int = 1,
                     also: Any = ()) -> dict[str, Any]:
    """Simulate every grasp of one grasp file and store the labels in it.

    Parameters
    ----------
    path : path-like
        The grasp file (parallel-jaw grasps): meshgrasp's, or ACRONYM's (its FleX labels
        stay; see :func:`write_physics_labels`).
    protocol : str
        :func:`meshgrasp.physics.simulate.simulate_grasps`'s protocol.
    seed : int
        Global seed; the file's generator derives from it and ``key``
        (:func:`meshgrasp.dataset.object_seed`).
    key : str, optional
        The object's key (default: the file's stem).
    mass, force_limit : float, optional
        Defaults of :func:`meshgrasp.physics.simulate.simulate_grasps` (the mass: the one
        the object's description file states, a URDF or MJCF, else 0.2 kg).
    friction : float, optional
        Default: the file's ``object/friction``, else 0.5.
    mesh_root : path-like, optional
        Folder that relative object paths in the file are relative to (the search order
        of :func:`meshgrasp.dataset.resolve_mesh`).
    overwrite : bool
        Simulate again even when the file holds labels made with the same settings.
    hull : bool
        Simulate a non-convex object as its convex hull (with a warning) instead of its
        convex parts (:func:`meshgrasp.physics.simulate.simulation_object`; the parts are the
        CoACD options the file was generated with, else the defaults).
    trials : int
        Trials per grasp, 1 to :data:`MAX_TRIALS` (:func:`simulate_trials`): the verdict is
        the first, ``physics_held_fraction`` the share of them that held.
    also : sequence of str or str
        Other protocols whose trials count in ``physics_held_fraction`` only
        (:func:`simulate_trials`).

    Returns
    -------
    dict
        ``status`` (``"done"`` or ``"skipped"``), ``num_grasps``, ``num_held``, ``seconds``.
    """
    start = time.perf_counter()
    path = pathlib.Path(path)
    if grasp_file_layout(path) == "acronym":
        acronym = read_acronym(path)
        grasps: Any = acronym["poses"]
        info: dict[str, Any] = {"file": acronym["file"], "scale": acronym["scale"],
                                "name": None}
        if acronym["friction"] is not None:
            info["friction"] = acronym["friction"]
        if mass is None and acronym["mass"] is not None:
            mass = acronym["mass"]  # the file's own object/mass (ACRONYM: 150 kg/m^3)
        stored: dict[str, Any] = {}
        gripper = acronym["gripper"]
    else:
        content = read_grasp_file(path)
        if not isinstance(content.grasps, Grasps):
            raise ValueError(f"{path} holds contact sets; the physics check needs jaw "
                             "grasps")
        grasps, info, stored = content.grasps, content.object_info, content.params
        gripper = ParallelJawGripper.from_dict(content.gripper["geometry"])
    key = path.stem if key is None else key
    if friction is None:
        friction = float(info.get("friction", 0.5))
    if mass is None:
        mass = _stated_mass(info["file"], path, mesh_root)
    options = physics_decompose_options(stored)
    params = label_params(protocol=protocol, seed=seed, key=key, friction=friction,
                          mass=mass, force_limit=physics.gripper_force(gripper, force_limit),
                          hull=hull, decompose_options=options, trials=trials, also=also)
    existing = read_physics_labels(path)
    if existing is not None and existing[1] == json.loads(json_dumps(params)) and not overwrite:
        return {"status": "skipped", "num_grasps": len(grasps),
                "num_held": int(existing[0].held.sum()),
                "seconds": time.perf_counter() - start}
    if not info["file"]:
        raise ValueError(f"{path} names no object file (an in-memory mesh); cannot simulate")
    obj = load_object(resolve_mesh(info["file"], path, mesh_root=mesh_root),
                      scale=info["scale"],
                      decompose=bool(stored.get("decompose", False)),
                      decompose_options=stored.get("decompose_options") or None,
                      name=info.get("name"))
    rng = np.random.default_rng(object_seed(int(seed), key))
    results = simulate_trials(obj, gripper, grasps, trials=trials, also=also,
                              protocol=protocol, friction=friction, mass=params["mass"],
                              force_limit=params["force_limit"], rng=rng,
                              decompose=not hull, decompose_options=options or None)
    write_physics_labels(path, results, params)
    return {"status": "done", "num_grasps": len(results), "num_held": int(results.held.sum()),
            "seconds": time.perf_counter() - start}


def _stated_mass(stored: str, grasp_file: pathlib.Path, mesh_root: Any) -> float | None:
    """The mass the object's description file (URDF, MJCF) states; None for a mesh file,
    one stating none, or one not found here (loading the object then says so)."""
    from meshgrasp.mesh.description import description_of, is_description

    if not stored or not is_description(stored):
        return None
    try:
        return description_of(resolve_mesh(stored, grasp_file, mesh_root=mesh_root)).mass
    except (OSError, ValueError):
        return None


def label_params(*, protocol: str, seed: int, key: str, friction: float,
                 mass: float | None = None, force_limit: float | None = None,
                 hull: bool = False, decompose_options: dict | None = None,
                 trials: int = 1, also: Any = ()) -> dict:
    """The settings stored with a file's labels (defaults filled in, JSON types).

    ``collision`` says what the object collided as: ``"convex parts"`` (with the CoACD
    ``decompose_options`` used where the mesh is not convex) or ``"hull"``; labels made
    before it existed (on the hull, for every object) are simulated again on resume.
    ``object_frame`` (``"centre of mass"``) marks labels simulated with the object's body
    frame at its centre of mass; those made before (at the mesh origin, which threw an
    object modelled far from it away) are simulated again on resume too.
    ``trials`` is stored only when it is more than one and ``also`` only when it names a
    protocol (labels of one trial, made before they existed, stay current).
    """
    trials = check_trials(trials)
    also = check_also(also, protocol)
    params = {"protocol": protocol, "seed": int(seed), "key": key, "friction": float(friction),
              "mass": physics.MASS if mass is None else float(mass),
              "force_limit": physics.FORCE_LIMIT if force_limit is None else float(force_limit),
              "pose_noise": [float(v) for v in physics.POSE_NOISE],
              "options": dataclasses.asdict(SimOptions()),
              "collision": "hull" if hull else "convex parts",
              "object_frame": "centre of mass"}
    if not hull:
        params["decompose_options"] = dict(decompose_options or {})
    if trials > 1:
        params["trials"] = trials
    if also:
        params["also"] = list(also)
    return json.loads(json_dumps(params))


def check_trials(trials: Any) -> int:
    """``trials`` as an int from 1 to :data:`MAX_TRIALS`, else a ValueError naming it."""
    if isinstance(trials, bool) or not isinstance(trials, int | np.integer) \
            or not 1 <= trials <= MAX_TRIALS:
        raise ValueError(f"trials must be an int from 1 to {MAX_TRIALS}, got {trials!r}")
    return int(trials)


def check_also(also: Any, protocol: str) -> tuple[str, ...]:
    """``also`` (protocols whose trials count in the held fraction only) as a tuple of
    distinct protocols other than ``protocol``, else a ValueError naming it."""
    from meshgrasp.physics.protocols import PROTOCOLS

    if also is None:
        return ()
    if isinstance(also, str):
        also = tuple(p.strip() for p in also.split(",") if p.strip())
    try:
        also = tuple(also)
    except TypeError:
        raise ValueError(f"also must be protocols from {PROTOCOLS}, got {also!r}") from None
    for p in also:
        if p not in PROTOCOLS or p == protocol:
            raise ValueError(f"also must be protocols from {PROTOCOLS} other than the "
                             f"label's {protocol!r}, got {p!r}")
    if len(set(also)) != len(also):
        raise ValueError(f"also names a protocol twice: {also!r}")
    return also


def simulate_trials(obj: Any, gripper: Any, grasps: Any, *, trials: int = 1,
                    also: Any = (), protocol: str = "shake", rng: Any = None,
                    **kwargs: Any) -> PhysicsResults:
    """:func:`meshgrasp.physics.simulate.simulate_grasps` run ``trials`` times per grasp, each trial
    with its own pose-noise draw, in one batch; and as many times with each protocol of
    ``also``, whose trials count in the held fraction only.

    Parameters
    ----------
    obj, gripper, grasps
        As :func:`meshgrasp.physics.simulate.simulate_grasps` (``grasps``: (n,) of them).
    trials : int
        Trials per grasp and protocol, 1 to :data:`MAX_TRIALS`.
    also : sequence of str or str
        Other protocols (or one comma-separated string) run ``trials`` times each after
        ``protocol``'s trials, from the same generator: where the protocols disagree, the
        fraction shows it; the verdict stays ``protocol``'s.
    protocol : str
        The verdict's protocol.
    rng : int, numpy.random.Generator or None
        The pose noise's seed or generator. The first trial of each grasp gets exactly
        the draw a single :func:`~meshgrasp.physics.simulate.simulate_grasps` call with this
        ``rng`` gives it (a generator fills its draws in order), so its verdict is the
        one-trial label.
    **kwargs
        The other keywords of :func:`~meshgrasp.physics.simulate.simulate_grasps`.

    Returns
    -------
    PhysicsResults
        The first trial's columns (the verdict), with ``held_fraction`` (n,) the share of
        all the trials (``trials`` times one plus the protocols of ``also``) that held
        when there are more than one.
    """
    trials = check_trials(trials)
    also = check_also(also, protocol)
    if trials == 1 and not also:
        return physics.simulate_grasps(obj, gripper, grasps, protocol=protocol, rng=rng,
                                       **kwargs)
    poses = grasps.poses if isinstance(grasps, Grasps) else np.asarray(grasps)
    if poses.ndim == 2:
        poses = poses[None]
    n = len(poses)
    generator = np.random.default_rng(rng)  # one stream: the verdict's draws come first
    tiled = np.tile(poses, (trials, 1, 1))
    every = physics.simulate_grasps(obj, gripper, tiled, protocol=protocol, rng=generator,
                                    **kwargs)
    held = [every.held.reshape(trials, n)]
    for other in also:
        held.append(physics.simulate_grasps(obj, gripper, tiled, protocol=other,
                                            rng=generator, **kwargs).held.reshape(trials, n))
    first = slice(0, n)
    return PhysicsResults(held=every.held[first], drift=every.drift[first],
                          rotation=every.rotation[first],
                          time_of_loss=every.time_of_loss[first],
                          contacts=every.contacts[first], protocol=every.protocol,
                          held_fraction=np.concatenate(held).mean(axis=0))


def simulate_and_label(path: str | os.PathLike, obj: Any, gripper: Any, grasps: Any, *,
                       protocol: str, seed: int, key: str, friction: float,
                       hull: bool = False,
                       decompose_options: dict | None = None, trials: int = 1,
                       also: Any = ()) -> int:
    """Simulate ``grasps`` of a loaded object and store the labels in ``path`` (as
    :func:`label_grasp_file` would, same settings: ``decompose_options`` are
    :func:`physics_decompose_options` of the generation parameters); returns the number
    held."""
    params = label_params(protocol=protocol, seed=seed, key=key, friction=friction,
                          mass=getattr(obj, "mass", None), hull=hull,
                          force_limit=physics.gripper_force(gripper, None),
                          decompose_options=decompose_options, trials=trials, also=also)
    results = simulate_trials(obj, gripper, grasps, trials=trials, also=also,
                              protocol=protocol,
                              friction=friction, mass=params["mass"],
                              force_limit=params["force_limit"],
                              rng=np.random.default_rng(object_seed(seed, key)),
                              decompose=not hull,
                              decompose_options=decompose_options or None)
    write_physics_labels(path, results, params)
    return int(results.held.sum())
