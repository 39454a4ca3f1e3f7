"""``meshgrasp view``: look at an object's grasps in the rerun viewer (live or saved)."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path
from typing import Any

from meshgrasp.commands.sample import DEFAULT_COUNT

HELP = "look at grasps in rerun: a mesh (sampled now), a grasp file or a dataset folder"

DESCRIPTION = """\
Show an object and its grasps in the rerun viewer: the mesh, its centre of mass and axes;
at every drawn grasp the outlines of the gripper's fingers (closed to the grasp's width)
and its contact axis, a line through its two contacts, coloured by epsilon (viridis:
purple low, yellow high; red: not force closure); and a `grasp` timeline that steps
through the grasps best first, drawing each one's gripper with its contacts, inward
normals and friction cones. A plot shows epsilon along the timeline and a panel
summarises the parameters and counts.

SOURCE is one of
  a mesh file (.obj, .stl, .ply, ...)  grasps are sampled and scored first
                                       (--count, --friction, --seed, --gripper)
  a grasp file (.h5)                   written by `meshgrasp sample --out`
  a grasp archive (.npz)               written by `meshgrasp sample --out X.npz`; it
                                       stores no mesh path: give --mesh FILE
  a dataset folder                     written by `meshgrasp generate`; the object
                                       named by --object (default: the first, named
                                       in the output)

Where the recording goes:
  --save FILE.rrd      write a file; open it later with `rerun FILE.rrd`
  --spawn              start a viewer window (needs a display)
  --connect URL        stream to a running viewer (start one with `rerun`; its URL is
                       rerun+http://127.0.0.1:9876/proxy by default)
With none of these, a viewer is spawned when there is a display; otherwise the
recording is saved to SOURCE_STEM.rrd in the current folder, and the path is printed.

Examples:
  meshgrasp view assets/mug.obj --save mug.rrd && rerun mug.rrd
  meshgrasp view mug_grasps.h5 --max-grasps 20 --spawn
  meshgrasp view data/ --object mug --connect rerun+http://127.0.0.1:9876/proxy
"""

MESH_SUFFIXES = {".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".dae", ".3mf"}
GRASP_FILE_SUFFIXES = {".h5", ".hdf5"}


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``view`` and its options."""
    p = subparsers.add_parser("view", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", type=Path, metavar="SOURCE",
                   help="mesh file, grasp file (.h5) or dataset folder")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--save", type=Path, metavar="FILE.rrd", default=None,
                     help="write the recording to this file")
    out.add_argument("--spawn", action="store_true", help="open a viewer window")
    out.add_argument("--connect", metavar="URL", default=None,
                     help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--max-grasps", type=int, default=50, metavar="DRAWN",
                   help="draw the best DRAWN grasps together (default 50; 0 for all); the "
                        "grasp timeline steps through every grasp")
    p.add_argument("--object", default=None, metavar="NAME",
                   help="dataset folder: the object to show (its key, file stem or "
                        "object name)")
    p.add_argument("--mesh", type=Path, default=None, metavar="FILE",
                   help="grasp file or dataset: the object's mesh, when the stored path "
                        "does not resolve here")
    p.add_argument("--replay", type=int, default=None, metavar="INDEX",
                   help="also simulate grasp INDEX in MuJoCo (shake protocol) and log the "
                   "trial on the sim_time timeline (pip install 'meshgrasp[physics]')")
    sampling = p.add_argument_group("sampling (when SOURCE is a mesh)")
    sampling.add_argument("--count", type=int, default=DEFAULT_COUNT, metavar="N",
                          help=f"grasps to sample (default {DEFAULT_COUNT}, as sample "
                               "--count and generate --grasps-per-object)")
    sampling.add_argument("--friction", type=float, default=None, metavar="MU",
                          help="Coulomb friction (default 0.5, or the file's); also sizes "
                               "the drawn friction cones")
    sampling.add_argument("--seed", type=int, default=0, metavar="SEED",
                          help="random seed (default 0)")
    sampling.add_argument("--scale", type=float, default=1.0, metavar="FACTOR",
                          help="mesh units to metres (default 1)")
    sampling.add_argument("--gripper", default=None, metavar="SPEC",
                          help="gripper preset (panda, robotiq-2f85), JSON object or JSON "
                               "file (default panda)")
    return p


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


def _from_mesh(args: argparse.Namespace) -> tuple[Any, Any, Any, dict[str, Any], float]:
    from meshgrasp.grippers import gripper_from_spec
    from meshgrasp.objects import load_object
    from meshgrasp.sampling import sample_antipodal_grasps

    friction = 0.5 if args.friction is None else args.friction
    obj = load_object(args.source, scale=args.scale)
    gripper = gripper_from_spec(args.gripper)
    grasps, stats = sample_antipodal_grasps(obj, gripper, args.count, friction=friction,
                                            rng=args.seed, return_stats=True)
    summary = {"sampled now": f"count={args.count} seed={args.seed}",
               "candidates tried": stats.candidates,
               "collision free": stats.collision_free,
               "sampling seconds": round(stats.seconds.get("total", float("nan")), 3)}
    return obj, grasps, gripper, summary, friction


def _resolve_mesh(stored: str, grasp_file: Path, override: Path | None) -> Path:
    if override is not None:
        return override
    from meshgrasp.dataset import mesh_roots

    candidates = []
    if stored:
        p = Path(stored)
        # a dataset's files name their mesh relative to its mesh root (DIR/grasps/KEY.h5)
        roots = mesh_roots(grasp_file.parent.parent)
        candidates += [r / p for r in roots]
        candidates += [p, grasp_file.parent / p, grasp_file.parent / p.name]
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(f"the object mesh of {grasp_file} ({stored or 'not stored'}) is "
                            "not found from here; pass it with --mesh FILE")


def _from_grasp_file(path: Path, args: argparse.Namespace
                     ) -> tuple[Any, Any, Any, dict[str, Any], float | None]:
    from meshgrasp.graspfile import read_grasp_file
    from meshgrasp.grippers import ParallelJawGripper
    from meshgrasp.objects import load_object

    gf = read_grasp_file(path)
    info = gf.object_info
    mesh = _resolve_mesh(info.get("file", ""), path, args.mesh)
    obj = load_object(mesh, scale=float(info.get("scale", 1.0)),
                      name=info.get("name") or None)
    geometry = gf.gripper.get("geometry") or {}
    gripper = None
    if gf.gripper.get("type") != "none":
        gripper = (ParallelJawGripper.from_dict(geometry) if geometry
                   else ParallelJawGripper(max_width=gf.gripper.get("max_width", 0.08),
                                           tcp_offset=gf.gripper.get("tcp_offset", 0.0)))
    friction = args.friction
    if friction is None:
        friction = info.get("friction", gf.params.get("friction"))
    summary: dict[str, Any] = {"grasp file": str(path)}
    summary.update({f"param {k}": v for k, v in sorted(gf.params.items())
                    if isinstance(v, int | float | str | bool)})
    return obj, gf.grasps, gripper, summary, friction


def _from_npz(path: Path, args: argparse.Namespace
              ) -> tuple[Any, Any, Any, dict[str, Any], float | None]:
    import dataclasses
    import json

    import numpy as np

    from meshgrasp.grasps import Grasps
    from meshgrasp.grippers import ParallelJawGripper
    from meshgrasp.objects import load_object

    if args.mesh is None:
        raise ValueError(f"source: {path} (.npz) stores no mesh path; give the object's mesh "
                         "with --mesh FILE")
    with np.load(path) as data:
        names = [f.name for f in dataclasses.fields(Grasps)]
        columns = {n: data[n] for n in names if n in data}
        # archives written before the base frame hold centred poses (offset 0)
        old = "tcp_offsets" not in columns and "poses" in columns
        if old:
            columns["tcp_offsets"] = np.zeros(len(columns["poses"]))
        missing = [n for n in names if n not in columns]
        if missing:
            raise ValueError(f"source: {path} lacks the Grasps arrays {missing}")
        grasps = Grasps(**columns)
        gripper_json = str(data["gripper"]) if "gripper" in data else "{}"
        params = json.loads(str(data["params"])) if "params" in data else {}
    geometry = json.loads(gripper_json) or {}
    if old:
        geometry.setdefault("tcp_offset", 0.0)
    gripper = ParallelJawGripper.from_dict(geometry)
    obj = load_object(args.mesh, scale=float(params.get("scale", 1.0)))
    friction = args.friction if args.friction is not None else params.get("friction")
    summary: dict[str, Any] = {"grasp archive": str(path)}
    summary.update({f"param {k}": v for k, v in sorted(params.items())
                    if isinstance(v, int | float | str | bool)})
    return obj, grasps, gripper, summary, friction


def _dataset_grasp_file(folder: Path, name: str | None) -> Path:
    """The grasp file of one object in a dataset folder (the named one, or the first:
    then which one it is, and how to pick another, is printed)."""
    files = sorted(p for p in folder.rglob("*") if p.suffix.lower() in GRASP_FILE_SUFFIXES)
    if not files:
        raise ValueError(f"source: no grasp files (.h5) under the folder {folder}")
    if name is None:
        print(_first_object_note(folder, files))
        return files[0]
    stem = name.replace("/", "__")  # a dataset key names its file so
    for f in files:
        if f.stem in (name, stem) or f.stem.removesuffix("_grasps") == name:
            return f
    from meshgrasp.graspfile import read_grasp_file

    for f in files:  # slower: the name stored in the file
        if read_grasp_file(f).object_info.get("name") == name:
            return f
    stems = ", ".join(f.stem for f in files[:10])
    raise ValueError(f"object: no object named {name!r} in {folder} (have: {stems}"
                     f"{', ...' if len(files) > 10 else ''})")


def _first_object_note(folder: Path, files: list[Path]) -> str:
    """Which object of a dataset folder is shown without --object, and the others."""
    shown = files[0].stem
    if len(files) == 1:
        return f"showing object {shown}, the only one in {folder}"
    others = len(files) - 1
    return (f"showing object {shown}, the first of {len(files)} in {folder} ({others} "
            f"other{'s' if others > 1 else ''}: pick one with --object NAME, "
            f"e.g. --object {files[1].stem})")


def _load(args: argparse.Namespace) -> tuple[Any, Any, Any, dict[str, Any], float | None]:
    source: Path = args.source
    if not source.exists():
        raise FileNotFoundError(f"source: no such file or folder: {source}")
    if source.is_dir():
        return _from_grasp_file(_dataset_grasp_file(source, args.object), args)
    suffix = source.suffix.lower()
    if suffix in GRASP_FILE_SUFFIXES:
        return _from_grasp_file(source, args)
    if suffix == ".npz":
        return _from_npz(source, args)
    if suffix in MESH_SUFFIXES:
        return _from_mesh(args)
    raise ValueError(f"source: {source} is neither a mesh ({', '.join(sorted(MESH_SUFFIXES))})"
                     ", a grasp file (.h5, .npz) nor a dataset folder")


def _validate(args: argparse.Namespace) -> None:
    """Refuse bad options before any slow work, in the library's words (the parameter and
    the value: the sampler and the loader say the same)."""
    from meshgrasp._checks import check_int, check_positive

    check_int("max_grasps", args.max_grasps, minimum=0)
    check_int("count", args.count, minimum=1)
    check_int("seed", args.seed, minimum=0)
    check_positive("scale", args.scale)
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


def _fresh_path(path: Path) -> Path:
    """``path``, or ``STEM-2.rrd``, ``STEM-3.rrd``, ... if it exists: a recording saved
    without --save never replaces an earlier one."""
    n = 2
    fresh = path
    while fresh.exists():
        fresh = path.with_name(f"{path.stem}-{n}{path.suffix}")
        n += 1
    return fresh


def _log_physics(args: argparse.Namespace, obj: Any, grasps: Any, gripper: Any,
                 friction: float, rec: Any) -> None:
    """Replay grasp ``--replay`` in MuJoCo; colour the crowd by stored physics labels."""
    from meshgrasp.physics import replay_grasp
    from meshgrasp.physics_viz import log_physics_labels, log_trial

    if not -len(grasps) <= args.replay < len(grasps):
        raise ValueError(f"--replay: grasp index {args.replay} is out of range for "
                         f"{len(grasps)} grasps")
    result, trajectory = replay_grasp(obj, gripper, grasps.poses[args.replay],
                                      friction=friction)
    log_trial(obj, gripper, trajectory, result, recording=rec)
    if args.source.suffix == ".h5":
        from meshgrasp.physics_labels import read_physics_labels

        stored = read_physics_labels(args.source)
        if stored is not None and len(stored[0]) == len(grasps):
            log_physics_labels(grasps, stored[0], recording=rec)


def run(args: argparse.Namespace) -> int:
    """Load or sample the grasps, log them to rerun, and report where they went."""
    from meshgrasp import viz

    _validate(args)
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

    obj, grasps, gripper, summary, friction = _load(args)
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
            viz.log_grasp_scene(obj, grasps, gripper, summary=summary, friction=friction,
                                max_grasps=args.max_grasps or None, recording=rec)
            if args.replay is not None:
                _log_physics(args, obj, grasps, gripper, friction, rec)
    except RuntimeError as exc:
        print(f"meshgrasp view: the recording did not reach the viewer: {exc}",
              file=sys.stderr)
        return 1
    drawn = len(grasps) if not args.max_grasps else min(args.max_grasps, len(grasps))
    what = f"{obj.name}: {len(grasps)} grasps ({drawn} drawn together)"
    if save is not None:
        shown_path = os.path.relpath(save) if not Path(save).is_absolute() else str(save)
        note = f" ({kept.name} exists and was kept)" if kept is not None else ""
        print(f"saved {what} to {shown_path}{note}\n"
              f"open it with: rerun {shlex.quote(shown_path)}")
    elif spawn:
        print(f"sent {what} to a new viewer window")
    else:
        print(f"sent {what} to the viewer at {connect}")
    return 0
