"""``meshgrasp view``: look at an object's grasps in the rerun viewer (live or saved)."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path
from typing import Any, NamedTuple

from meshgrasp.commands import _options
from meshgrasp.dataset.objectsets import MESH_SUFFIXES, key_file_stem
from meshgrasp.mesh.description import DESCRIPTION_SUFFIXES

HELP = "look at grasps in rerun: a mesh (sampled now), a grasp file or a dataset folder"

DESCRIPTION = """\
Show an object and its grasps in the rerun viewer: the mesh, its centre of mass and axes;
each drawn grasp as a line fork in the gripper's own dimensions (stem, crossbar, two
fingers closed on its contacts), coloured by a metric over all the object's grasps
(--color-by; epsilon by default: viridis purple low to yellow high, red not force
closure), with a legend naming the metric, its range and what red means; and a `grasp`
timeline that steps through the grasps best first, drawing each one's fork, fingers,
contacts, inward normals and friction cones. A plot shows the scores along the timeline
and a panel summarises the parameters and counts.

SOURCE is one of
  a mesh file (.obj, .stl, .ply, ...)  grasps are sampled and scored first
                                       (--count, --friction, --seed, --gripper)
  a grasp file (.h5)                   written by `meshgrasp sample --out`
  a grasp archive (.npz)               written by `meshgrasp sample --out X.npz`; it
                                       stores no mesh path: give --mesh FILE
  a scene file (scenes/NNNNNN.h5)      written by `meshgrasp scene`: the table, the
                                       objects, the kept grasps (green: success, red:
                                       not), each camera's frustum, depth, segmentation
                                       and point cloud (--mesh-root DIR: its meshes
                                       under DIR, not where the scene file says)
  a dataset folder                     written by `meshgrasp generate`: every object on
                                       an `object` timeline (--rrd ALL.rrd), a contact
                                       sheet (--sheet SHEET.png), or one object
                                       (--object NAME)

Where the recording goes:
  --rrd FILE.rrd       write a file; open it later with `rerun FILE.rrd`
  --spawn              start a viewer window (needs a display)
  --connect URL        stream to a running viewer (start one with `rerun`; its URL is
                       rerun+http://127.0.0.1:9876/proxy by default)
With none of these, a viewer is spawned when there is a display; otherwise the
recording is saved to SOURCE_STEM.rrd in the current folder, and the path is printed.

Examples:
  meshgrasp view assets/mug.obj --rrd mug.rrd && rerun mug.rrd
  meshgrasp view mug_grasps.h5 --max-grasps 20 --best --spawn
  meshgrasp view mug_grasps.h5 --color-by physics_held --rrd mug.rrd
  meshgrasp view data/ --rrd all.rrd          # every object, on the object timeline
  meshgrasp view data/ --sheet sheet.png       # a contact sheet, headless
  meshgrasp view data/ --object mug --connect rerun+http://127.0.0.1:9876/proxy
"""

class _Loaded(NamedTuple):
    """One object's grasps, ready to log."""

    obj: Any
    grasps: Any
    gripper: Any
    summary: dict[str, Any]
    friction: float | None
    scale: Any  # the --color-by scale (a grasp file's made before its mesh is read)


GRASP_FILE_SUFFIXES = {".h5", ".hdf5"}


class _NothingLogged(Exception):
    """No object of a dataset could be read: leaving the recording's block by it writes
    no file."""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``view`` and its options."""
    p = subparsers.add_parser("view", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", type=Path, metavar="SOURCE",
                   help="mesh file, grasp file (.h5) or archive (.npz), scene file "
                        "(scenes/NNNNNN.h5) or dataset folder")
    out = p.add_mutually_exclusive_group()
    _options.add(out, "--rrd", dest="save")
    out.add_argument("--spawn", action="store_true", help="open a viewer window")
    out.add_argument("--connect", metavar="URL", default=None,
                     help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--max-grasps", default="50", metavar="DRAWN",
                   help="draw DRAWN grasps together (default 50; 'all' for every grasp, "
                        "0 for none): "
                        "spread over the whole ranking (best, worst and between, failures "
                        "included) unless --best; the grasp timeline has every grasp")
    p.add_argument("--best", action="store_true",
                   help="draw the best DRAWN grasps instead of a spread over the ranking")
    p.add_argument("--color-by", default="epsilon", metavar="METRIC",
                   help="colour grasps by epsilon (default), force_closure, physics (the "
                        "simulation's label) or any column stored under "
                        "grasps/qualities of the grasp file (physics_drift, "
                        "robust_epsilon, ...)")
    p.add_argument("--sheet", type=Path, default=None, metavar="FILE.png",
                   help="dataset folder: render a contact sheet (a grid of objects with "
                        "their forks) to this PNG instead of a recording")
    p.add_argument("--object", default=None, metavar="NAME",
                   help="dataset folder: the object to show (its key, file stem or "
                        "object name)")
    _options.add(p, "--mesh", "--mesh-root")
    p.add_argument("--replay", type=int, default=None, metavar="INDEX",
                   help="also simulate grasp INDEX in MuJoCo (shake protocol) and log the "
                   "trial on the sim_time timeline (pip install 'meshgrasp[physics]'); a "
                   "non-convex object collides as its convex parts, as in simulate")
    _options.add(p, "--hull")
    sampling = p.add_argument_group("sampling (when SOURCE is a mesh)")
    _options.add(sampling, "--count", "--friction", "--seed", "--scale", "--gripper")
    return p


def _max_grasps(text: str | int | None) -> int | None:
    """--max-grasps: a count (0: none drawn together, only the step-through), or 'all'
    (None, as in the library: the one way to say all)."""
    from meshgrasp._checks import check_int

    if text is None or (isinstance(text, str) and text.strip().lower() == "all"):
        return None
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"max_grasps must be a count or 'all', got {text!r}") from None
    return check_int("max_grasps", value, minimum=0)


def _check_can_spawn_or_none(spawn: bool) -> str | None:
    """An error message when --spawn cannot work here, before any slow work."""
    if not spawn:
        return None
    from meshgrasp import viz

    try:
        viz.check_can_spawn()
    except viz.ViewerUnavailableError as exc:
        return str(exc)
    return None


def _from_mesh(args: argparse.Namespace) -> _Loaded:
    from meshgrasp.gripper.parallel_jaw import gripper_from_spec
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    friction = 0.5 if args.friction is None else args.friction
    gripper = gripper_from_spec(args.gripper)  # before the mesh is read
    obj = load_object(args.source, scale=args.scale)
    grasps, stats = sample_antipodal_grasps(obj, gripper, args.count, friction=friction,
                                            rng=args.seed, return_stats=True)
    summary = {"sampled now": f"count={args.count} seed={args.seed}",
               "candidates tried": stats.candidates,
               "collision free": stats.collision_free,
               "sampling seconds": round(stats.seconds.get("total", float("nan")), 3)}
    return _Loaded(obj, grasps, gripper, summary, friction, _scale(args, grasps))


def _scale(args: argparse.Namespace, grasps: Any, metrics: Any = None,
           sources: Any = None) -> Any:
    """The ``--color-by`` scale of ``grasps`` (its metric checked against ``metrics``)."""
    from meshgrasp.viz.scales import color_scale

    return color_scale(args.color_by, epsilon=grasps.epsilon,
                       force_closure=grasps.force_closure, metrics=metrics, sources=sources)


def _from_grasp_file(path: Path, args: argparse.Namespace) -> _Loaded:
    from meshgrasp.dataset import resolve_mesh
    from meshgrasp.formats.graspfile import read_grasp_file, read_qualities
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.viz.datasets import gripper_of

    gf = read_grasp_file(path)
    # --color-by against the file's columns before its mesh is read (or --replay run)
    scale = _scale(args, gf.grasps, *read_qualities(path))
    info = gf.object_info
    mesh = args.mesh if args.mesh is not None else resolve_mesh(
        info.get("file", ""), path, mesh_root=args.mesh_root)
    obj = load_object(mesh, scale=float(info.get("scale", 1.0)),
                      name=info.get("name") or None)
    gripper = gripper_of(gf.gripper)
    friction = args.friction
    if friction is None:
        friction = info.get("friction", gf.params.get("friction"))
    summary: dict[str, Any] = {"grasp file": str(path)}
    summary.update({f"param {k}": v for k, v in sorted(gf.params.items())
                    if isinstance(v, int | float | str | bool)})
    return _Loaded(obj, gf.grasps, gripper, summary, friction, scale)


def _from_npz(path: Path, args: argparse.Namespace) -> _Loaded:
    from meshgrasp.formats.graspnpz import read_grasp_npz
    from meshgrasp.mesh.objects import load_object

    if args.mesh is None:
        raise ValueError(f"source: {path} (.npz) stores no mesh path; give the object's mesh "
                         "with --mesh FILE")
    grasps, gripper, params = read_grasp_npz(path, name="source")
    obj = load_object(args.mesh, scale=float(params.get("scale", 1.0)))
    friction = args.friction if args.friction is not None else params.get("friction")
    summary: dict[str, Any] = {"grasp archive": str(path)}
    summary.update({f"param {k}": v for k, v in sorted(params.items())
                    if isinstance(v, int | float | str | bool)})
    return _Loaded(obj, grasps, gripper, summary, friction, _scale(args, grasps))


def _dataset_grasp_file(folder: Path, name: str) -> Path:
    """The grasp file of the object ``name`` of a dataset folder (its key, file stem or
    stored object name)."""
    from meshgrasp.dataset import list_grasp_files
    from meshgrasp.formats.graspfile import read_grasp_file

    entries = list_grasp_files(folder)
    if not entries:
        from meshgrasp.viz.datasets import no_objects_error

        raise no_objects_error(folder)
    stem = key_file_stem(name)
    for key, f in entries:
        if name in (key, f.stem) or f.stem in (stem, f"{stem}_grasps"):
            return f
    for _, f in entries:  # slower: the name stored in the file
        try:
            stored = read_grasp_file(f).object_info.get("name")
        except ValueError:  # a damaged file is not the one asked for
            continue
        if stored == name:
            return f
    unfinished = _unfinished(folder, name)
    if unfinished is not None:
        raise ValueError(f"object: {name!r} of {folder} has no grasp file: {unfinished}")
    keys = ", ".join(k for k, _ in entries[:10])
    raise ValueError(f"object: no object named {name!r} in {folder} (have: {keys}"
                     f"{', ...' if len(entries) > 10 else ''})")


# How a manifest's status of an object without a grasp file reads (meshgrasp.dataset).
_UNFINISHED = {"failed": "it failed", "timeout": "it timed out",
               "crashed": "it crashed its worker"}


def _unfinished(folder: Path, name: str) -> str | None:
    """Why the object ``name`` of the dataset ``folder`` has no grasp file, as its manifest
    records it (failed, timed out, crashed its worker, not done yet), or None when the
    manifest names no such object."""
    from meshgrasp.dataset.folder import finished_files

    try:
        manifest, _ = finished_files(folder)
    except (FileNotFoundError, ValueError):  # a folder of grasp files; a damaged manifest
        return None
    stem = key_file_stem(name)
    for entry in manifest["objects"]:
        if name in (entry["key"], Path(entry.get("file", "")).stem) \
                or key_file_stem(entry["key"]) == stem:
            status = str(entry.get("status", ""))
            said = _UNFINISHED.get(status, f"it is not finished (status {status or 'none'})")
            why = (f" ({entry['error_type']}: {entry['message']})"
                   if entry.get("message") and entry.get("error_type") else "")
            return (f"{said}{why}; see {folder / 'failures.jsonl'}, and run meshgrasp "
                    "generate again on the folder to retry it")
    return None


def _load(args: argparse.Namespace) -> _Loaded:
    source: Path = args.source
    if source.is_dir():
        return _from_grasp_file(_dataset_grasp_file(source, args.object), args)
    suffix = source.suffix.lower()
    if suffix in GRASP_FILE_SUFFIXES:
        return _from_grasp_file(source, args)
    if suffix == ".npz":
        return _from_npz(source, args)
    objects = sorted(set(MESH_SUFFIXES) | set(DESCRIPTION_SUFFIXES))
    if suffix in objects:  # a mesh, or a URDF / MJCF object (meshgrasp.mesh.description)
        return _from_mesh(args)
    raise ValueError(f"source: {source} is neither a mesh ({', '.join(objects)})"
                     ", a grasp file (.h5, .npz) nor a dataset folder")


def _validate(args: argparse.Namespace) -> None:
    """Refuse bad options before any slow work, in the library's words (the parameter and
    the value: the sampler and the loader say the same)."""
    from meshgrasp._checks import check_folder, check_int, check_positive

    args.max_grasps = _max_grasps(args.max_grasps)
    if not args.source.exists():
        raise FileNotFoundError(f"source: no such file or folder: {args.source}")
    check_int("count", args.count, minimum=1)
    check_int("seed", args.seed, minimum=0)
    check_positive("scale", args.scale)
    suffix = args.source.suffix.lower()
    if not args.source.is_dir() and (suffix == ".npz" or suffix in MESH_SUFFIXES
                                     or suffix in DESCRIPTION_SUFFIXES):
        from meshgrasp.viz.scales import color_column

        color_column(args.color_by)  # a mesh or .npz stores no per-grasp columns
    if args.friction is not None:  # sampling and the drawn cones need friction > 0
        check_positive("friction", args.friction)
    if args.connect is not None:
        from meshgrasp import viz

        viz.check_connect_url(args.connect)
    if args.save is not None and args.save.suffix != ".rrd":
        raise ValueError(f"save must name an .rrd file, got {str(args.save)!r}")
    if args.save is not None:
        from meshgrasp.outputs import check_output_file

        check_output_file("save", args.save)
    if args.mesh is not None and args.source.is_dir() and args.object is None:
        raise ValueError("mesh: --mesh is one object's mesh; for a whole dataset give the "
                         "folder its object paths are relative to with --mesh-root DIR, or "
                         "pick one object with --object NAME")
    if args.mesh_root is not None:
        check_folder("mesh_root", args.mesh_root)
    if args.replay is not None and args.source.is_dir() and args.object is None:
        raise ValueError("replay: a grasp index is of one object; give --object NAME")
    if args.hull and args.replay is None:
        raise ValueError("hull: --hull is about the simulation: give --replay INDEX too")
    if args.sheet is not None:
        if not args.source.is_dir() or args.object is not None:
            raise ValueError("sheet: a contact sheet is of a whole dataset folder (no "
                             "--object)")
        if args.sheet.suffix.lower() != ".png":
            raise ValueError(f"sheet must name a .png file, got {str(args.sheet)!r}")
        if args.save or args.spawn or args.connect:
            raise ValueError("sheet: give --sheet alone (it writes a PNG, not a recording)")
        from meshgrasp.outputs import check_output_file

        check_output_file("sheet", args.sheet)


def _fresh_path(path: Path) -> Path:
    """``path``, or ``STEM-2.rrd``, ``STEM-3.rrd``, ... if it exists: a recording saved
    without --rrd never replaces an earlier one."""
    n = 2
    fresh = path
    while fresh.exists():
        fresh = path.with_name(f"{path.stem}-{n}{path.suffix}")
        n += 1
    return fresh


def _replay(args: argparse.Namespace, loaded: _Loaded) -> tuple[Any, Any]:
    """Simulate grasp ``--replay`` in MuJoCo, before any recording is open: an error of
    the simulation is its own, not the viewer's."""
    from meshgrasp.physics.simulate import replay_grasp

    grasps = loaded.grasps
    if not -len(grasps) <= args.replay < len(grasps):
        raise ValueError(f"--replay: grasp index {args.replay} is out of range for "
                         f"{len(grasps)} grasps")
    friction = 0.5 if loaded.friction is None else loaded.friction
    return replay_grasp(loaded.obj, loaded.gripper, grasps.poses[args.replay],
                        friction=friction, decompose=not args.hull,
                        decompose_options=_replay_decompose_options(args) or None)


def _replay_decompose_options(args: argparse.Namespace) -> dict[str, Any]:
    """The CoACD options ``simulate`` would use on the replayed object: those its grasp
    file was generated with (when decomposed), else the defaults; the same parts, from
    the same cache, so the replay collides with what the labels were made with."""
    source: Path = args.source
    if source.is_dir():
        source = _dataset_grasp_file(source, args.object)
    elif source.suffix.lower() not in GRASP_FILE_SUFFIXES:  # a mesh or an .npz
        return {}
    from meshgrasp.dataset.physics_labels import physics_decompose_options
    from meshgrasp.formats.graspfile import read_params

    return physics_decompose_options(read_params(source)[0])


def _log_physics(args: argparse.Namespace, loaded: _Loaded, replayed: tuple[Any, Any],
                 rec: Any) -> None:
    """Log the replayed trial; colour the crowd by stored physics labels."""
    from meshgrasp.viz.physics_replay import log_physics_labels, log_trial

    result, trajectory = replayed
    grasps = loaded.grasps
    log_trial(loaded.obj, loaded.gripper, trajectory, result, recording=rec)
    if args.source.suffix == ".h5":
        from meshgrasp.dataset.physics_labels import read_physics_labels

        stored = read_physics_labels(args.source)
        if stored is not None and len(stored[0]) == len(grasps):
            log_physics_labels(grasps, stored[0], recording=rec)


def _sheet(args: argparse.Namespace) -> int:
    from meshgrasp.viz.sheet import contact_sheet

    args.sheet.parent.mkdir(parents=True, exist_ok=True)  # checked writable above
    result = contact_sheet(args.source, args.sheet, max_grasps=args.max_grasps,
                           best=args.best, color_by=args.color_by, mesh_root=args.mesh_root)
    for key, error in result["skipped"]:
        print(f"meshgrasp view: skipped {key}: {error}", file=sys.stderr)
    print(f"saved a contact sheet of {result['objects']} objects to {args.sheet}")
    return 0


def _shown(path: Path) -> str:
    return os.path.relpath(path) if not Path(path).is_absolute() else str(path)


def run(args: argparse.Namespace) -> int:
    """Load or sample the grasps, log them to rerun, and report where they went."""
    from meshgrasp import viz

    _options.fill_fallbacks(args, "scale")  # only a mesh SOURCE takes it: it records none
    _validate(args)
    if args.sheet is not None:
        return _sheet(args)
    whole = args.source.is_dir() and args.object is None
    save, spawn, connect = args.save, args.spawn, args.connect
    kept = None  # an earlier recording at the default path, left as it is
    if save is None and not spawn and connect is None:
        if viz.has_display():
            spawn = True
        else:
            wanted = Path.cwd() / f"{args.source.resolve().stem}.rrd"
            save = _fresh_path(wanted)
            if save != wanted:
                kept = wanted
    problem = _check_can_spawn_or_none(spawn)
    if problem is not None:  # before sampling: fail fast, never hang
        print(f"meshgrasp view: {problem}", file=sys.stderr)
        return 1

    scene_file = (not args.source.is_dir() and args.source.suffix.lower()
                  in GRASP_FILE_SUFFIXES and viz.scene_view.is_scene_file(args.source))
    if scene_file and args.replay is not None:
        print("meshgrasp view: --replay takes a grasp file, a mesh or a dataset object, "
              "not a scene file", file=sys.stderr)
        return 1
    loaded = None if whole or scene_file else _load(args)
    replayed = None
    if loaded is not None and args.replay is not None:
        try:
            replayed = _replay(args, loaded)
        except RuntimeError as exc:  # MuJoCo's own errors: no recording is opened
            print(f"meshgrasp view: --replay: the simulation of grasp {args.replay} "
                  f"failed: {exc}", file=sys.stderr)
            return 1
    # The colour scale came with the grasps, before any recording is open (a mesh's or
    # .npz's metric was checked in _validate); a dataset's objects are read, and checked,
    # one by one.
    scale = None if loaded is None else loaded.scale
    if save is not None:
        Path(save).parent.mkdir(parents=True, exist_ok=True)  # checked writable above
    try:
        recording = viz.open_recording(save=save, spawn=spawn, connect=connect)
    except viz.ViewerUnavailableError as exc:
        print(f"meshgrasp view: {exc}", file=sys.stderr)
        return 1
    except RuntimeError as exc:  # rerun's own errors (a bad URL, a failed spawn)
        print(f"meshgrasp view: could not open the recording: {exc}", file=sys.stderr)
        return 1
    try:
        # A viewer that cannot be reached shows up at the end of the block (its flush):
        # say so instead of losing data.
        with recording as rec:
            if scene_file:
                counts = viz.scene_view.log_scene_file(args.source, mesh_root=args.mesh_root,
                                                       recording=rec)
            elif loaded is None:
                from meshgrasp.viz.datasets import log_dataset

                result = log_dataset(args.source, max_grasps=args.max_grasps,
                                     best=args.best, color_by=args.color_by, recording=rec,
                                     mesh_root=args.mesh_root)
                if result["objects"] == 0:
                    raise _NothingLogged  # the block raised: no recording file is written
            else:
                assert scale is not None  # computed above for every loaded object
                viz.log_grasp_scene(loaded.obj, loaded.grasps, loaded.gripper,
                                    summary=loaded.summary, friction=loaded.friction,
                                    max_grasps=args.max_grasps, best=args.best,
                                    color_by=scale, recording=rec,
                                    trial=None if replayed is None else
                                    f"replayed trial ({replayed[0].protocol})")
                if replayed is not None:
                    _log_physics(args, loaded, replayed, rec)
    except _NothingLogged:
        for key, error in result["skipped"]:
            print(f"meshgrasp view: skipped {key}: {error}", file=sys.stderr)
        print(f"meshgrasp view: none of the {len(result['skipped'])} objects of "
              f"{args.source} could be read (see above)", file=sys.stderr)
        return 1
    except RuntimeError as exc:
        print(f"meshgrasp view: the recording did not reach the viewer: {exc}",
              file=sys.stderr)
        return 1
    if scene_file:
        what = (f"scene {args.source.stem}: {counts['objects']} objects, "
                f"{counts['grasps']} grasps, {counts['views']} views")
    elif loaded is None:
        for key, error in result["skipped"]:
            print(f"meshgrasp view: skipped {key}: {error}", file=sys.stderr)
        what = (f"{result['objects']} objects of {args.source} on the object timeline "
                f"({result['seconds_per_object'] * 1e3:.1f} ms per object)")
    else:
        n = len(loaded.grasps)
        drawn = n if args.max_grasps is None else min(args.max_grasps, n)
        what = f"{loaded.obj.name}: {n} grasps ({drawn} drawn together)"
    if save is not None:
        note = f" ({kept.name} exists and was kept)" if kept is not None else ""
        print(f"saved {what} to {_shown(save)}{note}\n"
              f"open it with: rerun {shlex.quote(_shown(save))}")
    elif spawn:
        print(f"sent {what} to a new viewer window")
    else:
        print(f"sent {what} to the viewer at {connect}")
    return 0
