"""``meshgrasp simulate``: physics labels (MuJoCo) for existing grasp files, resumable."""

from __future__ import annotations

import argparse
import sys

from meshgrasp.commands import _options

HELP = "simulate grasps in MuJoCo and add held/slipped labels to grasp files"

DESCRIPTION = """\
Simulate every grasp of a dataset folder (its finished objects), of a folder of grasp
files (every .h5 under it) or of one grasp file in MuJoCo
(pip install 'meshgrasp[physics]') and add the labels to each file, beside the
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
+-z of the object), acronym (ACRONYM's FleX trial as its paper describes it: no gravity, a
shake along the approach and about the closing axis, held while both fingers touch; on
ACRONYM's files with their own mass and friction).

Examples:
  meshgrasp generate assets/ --out data/ --count 50
  meshgrasp simulate data/ --workers 2
  meshgrasp simulate data/grasps/mug.h5 --protocol six-directions
  meshgrasp simulate data/ --trials 5                      # soft labels over 5 draws
  meshgrasp simulate acronym/grasps/ --mesh-root acronym/    # ACRONYM's files
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``simulate`` and its options."""
    p = subparsers.add_parser("simulate", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", metavar="DATASET_OR_GRASPFILE",
                   help="a dataset folder (from generate) or one grasp file (.h5)")
    _options.add(p, "--protocol")
    p.add_argument("--trials", type=int, default=1, metavar="K",
                   help="trials per grasp, each with its own pose noise, 1 to 100 (default: "
                   "1); the label is the first, physics_held_fraction the share that held")
    p.add_argument("--also", default=None, metavar="PROTOCOLS",
                   help="other protocols (comma-separated) run --trials times each too: they "
                   "count in physics_held_fraction, not in the label")
    _options.add(p, "--workers", "--seed")
    p.add_argument("--mass", type=float, default=None, metavar="KG",
                   help="object mass in kg (default: the mass the object's URDF or MJCF "
                        "file states, or an ACRONYM file's object/mass, else 0.2)")
    p.add_argument("--force-limit", type=float, default=None, metavar="N",
                   help="squeezing force per finger in N (default: the gripper's own "
                        "force_limit: 70 for panda (the Franka hand), 235 for robotiq-2f85, 125 "
                        "for robotiq-2f140; else 70)")
    _options.add(p, "--mesh-root")
    p.add_argument("--overwrite", action="store_true",
                   help="simulate again even where labels with the same settings exist")
    collision = p.add_mutually_exclusive_group()
    collision.add_argument("--decompose", action="store_true",
                           help="simulate non-convex objects as their convex parts (the "
                           "file's CoACD parts, else CoACD's, cached): the default")
    _options.add(collision, "--hull")
    return p


def run(args: argparse.Namespace) -> int:
    """Label the files and print a summary; 0 when every file succeeded, else 1."""
    from meshgrasp.dataset import simulate_dataset

    def report(failure: dict) -> None:
        print(f"{failure['key']}: {failure['status']}: {failure['error_type']}: "
              f"{failure['message']}", file=sys.stderr)

    s = simulate_dataset(args.source, protocol=args.protocol, trials=args.trials,
                         also=args.also, workers=args.workers, seed=args.seed,
                         mass=args.mass, force_limit=args.force_limit,
                         mesh_root=args.mesh_root, overwrite=bool(args.overwrite),
                         hull=bool(args.hull), on_failure=report)
    rate = f"{s.rate:.1f} grasps/s" if s.rate is not None else "-"
    print(f"files: {len(s.labelled)} simulated, {len(s.skipped)} skipped, "
          f"{len(s.failures)} failed; grasps: {s.grasps}, held: {s.held} "
          f"({100 * s.held / max(s.grasps, 1):.0f}%); protocol {s.protocol}; {rate}")
    return 0 if s.ok else 1
