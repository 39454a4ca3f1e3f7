"""Scene datasets: many tabletop scenes, generated like grasp datasets.

:func:`generate_scenes` makes ``count`` scenes from an object set on an executor
(:mod:`meshgrasp.dataset.executors`: local processes, Dask, or this process) and writes a
scene folder::

    DIR/manifest.json            parameters, versions, seed, the mesh root, the objects,
                                 each scene's status and counts (rewritten atomically)
    DIR/scene_contacts/NNNNNN.npz  Contact-GraspNet's scene_contacts layout
    DIR/scenes/NNNNNN.h5         ours: grasps, removal counts, views (meshgrasp.scene.files)
    DIR/views/NNNNNN_VV.npz      with view_files: each view in Contact-GraspNet's inference
                                 layout (depth, K, segmap, camera_pose, pc_cam)
    DIR/failures.jsonl           one JSON line per failed scene
    DIR/.lock                    while a run goes on

One scene, ``i``:

1. its generator is ``numpy.random.default_rng(SeedSequence([seed, i]))``; it draws the
   number of objects (uniform in ``objects_per_scene``), the objects
   (:func:`~meshgrasp.scene.layout.draw_objects`), their placements
   (:func:`~meshgrasp.scene.layout.place_objects`), the cameras
   (:func:`~meshgrasp.scene.camera.hemisphere_cameras` around the table top's centre)
   and the depth noise, in that order;
2. each object's grasps: read from ``grasps`` (a dataset folder or a folder of grasp
   files, ours or ACRONYM's, matched to the objects by key:
   :func:`meshgrasp.dataset.folder.list_grasp_files`), else sampled on the fly with the
   object's own generator (:func:`meshgrasp.dataset.folder.object_seed`), the same in
   every scene; then filtered in the scene (:mod:`meshgrasp.scene.grasps`);
3. ``views`` views rendered (:mod:`meshgrasp.scene.render`), with the contacts each sees;
4. both files written.

A scene depends on nothing but the seed, its index and the parameters: the files are
byte-identical whatever the number of workers, the executor, the order or the
interruptions. A scene is finished when its HDF5 file exists (written last): running
again on the same folder does the rest; other parameters are refused unless
``overwrite=True``. An object with no stable placement (a sphere) is never placed: a
scene that draws it has one object fewer, and the manifest lists it under
``unplaceable``.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import logging
import math
import os
import pathlib
import sys
import time
from typing import Any

import numpy as np

from meshgrasp import __version__
from meshgrasp._checks import check_bool, check_int, check_positive
from meshgrasp._files import write_bytes
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset import executors
from meshgrasp.dataset.folder import folder_lock, list_grasp_files, object_seed
from meshgrasp.dataset.objectsets import ObjectSpec, resolve_objects
from meshgrasp.gripper.parallel_jaw import gripper_from_spec
from meshgrasp.limits import MAX_OBJECTS_PER_SCENE, MAX_SCENES, MAX_VIEWS, MAX_WORKERS
from meshgrasp.mesh.collision import ObjectCollision
from meshgrasp.mesh.objects import load_object
from meshgrasp.outputs import check_output_folder
from meshgrasp.scene.camera import hemisphere_cameras
from meshgrasp.scene.files import mesh_centre, write_scene_contacts, write_scene_h5, write_view_npz
from meshgrasp.scene.grasps import REASONS, ObjectGrasps, filter_scene_grasps
from meshgrasp.scene.layout import (
    TABLE_EXTENTS,
    SceneObject,
    Support,
    draw_objects,
    place_objects,
)
from meshgrasp.scene.noise import DepthNoise
from meshgrasp.scene.render import (
    FIRST_OBJECT_ID,
    SUPPORT_ID,
    RenderScene,
    render_views,
    visible_contacts,
)

__all__ = ["SceneOptions", "SceneSummary", "generate_scenes", "scene_name"]

logger = logging.getLogger(__name__)


def scene_name(index: int) -> str:
    """The file stem of scene ``index``: six digits, as Contact-GraspNet names its."""
    return f"{index:06d}"


@dataclasses.dataclass(frozen=True)
class SceneOptions:
    """The parameters of a scene run (checked once, when built).

    Attributes
    ----------
    count : int
        Scenes (1 to :data:`MAX_SCENES`).
    objects_per_scene : (int, int)
        Smallest and largest number of objects drawn per scene.
    views : int
        Camera views per scene (0 to :data:`MAX_VIEWS`).
    seed : int
    grasps : str or None
        A dataset folder or folder of grasp files to read each object's grasps from; None:
        sample ``grasps_per_object`` on the fly.
    grasps_per_object : int
        Grasps sampled per object (when ``grasps`` is None).
    gripper : str, dict or None
        A preset, JSON or dict (:func:`meshgrasp.gripper.parallel_jaw.gripper_from_spec`).
    friction : float
        Friction of the sampled grasps' scoring.
    scale : float or None
        Mesh units to metres (None: as the object set says).
    support : {"table", "plane"}
    table : (float, float, float), metres
        The table's extents (a plane: its first two are the placement area).
    max_approach_angle : float or None, degrees
        Keep grasps approaching within this angle of straight down.
    view_files : bool
        Also write each view as ``views/NNNNNN_VV.npz`` in Contact-GraspNet's inference
        layout (:func:`~meshgrasp.scene.files.write_view_npz`; about 5 MB a view).
    settle : bool
        Keep only the placements the MuJoCo drop-and-settle check holds at rest (the
        ``physics`` extra, checked here: ImportError naming it when MuJoCo is missing;
        :meth:`~meshgrasp.scene.layout.SceneObject.prepare`).
    noise : dict or None
        :class:`~meshgrasp.scene.noise.DepthNoise` fields; None: exact depth.
    workers, executor, scheduler, timeout
        As :func:`meshgrasp.dataset.generate`.
    overwrite : bool
    progress : bool
        A progress bar on stderr.
    """

    count: int = 10
    objects_per_scene: tuple[int, int] = (3, 5)
    views: int = 4
    seed: int = 0
    grasps: str | None = None
    grasps_per_object: int = 200
    gripper: Any = None
    friction: float = 0.5
    scale: float | None = None
    support: str = "table"
    table: tuple[float, float, float] = TABLE_EXTENTS
    max_approach_angle: float | None = None
    settle: bool = False
    view_files: bool = False
    noise: dict | None = None
    workers: int = 1
    executor: str = "process"
    scheduler: Any = None
    timeout: float | None = None
    overwrite: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        check_int("count", self.count, minimum=1, maximum=MAX_SCENES)
        low_high = tuple(self.objects_per_scene)
        if len(low_high) != 2:
            raise ValueError(f"objects_per_scene must be (low, high), got "
                             f"{self.objects_per_scene!r}")
        low = check_int("objects_per_scene", low_high[0], minimum=1,
                        maximum=MAX_OBJECTS_PER_SCENE)
        high = check_int("objects_per_scene", low_high[1], minimum=1,
                         maximum=MAX_OBJECTS_PER_SCENE)
        if low > high:
            raise ValueError(f"objects_per_scene must be low..high with low <= high, got "
                             f"{low}..{high}")
        object.__setattr__(self, "objects_per_scene", (low, high))
        check_int("views", self.views, minimum=0, maximum=MAX_VIEWS)
        check_int("seed", self.seed, minimum=0)
        check_int("grasps_per_object", self.grasps_per_object, minimum=1)
        check_positive("friction", self.friction)
        if self.support not in ("table", "plane"):
            raise ValueError(f"support must be 'table' or 'plane', got {self.support!r}")
        table = tuple(self.table)
        if (len(table) != 3 or not all(isinstance(v, int | float) and math.isfinite(v)
                                       for v in table)
                or min(table[:2] if self.support == "plane" else table) <= 0):
            raise ValueError(f"table must be three finite sizes in metres, > 0 (a plane: "
                             f"its first two), got {self.table!r}")
        object.__setattr__(self, "table", tuple(float(v) for v in table))
        self.make_support()
        if self.max_approach_angle is not None and not (
                0.0 <= float(self.max_approach_angle) <= 180.0):
            raise ValueError("max_approach_angle must be in [0, 180] degrees, got "
                             f"{self.max_approach_angle!r}")
        check_bool("settle", self.settle)
        if self.settle:
            from meshgrasp.physics.scene import import_mujoco

            import_mujoco()  # the settle check needs MuJoCo: say so before any scene
        check_bool("view_files", self.view_files)
        if self.noise is not None:
            DepthNoise(**self.noise)
        gripper_from_spec(self.gripper)
        check_int("workers", self.workers, minimum=1, maximum=MAX_WORKERS)
        executors.check_executor(self.executor, self.scheduler)

    def make_support(self) -> Support:
        """The :class:`~meshgrasp.scene.layout.Support` these options describe."""
        if self.support == "plane":
            return Support.plane(tuple(self.table)[:2])
        return Support.box(tuple(self.table))

    def params(self) -> dict[str, Any]:
        """What the files depend on (stored in the manifest and every scene file)."""
        return {"objects_per_scene": list(self.objects_per_scene), "views": self.views,
                "seed": self.seed, "grasps": self.grasps,
                "grasps_per_object": self.grasps_per_object,
                "gripper": gripper_from_spec(self.gripper).to_dict(),
                "friction": self.friction, "scale": self.scale, "support": self.support,
                "table": list(self.table), "max_approach_angle": self.max_approach_angle,
                "settle": self.settle, "view_files": self.view_files, "noise": self.noise}


@dataclasses.dataclass(frozen=True)
class SceneSummary:
    """What a run did.

    Attributes
    ----------
    out_dir : pathlib.Path
    scenes : int
        Scenes in the folder's run (``count``).
    done : int
        Finished scenes (this run and before).
    skipped : int
        Scenes already finished before this run.
    failed : int
    objects : int
        Objects placed, over the scenes this run made.
    grasps : int
        Grasps kept, over the scenes this run made.
    removed : dict of str to int
        Grasps removed per reason, over the scenes this run made.
    unplaceable : tuple of str
        Objects with no stable placement.
    seconds : float
    """

    out_dir: pathlib.Path
    scenes: int
    done: int
    skipped: int
    failed: int
    objects: int
    grasps: int
    removed: dict[str, int]
    unplaceable: tuple[str, ...]
    seconds: float

    def table(self) -> str:
        """A few lines for people."""
        made = self.done - self.skipped
        rate = made / self.seconds if self.seconds > 0 else 0.0
        removed = ", ".join(f"{k} {v}" for k, v in self.removed.items())
        lines = [f"scenes        {self.done} of {self.scenes} done ({self.skipped} before "
                 f"this run, {self.failed} failed)",
                 f"objects       {self.objects} placed; no stable placement: "
                 f"{', '.join(self.unplaceable) or 'none'}",
                 f"grasps        {self.grasps} kept; removed: {removed}",
                 f"seconds       {self.seconds:.1f} ({rate:.2f} scenes/s)",
                 f"out           {self.out_dir}"]
        return "\n".join(lines)


@dataclasses.dataclass(frozen=True)
class _Job:
    """What every scene task needs (picklable, small)."""

    specs: tuple[ObjectSpec, ...]
    grasp_files: dict[str, str]
    options: SceneOptions
    scenes_dir: str
    contacts_dir: str
    mesh_root: str
    views_dir: str


# Per worker process: prepared objects and their grasps, by key (built on first use).
_CACHE: dict[tuple, tuple[SceneObject, ObjectGrasps]] = {}
_SUPPORTS: dict[tuple, ObjectCollision] = {}
_CENTRES: dict[tuple, np.ndarray] = {}


def _prepared(job: _Job, index: int) -> tuple[SceneObject, ObjectGrasps]:
    spec = job.specs[index]
    o = job.options
    key = (spec.key, spec.file, spec.scale, o.seed, o.grasps, o.grasps_per_object,
           json_dumps(o.params()["gripper"], sort_keys=True), o.friction, o.settle)
    if key not in _CACHE:
        obj = load_object(spec.file, scale=spec.scale)
        item = SceneObject.prepare(spec.key, obj, settle=o.settle)
        gripper = gripper_from_spec(o.gripper)
        if o.grasps is None:
            grasps = ObjectGrasps.sample(obj, gripper, o.grasps_per_object,
                                         friction=spec.friction,
                                         rng=np.random.default_rng(object_seed(o.seed,
                                                                               spec.key)))
        elif spec.key in job.grasp_files:
            grasps = ObjectGrasps.from_file(job.grasp_files[spec.key], obj, gripper)
        else:
            logger.warning("no grasp file for object %s in %s", spec.key, o.grasps)
            grasps = ObjectGrasps.empty()
        _CACHE[key] = (item, grasps)
    return _CACHE[key]


def _centre(spec: ObjectSpec, obj: Any) -> np.ndarray:
    """Where Contact-GraspNet's renderer centres the object's mesh (its vertex mean, as
    trimesh loads the file; a URDF's, which it cannot load: our mesh's), metres."""
    key = (spec.file, spec.scale)
    if key not in _CENTRES:
        if pathlib.Path(spec.file).suffix.lower() == ".urdf":
            _CENTRES[key] = np.asarray(obj.mesh.vertices, dtype=np.float64).mean(axis=0)
        else:
            _CENTRES[key] = mesh_centre(spec.file, spec.scale)
    return _CENTRES[key]


def _support_collision(support: Support) -> ObjectCollision:
    key = (support.kind, support.extents)
    if key not in _SUPPORTS:
        _SUPPORTS[key] = support.collision()
    return _SUPPORTS[key]


def _make_scene(job: _Job, index: int) -> dict[str, Any]:
    """Build and write scene ``index``; returns its counts (a worker task)."""
    o = job.options
    rng = np.random.default_rng(np.random.SeedSequence([o.seed, index]))
    low, high = o.objects_per_scene
    count = int(rng.integers(low, high + 1))
    drawn = draw_objects(len(job.specs), count, rng)
    prepared = [_prepared(job, i) for i in drawn]
    items = [p[0] for p in prepared]
    support = o.make_support()
    scene = place_objects(items, support=support, rng=rng)
    gripper = gripper_from_spec(o.gripper)
    grasps = filter_scene_grasps(scene, items, [p[1] for p in prepared], gripper,
                                 max_approach_angle=o.max_approach_angle,
                                 support_collision=_support_collision(support))
    cameras = hemisphere_cameras(o.views, (0.0, 0.0, support.top), rng=rng)
    views: list[Any] = []
    visible = np.zeros((0, len(grasps), 2), dtype=bool)
    if cameras:
        meshes = [support.mesh()] + [items[i].obj.mesh for i in scene.objects]
        ids = [SUPPORT_ID] + [FIRST_OBJECT_ID + i for i in range(len(scene))]
        transforms = np.concatenate([np.eye(4)[None], scene.transforms])
        noise = None if o.noise is None else DepthNoise(**o.noise)
        views = render_views(RenderScene(meshes, ids, transforms), cameras, noise=noise,
                             rng=rng)
        grasp_ids = FIRST_OBJECT_ID + grasps.object_index
        visible = np.stack([visible_contacts(grasps.contacts, v, ids=grasp_ids)
                            for v in views]) if len(grasps) else visible.reshape(
                                len(views), 0, 2)
    specs = [job.specs[drawn[i]] for i in scene.objects]
    files = [s.mesh_file for s in specs]
    scales = [s.scale for s in specs]
    name = scene_name(index)
    params = dict(o.params(), scene=index)
    centres = [_centre(job.specs[drawn[i]], items[i].obj) for i in scene.objects]
    write_scene_contacts(pathlib.Path(job.contacts_dir) / f"{name}.npz", scene, files,
                         scales, grasps, views, centres=np.reshape(centres, (-1, 3)))
    if o.view_files:
        for k, view in enumerate(views):
            write_view_npz(pathlib.Path(job.views_dir) / f"{name}_{k:02d}.npz", view)
    write_scene_h5(pathlib.Path(job.scenes_dir) / f"{name}.h5", scene, files, scales, grasps,
                   views=views, visible=visible, gripper=gripper.to_dict(), params=params,
                   mesh_root=job.mesh_root,
                   sources=[prepared[i][1].source for i in scene.objects])
    return {"objects": len(scene), "skipped": scene.skipped, "grasps": len(grasps),
            "removed": {r: int(grasps.removed[r].sum()) for r in REASONS},
            "unplaceable": sorted({items[i].key for i in range(len(items))
                                   if not len(items[i].placements)})}


def _run_scene(job: _Job, index: int) -> dict[str, Any]:
    with executors.time_limit(job.options.timeout):
        return _make_scene(job, index)


def _manifest(path: pathlib.Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise ValueError(f"out_dir: {path} is not a scene manifest ({exc})") from None


def generate_scenes(objects: Any, out_dir: str | os.PathLike, *,
                    options: SceneOptions | None = None, mesh_root: str | os.PathLike | None
                    = None, **keywords: Any) -> SceneSummary:
    """Generate a folder of tabletop scenes (module docstring).

    Parameters
    ----------
    objects : path-like or iterable of path-like
        Mesh files, folders, globs and manifests (:mod:`meshgrasp.dataset.objectsets`).
    out_dir : path-like
        The scene folder (created if missing; resumed if it holds scenes).
    options : SceneOptions, optional
        Keywords given as well replace its fields.
    mesh_root : path-like, optional
        The folder the files' ``obj_paths`` are relative to (default: the objects'
        common folder).
    **keywords
        Fields of :class:`SceneOptions`.

    Returns
    -------
    SceneSummary

    Raises
    ------
    ValueError
        Bad parameters; no objects; ``out_dir`` holds scenes made with other parameters
        (without ``overwrite``).
    """
    started = time.monotonic()
    if options is None:
        options = SceneOptions(**keywords)
    elif keywords:
        options = dataclasses.replace(options, **keywords)
    specs = resolve_objects(objects, scale=options.scale, friction=options.friction)
    if not specs:
        raise ValueError("objects: no objects given")
    root = (pathlib.Path(mesh_root) if mesh_root is not None else pathlib.Path(
        os.path.commonpath([s.root or os.path.dirname(s.file) for s in specs])))
    specs = [dataclasses.replace(s, root=str(root.absolute())) for s in specs]
    grasp_files: dict[str, str] = {}
    if options.grasps is not None:
        try:
            listed = list_grasp_files(options.grasps)
        except FileNotFoundError as exc:
            raise ValueError(f"grasps: {exc}") from None
        grasp_files = {k: str(p.absolute()) for k, p in listed}
        if not grasp_files:
            raise ValueError(f"grasps: no grasp files in {options.grasps}")
    out = check_output_folder("out_dir", out_dir).absolute()
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out, "scene"):
        return _generate_locked(specs, grasp_files, out, options, root, started)


def _generate_locked(specs: list[ObjectSpec], grasp_files: dict[str, str], out: pathlib.Path,
                     options: SceneOptions, root: pathlib.Path,
                     started: float) -> SceneSummary:
    scenes_dir, contacts_dir, views_dir = out / "scenes", out / "scene_contacts", out / "views"
    manifest_path = out / "manifest.json"
    params = dict(options.params(), objects=[[s.key, s.mesh_file, s.scale] for s in specs],
                  mesh_root=str(root.absolute()))
    old = _manifest(manifest_path)
    if options.overwrite:
        old = None  # every scene made again
    elif old is not None and old.get("params") != params:
        diff = sorted(k for k in set(params) | set(old.get("params", {}))
                      if params.get(k) != old.get("params", {}).get(k))
        raise ValueError(f"out_dir: {out} holds scenes made with other parameters "
                         f"({', '.join(diff)}); pass overwrite=True (--overwrite) to make "
                         "them again")
    if old is None:
        for folder in (scenes_dir, contacts_dir, views_dir):
            if folder.is_dir():
                for p in folder.iterdir():
                    if p.suffix in (".h5", ".npz"):
                        p.unlink()
    scenes_dir.mkdir(exist_ok=True)
    contacts_dir.mkdir(exist_ok=True)
    if options.view_files:
        views_dir.mkdir(exist_ok=True)
    entries: dict[str, dict] = dict(old.get("scenes", {})) if old else {}
    todo = [i for i in range(options.count)
            if not (scenes_dir / f"{scene_name(i)}.h5").is_file()]
    skipped = options.count - len(todo)
    job = _Job(tuple(specs), grasp_files, options, str(scenes_dir), str(contacts_dir),
               str(root.absolute()), str(views_dir))
    totals = {"objects": 0, "grasps": 0, "failed": 0}
    removed = dict.fromkeys(REASONS, 0)
    unplaceable: set[str] = set(old.get("unplaceable", [])) if old else set()
    last_write = [0.0]

    def write_manifest(force: bool) -> None:
        now = time.monotonic()
        if not force and now - last_write[0] < 2.0:
            return
        last_write[0] = now
        done = sum(1 for e in entries.values() if e.get("status") == "done")
        manifest = {"format": "meshgrasp-scenes/1", "meshgrasp_version": __version__,
                    "params": params, "count": options.count, "done": done,
                    "unplaceable": sorted(unplaceable),
                    "scenes": {k: entries[k] for k in sorted(entries)}}
        write_bytes(manifest_path, (json_dumps(manifest, indent=1) + "\n").encode(),
                    fsync=False)

    write_manifest(force=True)  # before any work: an unwritable folder or a full disk
    bar = _progress_bar(options.count, skipped, options.progress)

    def on_result(index: int, outcome: Any) -> None:
        name = scene_name(index)
        if isinstance(outcome, executors.TaskFailure):
            totals["failed"] += 1
            entries[name] = {"status": outcome.status, "error": outcome.message}
            with open(out / "failures.jsonl", "a", encoding="utf-8") as fh:
                fh.write(json_dumps({"scene": name, "status": outcome.status,
                                     "error_type": outcome.error_type,
                                     "message": outcome.message}) + "\n")
        else:
            entries[name] = {"status": "done", "objects": outcome["objects"],
                             "grasps": outcome["grasps"], "removed": outcome["removed"]}
            totals["objects"] += outcome["objects"]
            totals["grasps"] += outcome["grasps"]
            for reason, n in outcome["removed"].items():
                removed[reason] += n
            unplaceable.update(outcome["unplaceable"])
        if bar is not None:
            bar.update(1)
        write_manifest(force=False)

    try:
        if todo:
            executors.run_tasks(todo, functools.partial(_run_scene, job), on_result=on_result,
                                executor=options.executor, workers=options.workers,
                                scheduler=options.scheduler, timeout=options.timeout)
    finally:
        if bar is not None:
            bar.close()
        write_manifest(force=True)
    done = sum(1 for i in range(options.count)
               if (scenes_dir / f"{scene_name(i)}.h5").is_file())
    for key in sorted(unplaceable):
        logger.warning("object %s has no stable placement: it is left out of the scenes",
                       key)
    return SceneSummary(out_dir=out, scenes=options.count, done=done, skipped=skipped,
                        failed=totals["failed"], objects=totals["objects"],
                        grasps=totals["grasps"], removed=removed,
                        unplaceable=tuple(sorted(unplaceable)),
                        seconds=time.monotonic() - started)


def _progress_bar(total: int, done: int, enabled: bool) -> Any:
    """A tqdm bar on stderr: scenes done of ``total``, scenes per second, ETA."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="scene", file=sys.stderr, desc="scenes",
                dynamic_ncols=True, leave=True, mininterval=0.5)
