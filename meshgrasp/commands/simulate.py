"""``meshgrasp simulate``: physics labels (MuJoCo) for existing grasp files, resumable."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
from typing import Any

HELP = "simulate grasps in MuJoCo and add held/slipped labels to grasp files"

DESCRIPTION = """\
Simulate every grasp of a dataset folder (DIR/grasps/**/*.h5) or of one grasp file in
MuJoCo (pip install 'meshgrasp[physics]') and add the labels to each file, beside the
analytic scores:

  grasps/qualities/physics_{held,held_fraction,drift,rotation,time_of_loss,contacts}
  grasps/qualities/flex/object_in_gripper   1 = held (where ACRONYM's loader reads it),
                                            attr source = "mujoco:<protocol>"; never
                                            over a label meshgrasp did not write

ACRONYM's own grasp files are labelled too (their object/file is found under
--mesh-root): their FleX labels under grasps/qualities/flex/ stay as they are, and
ACRONYM's loader goes on reading those; the MuJoCo labels are the physics_* columns.

A non-convex object is simulated as its convex parts: the CoACD parts the file was
generated with (generate --decompose), else CoACD's with the default options, cached
on disk (the first run on an object takes seconds). --hull simulates the convex hull
instead and warns with how much of it the mesh fills (a mug fills a quarter of it:
grasps into its cavity start inside the hull and fail).

--trials K runs K trials of each grasp, each with its own pose-noise draw: the label
(physics_held) is the first, whose draw is the one a single trial gets, and
physics_held_fraction the share of the K that held (a soft label for training; 0 or 1
with one trial). --also tug,six-directions runs those protocols as many times more,
counting in the fraction only, so it shows where the protocols disagree as well.
dataset load() and export --parquet read both.

Each file is rewritten atomically. Run the same command again to resume: files that
already hold labels made with the same settings are skipped. When the files belong to a
dataset folder, its manifest.json is then rewritten atomically too: object_in_gripper
names the labels' source ("mujoco:<protocol>", or "mixed" while some files hold other
labels), per object as well, with each object's num_held; the folder is locked against a
generate run meanwhile. A file that cannot be read (a corrupt .h5) or whose object
cannot be loaded or simulated is reported by name and the others go on; the exit status
is then 1.

Protocols (docs/physics.md): shake (ACRONYM: close, lift, shake), tug (GraspDataGen:
tugs along the hand's axes), six-directions (DexGraspBench: a push of m g along +-x, +-y,
+-z of the object).

Examples:
  meshgrasp generate assets/ --out data/ --grasps-per-object 50
  meshgrasp simulate data/ --workers 2
  meshgrasp simulate data/grasps/mug.h5 --protocol six-directions
  meshgrasp simulate data/ --trials 5                      # soft labels over 5 draws
  meshgrasp simulate acronym/grasps/ --mesh-root acronym/    # ACRONYM's files
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``simulate`` and its options."""
    from meshgrasp.physics_protocols import PROTOCOLS

    p = subparsers.add_parser("simulate", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", metavar="DATASET_OR_GRASPFILE",
                   help="a dataset folder (from generate) or one grasp file (.h5)")
    p.add_argument("--protocol", choices=PROTOCOLS, default="shake",
                   help="what happens after the fingers close (default: shake)")
    p.add_argument("--trials", type=int, default=1, metavar="K",
                   help="trials per grasp, each with its own pose noise, 1 to 100 (default: "
                   "1); the label is the first, physics_held_fraction the share that held")
    p.add_argument("--also", default=None, metavar="PROTOCOLS",
                   help="other protocols (comma-separated) run --trials times each too: they "
                   "count in physics_held_fraction, not in the label")
    p.add_argument("--workers", type=int, default=1, metavar="WORKERS",
                   help="worker processes, 1 to 256 (default: 1)")
    p.add_argument("--seed", type=int, default=0, metavar="SEED",
                   help="global seed of the pose noise (default: 0)")
    p.add_argument("--mass", type=float, default=None, metavar="KG",
                   help="object mass in kg (default: 0.2)")
    p.add_argument("--force-limit", type=float, default=None, metavar="N",
                   help="squeezing force per finger in N (default: 70, Franka hand)")
    p.add_argument("--mesh-root", default=None, metavar="DIR",
                   help="folder that relative object paths in the files are relative to")
    p.add_argument("--overwrite", action="store_true",
                   help="simulate again even where labels with the same settings exist")
    collision = p.add_mutually_exclusive_group()
    collision.add_argument("--decompose", action="store_true",
                           help="simulate non-convex objects as their convex parts (the "
                           "file's CoACD parts, else CoACD's, cached): the default")
    collision.add_argument("--hull", action="store_true",
                           help="simulate non-convex objects as their convex hull (warns "
                           "with how much of it each fills) instead of their convex parts")
    return p


@dataclasses.dataclass(frozen=True)
class _Task:
    path: str
    key: str
    options: dict


def _label(task: _Task) -> dict:
    """Label one file; failures are returned as values (a broken object never stops a run)."""
    import traceback

    from meshgrasp.physics_labels import label_grasp_file

    try:
        return {"key": task.key, **label_grasp_file(task.path, key=task.key, **task.options)}
    except Exception as exc:
        message = str(exc) or repr(exc)
        if task.path not in message:  # name the file (h5py's own errors name none)
            message = f"{task.path}: {message}"
        return {"key": task.key, "status": "failed", "error_type": type(exc).__name__,
                "message": message, "traceback": traceback.format_exc(limit=-3)}


def run(args: argparse.Namespace) -> int:
    """Label the files and print a summary; 0 when every file succeeded, else 1."""
    from meshgrasp import executors
    from meshgrasp._checks import check_int, check_positive
    from meshgrasp._dataset_folder import _folder_lock
    from meshgrasp.limits import MAX_WORKERS
    from meshgrasp.physics_labels import (
        check_also,
        check_trials,
        dataset_folder,
        update_manifest,
    )

    workers = check_int("workers", args.workers, minimum=1, maximum=MAX_WORKERS)
    seed = check_int("seed", args.seed, minimum=0)
    if args.mass is not None:
        check_positive("mass", args.mass, unit="kg")
    if args.force_limit is not None:
        check_positive("force_limit", args.force_limit, unit="N")
    from meshgrasp.physics_scene import import_mujoco

    import_mujoco()  # the install hint before any work
    from meshgrasp.dataset import list_grasp_files

    files = list_grasp_files(args.source)
    if not files:
        raise ValueError(f"source: no grasp files (.h5, .hdf5) under {args.source}")
    options = {"protocol": args.protocol, "seed": seed, "mass": args.mass,
               "force_limit": args.force_limit, "mesh_root": args.mesh_root,
               "overwrite": bool(args.overwrite), "hull": bool(args.hull),
               "trials": check_trials(args.trials),
               "also": check_also(args.also, args.protocol)}
    tasks = [_Task(str(path), key, options) for key, path in files]
    results: list[dict] = []

    def on_result(task: _Task, outcome: Any) -> None:
        if isinstance(outcome, executors.TaskFailure):
            outcome = {"key": task.key, "status": outcome.status,
                       "error_type": outcome.error_type,
                       "message": f"{task.path}: {outcome.message}"}
        results.append(outcome)
        if outcome["status"] not in ("done", "skipped"):
            print(f"{task.key}: {outcome['status']}: {outcome.get('error_type')}: "
                  f"{outcome.get('message')}", file=sys.stderr)

    executor = "serial" if workers == 1 else "process"
    folder = dataset_folder(args.source)
    with _folder_lock(folder, "simulate") if folder is not None else contextlib.nullcontext():
        executors.run_tasks(tasks, _label, on_result=on_result, executor=executor,
                            workers=workers)
        if folder is not None:
            update_manifest(folder)
    done = [r for r in results if r["status"] == "done"]
    skipped = [r for r in results if r["status"] == "skipped"]
    failed = [r for r in results if r["status"] not in ("done", "skipped")]
    grasps = sum(r["num_grasps"] for r in done + skipped)
    held = sum(r["num_held"] for r in done + skipped)
    seconds = sum(r["seconds"] for r in done)
    simulated = sum(r["num_grasps"] for r in done)
    rate = f"{simulated / seconds:.1f} grasps/s" if seconds > 0 else "-"
    print(f"files: {len(done)} simulated, {len(skipped)} skipped, {len(failed)} failed; "
          f"grasps: {grasps}, held: {held} ({100 * held / max(grasps, 1):.0f}%); "
          f"protocol {args.protocol}; {rate}")
    return 0 if not failed else 1
