"""The options of :func:`meshgrasp.dataset.generate`, checked once (private module; the
class is public as :class:`meshgrasp.dataset.GenerateOptions` and
``meshgrasp.GenerateOptions``).

Heavy modules (numpy, the samplers, MuJoCo) are imported inside the checks, as
:mod:`meshgrasp.dataset` does: importing the dataset module stays cheap.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset import executors

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

__all__ = ["SAMPLERS", "GenerateOptions", "check_friction"]

SAMPLERS = ("antipodal", "contacts")

# Arguments generate passes to each sampler itself (not allowed in sampler_options).
_SAMPLER_OWN_ARGS = {"antipodal": {"obj", "gripper", "count", "friction", "rng", "return_stats"},
                     "contacts": {"obj", "contacts", "count", "friction", "rng"}}


@dataclasses.dataclass(frozen=True, kw_only=True)
class GenerateOptions:
    """Everything :func:`meshgrasp.dataset.generate` takes besides the objects and the
    output folder, checked once when built (``ValueError`` naming the field).

    The first group decides what the files hold (:meth:`params`, which a resumed run must
    match); the second only how the run goes.

    Attributes
    ----------
    grasps_per_object : int
        ``count`` passed to the sampler (>= 1): collision-free grasps wanted per object
        (antipodal; fewer when the object has fewer) or contact sets per object.
    sampler : {"antipodal", "contacts"}
        :func:`meshgrasp.sample_antipodal_grasps` with a parallel-jaw gripper, or
        :func:`meshgrasp.sample_contact_sets` with ``contacts`` contacts per set.
    contacts : int
        Contacts per set for the contacts sampler (>= 3 with friction, >= 2 with
        torsion > 0, >= 7 frictionless:
        :func:`meshgrasp.sampling.contact_sets.check_contact_count`).
    gripper : ParallelJawGripper or dict, optional
        The gripper (antipodal sampler), a dict as ``ParallelJawGripper.to_dict`` gives;
        stored as a ``ParallelJawGripper``, default ``ParallelJawGripper()``; None with the
        contacts sampler (which uses none).
    seed : int
        Global seed (>= 0); each object's generator derives from it and the object's key.
    scale : float, optional
        Source units to metres for objects without their own scale (default 1).
    friction : float
        Coulomb coefficient (dimensionless) for objects without their own: > 0 for the
        antipodal sampler, >= 0 for contact sets.
    sampler_options : dict, optional
        Extra JSON-able keyword arguments for the sampler (e.g. ``approach_angles``);
        stored as a new dict (``{}`` when None).
    decompose : bool
        Convex decomposition with CoACD at load (cached); see :func:`meshgrasp.load_object`.
    decompose_options : dict, optional
        Passed to :func:`meshgrasp.load_object`; stored as a new dict.
    density : float, optional
        Object density, kg/m^3, stored with each file's volume as ACRONYM's
        ``object/density``, ``object/mass`` and ``object/inertia``; None stores none.
    physics : str, optional
        A protocol of :func:`meshgrasp.physics.simulate.simulate_grasps` (``"shake"``, ...): label
        every grasp in MuJoCo as well (:mod:`meshgrasp.dataset.physics_labels`; antipodal only).
        A non-convex object is simulated as its convex parts (its decomposition, else
        CoACD's with the default options: :func:`meshgrasp.physics.simulate.simulation_object`).
    physics_hull : bool
        With ``physics``: simulate non-convex objects as their convex hull instead (a
        warning names how much of the hull each fills); stored in the parameters only
        when True.
    physics_trials : int
        With ``physics``: trials per grasp, each with its own pose-noise draw, 1 to 100
        (:func:`meshgrasp.dataset.physics_labels.simulate_trials`): the label is the first, the
        ``physics_held_fraction`` column the share that held; stored in the parameters
        only when more than 1.
    physics_also : sequence of str or str, optional
        With ``physics``: other protocols (or one comma-separated string) run
        ``physics_trials`` times each as well, counting in ``physics_held_fraction``
        only; stored as a tuple, in the parameters only when given.
    metrics : str or sequence of str, optional
        Extra quality columns, any of ``"robust"``, ``"resistance"``, ``"linf"`` (or one
        comma-separated string): :mod:`meshgrasp.dataset.metric_columns` (antipodal only); stored
        as a tuple in :data:`meshgrasp.dataset.metric_columns.METRICS` order, None when not given.
    mesh_root : path-like, optional
        The folder every grasp file's ``object/file`` is relative to (ACRONYM's
        ``load_mesh(f, mesh_root_dir=ROOT)``); stored resolved; default: the folder the
        objects were found under (a folder, glob root or manifest folder; the common
        folder of several). Recorded in the manifest as ``mesh_root`` and, relative to the
        output folder, ``mesh_root_relative``.
    workers : int
        Worker processes (process executor; local Dask cluster size), >= 1.
    executor : {"process", "dask", "serial"}
        Where objects run (:mod:`meshgrasp.dataset.executors`).
    scheduler : str, distributed.Client, cluster or None
        Dask only: the scheduler address or client; None starts a local cluster.
    timeout : float, optional
        Seconds allowed per object, enforced in the worker with a backstop in the parent
        (:mod:`meshgrasp.dataset.executors`); None: no limit.
    overwrite : bool
        Regenerate every object even when the folder holds files made with other
        parameters (their files are deleted first).
    max_tasks_per_child : int or None
        Objects a worker process handles before it is replaced (process executor).
    progress : bool
        Show a tqdm progress bar on stderr.

    Examples
    --------
    >>> from meshgrasp.dataset import GenerateOptions
    >>> options = GenerateOptions(sampler="contacts", contacts=4, grasps_per_object=50)
    >>> options.params()["contacts"], options.gripper
    (4, None)
    >>> GenerateOptions(sampler="contacts", contacts=2)
    Traceback (most recent call last):
    ...
    ValueError: contacts must be >= 3 for point contacts with friction ...
    """

    # What the files hold (params())
    grasps_per_object: int = 200
    sampler: str = "antipodal"
    contacts: int = 3
    gripper: ParallelJawGripper | dict | None = None
    seed: int = 0
    scale: float | None = None
    friction: float = 0.5
    sampler_options: dict | None = None
    decompose: bool = False
    decompose_options: dict | None = None
    density: float | None = None
    physics: str | None = None
    physics_hull: bool = False
    physics_trials: int = 1
    physics_also: Any = None
    metrics: str | Sequence[str] | None = None
    mesh_root: str | os.PathLike | None = None
    # How the run goes (no file changes with them)
    workers: int = 1
    executor: str = "process"
    scheduler: Any = None
    timeout: float | None = None
    overwrite: bool = False
    max_tasks_per_child: int | None = 100
    progress: bool = True

    def __post_init__(self) -> None:
        from meshgrasp._checks import check_folder, check_int, check_positive

        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)  # frozen: the checked value, once

        from meshgrasp.limits import MAX_CONTACTS, MAX_GRASPS, MAX_WORKERS

        put("grasps_per_object", check_int("grasps_per_object", self.grasps_per_object,
                                           minimum=1, maximum=MAX_GRASPS))
        put("workers", check_int("workers", self.workers, minimum=1, maximum=MAX_WORKERS))
        put("seed", check_int("seed", self.seed, minimum=0))
        put("contacts", check_int("contacts", self.contacts, minimum=1,
                                  maximum=MAX_CONTACTS))
        if self.sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {SAMPLERS}, got {self.sampler!r}")
        executors.check_executor(self.executor, self.scheduler)
        if self.timeout is not None:
            put("timeout", check_positive("timeout", self.timeout))
        if self.max_tasks_per_child is not None:
            put("max_tasks_per_child", check_int("max_tasks_per_child",
                                                 self.max_tasks_per_child, minimum=1))
        if self.scale is not None:
            put("scale", check_positive("scale", self.scale))
        if self.density is not None:
            put("density", check_positive("density", self.density))
        # The sampler's rules, checked here once: a bad value must stop the run before it
        # starts, not fail on every object.
        put("sampler_options", _check_sampler_options(self.sampler, self.sampler_options,
                                                      self.grasps_per_object, self.contacts))
        put("friction", check_friction(self, self.friction))
        put("decompose_options", dict(self.decompose_options or {}))
        put("gripper", _gripper(self.sampler, self.gripper))
        if self.metrics is not None:
            from meshgrasp.dataset.metric_columns import check_metrics

            chosen = check_metrics(self.metrics)
            if chosen and self.sampler != "antipodal":
                raise ValueError("metrics need sampler='antipodal' (jaw grasps)")
            put("metrics", chosen)
        if self.physics is not None:
            from meshgrasp.physics.protocols import PROTOCOLS
            from meshgrasp.physics.scene import import_mujoco

            if self.physics not in PROTOCOLS:
                raise ValueError(f"physics must be one of {PROTOCOLS}, got {self.physics!r}")
            if self.sampler != "antipodal":
                raise ValueError("physics needs sampler='antipodal' (jaw grasps)")
            import_mujoco()
        if not isinstance(self.physics_hull, bool):
            raise ValueError(f"physics_hull must be True or False, got {self.physics_hull!r}")
        if self.physics_hull and self.physics is None:
            raise ValueError("physics_hull is about the physics check: give physics too "
                             "(--hull needs --physics)")
        from meshgrasp.physics.protocols import MAX_TRIALS

        if isinstance(self.physics_trials, bool) or not isinstance(self.physics_trials, int) \
                or not 1 <= self.physics_trials <= MAX_TRIALS:
            raise ValueError(f"physics_trials must be an int from 1 to {MAX_TRIALS}, got "
                             f"{self.physics_trials!r}")
        if self.physics_trials > 1 and self.physics is None:
            raise ValueError("physics_trials is about the physics check: give physics too "
                             "(--physics-trials needs --physics)")
        if self.physics_also is not None:
            if self.physics is None:
                raise ValueError("physics_also is about the physics check: give physics "
                                 "too (--physics-also needs --physics)")
            from meshgrasp.dataset.physics_labels import check_also

            try:
                put("physics_also", check_also(self.physics_also, self.physics) or None)
            except ValueError as exc:
                raise ValueError(f"physics_{exc}") from None
        if self.mesh_root is not None:
            put("mesh_root", check_folder("mesh_root", self.mesh_root).resolve())

    def params(self) -> dict[str, Any]:
        """The parameters that decide what the files hold, as the manifest and every grasp
        file store them (JSON types): a resumed run must match them.

        Keys appear only where they matter (``density``, ``metrics``, ``physics`` when
        set), so that datasets made before an option existed keep matching.
        """
        from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

        # a dict given became a ParallelJawGripper when the options were checked
        gripper = (self.gripper.to_dict() if isinstance(self.gripper, ParallelJawGripper)
                   else None)
        params: dict[str, Any] = {
            "sampler": self.sampler, "grasps_per_object": self.grasps_per_object,
            "seed": self.seed, "gripper": gripper, "decompose": bool(self.decompose),
            "decompose_options": dict(self.decompose_options or {}),
            "sampler_options": dict(self.sampler_options or {}),
            "contacts": self.contacts if self.sampler == "contacts" else None}
        if self.density is not None:
            params["density"] = self.density
        if self.metrics:
            params["metrics"] = list(self.metrics)
        if self.physics is not None:
            params["physics"] = self.physics
            params["success_source"] = f"mujoco:{self.physics}"  # the manifest's label
            if self.physics_hull:
                params["physics_hull"] = True
            if self.physics_trials > 1:
                params["physics_trials"] = self.physics_trials
            if self.physics_also:
                params["physics_also"] = list(self.physics_also)
        # Round-trip through JSON so comparisons with stored params see the same types.
        return json.loads(json_dumps(params))


def check_friction(options: GenerateOptions, friction: Any) -> float:
    """``friction`` as a float, checked against the rules of ``options``'s sampler: the
    antipodal sampler needs friction cones (> 0); the contacts sampler's rule is
    :func:`meshgrasp.sampling.contact_sets.check_contact_count` (with ``options.contacts`` and the
    torsion of ``options.sampler_options``)."""
    from meshgrasp._checks import check_positive
    from meshgrasp.sampling.contact_sets import check_contact_count  # imports numpy: not at the top

    if options.sampler == "antipodal":
        return check_positive("friction", friction)
    mu = check_positive("friction", friction, allow_zero=True)
    torsion = (options.sampler_options or {}).get("torsion") or 0.0
    check_contact_count(options.contacts, mu, torsion)
    return mu


def _gripper(sampler: str, gripper: Any) -> ParallelJawGripper | None:
    """The gripper of the antipodal sampler (default ``ParallelJawGripper()``); None for
    contact sets."""
    if sampler != "antipodal":
        return None
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    if gripper is None:
        return ParallelJawGripper()
    if isinstance(gripper, dict):
        return ParallelJawGripper.from_dict(gripper)
    if not isinstance(gripper, ParallelJawGripper):
        raise ValueError(f"gripper must be a ParallelJawGripper or a dict, got "
                         f"{type(gripper).__name__}")
    return gripper


def _check_sampler_options(sampler: str, options: dict | None, count: int,
                           contacts: int) -> dict:
    """``options`` checked against the sampler's signature (names; the sizes, with
    ``count`` grasps and ``contacts`` per set, against :mod:`meshgrasp.limits`; ``torsion``
    values), as a new dict."""
    import inspect

    from meshgrasp._checks import check_positive
    from meshgrasp.sampling.antipodal import check_antipodal_sizes, sample_antipodal_grasps
    from meshgrasp.sampling.contact_sets import check_contact_set_sizes, sample_contact_sets

    options = dict(options or {})
    function = sample_antipodal_grasps if sampler == "antipodal" else sample_contact_sets
    allowed = set(inspect.signature(function).parameters) - _SAMPLER_OWN_ARGS[sampler]
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"sampler_options: {', '.join(map(repr, unknown))} not accepted by "
                         f"the {sampler} sampler (accepted: {', '.join(sorted(allowed))})")
    defaults = {name: p.default for name, p in inspect.signature(function).parameters.items()}
    sizes = {name: options.get(name, defaults[name]) for name in defaults
             if name in ("num_edges", "approach_angles", "rays_per_sample", "max_samples",
                         "batch_size", "pool_factor")}
    if sampler == "antipodal":
        check_antipodal_sizes(count, **sizes)
    else:
        check_contact_set_sizes(contacts, count, **sizes)
    if options.get("torsion") is not None:
        check_positive("torsion", options["torsion"], allow_zero=True)  # 0: point contacts
    return options
