"""``meshgrasp scene``: tabletop scenes with scene-valid grasps and camera views."""

from __future__ import annotations

import argparse
import pathlib

from meshgrasp.commands import _options

HELP = "make tabletop scenes: objects at rest on a table, scene-valid grasps, depth views"

RESUME_HINT = "run the same command again to resume (finished scenes are kept)"

DESCRIPTION = """\
Make --count scenes: each draws --objects-per-scene A..B objects from OBJECTS (mesh
files, folders, globs or manifests), places each in a stable resting pose at a random
position and yaw on a table (Contact-GraspNet's 1.0 x 1.2 x 0.6 m box, top at z = 0.3;
--support plane: the plane z = 0), none touching another; moves every object's grasps
to its placement and keeps those whose open gripper touches neither the table nor
another object (--max-approach-angle D: only grasps approaching within D degrees of
straight down); renders --views K depth and segmentation images from cameras on a
hemisphere above the table (640 x 480, RealSense D435 intrinsics).

Grasps come from --grasps DATASET (a dataset folder from generate, or a folder of grasp
files, ours or ACRONYM's, matched to the objects by key) or are sampled on the fly
(--grasps-per-object GRASPS per object, the same in every scene).

Output folder:
  OUT/scene_contacts/NNNNNN.npz   Contact-GraspNet's scene_contacts layout (obj_paths,
                                  obj_transforms, obj_scales, grasp_transforms,
                                  scene_contact_points, obj_grasp_idcs)
  OUT/scenes/NNNNNN.h5            ours: labels, removal counts per reason, views (depth,
                                  segmentation, camera poses; pc_cam is depth back-projected)
  OUT/views/NNNNNN_VV.npz         with --view-files: each view as Contact-GraspNet's
                                  inference reads one (depth, K, segmap, camera_pose, pc_cam)
  OUT/manifest.json               parameters, per-scene counts, objects that never rest

An object with no stable resting pose (a sphere) is left out and named. The same
--seed gives byte-identical files whatever --workers; run the same command again to
resume. docs/scenes.md has the frames and every key.

Examples:
  meshgrasp scene assets/ --out scenes/ --count 20 --objects-per-scene 3..5 --views 4
  meshgrasp scene assets/ --out scenes/ --grasps data/ --max-approach-angle 60
"""

# Library parameter names -> this command's option destinations, where they differ, for
# error messages (meshgrasp.cli.cli_words).
CLI_NAMES = {"out_dir": "out"}


def _range(text: str) -> tuple[int, int]:
    """``A..B`` (or one number ``A``) as ``(A, B)``."""
    low, sep, high = text.partition("..")
    try:
        return (int(low), int(high if sep else low))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A..B (two integers), got {text!r}"
                                         ) from None


def _extents(text: str) -> tuple[float, float, float]:
    parts = text.lower().replace("x", ",").split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres, got {text!r}")
    return values  # type: ignore[return-value]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``scene`` and its options."""
    p = subparsers.add_parser("scene", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("objects", nargs="+", metavar="OBJECTS",
                   help="mesh files, folders, glob patterns or manifest files")
    p.add_argument("--out", required=True, type=pathlib.Path, metavar="DIR",
                   help="the scene folder (created; resumed when it holds scenes)")
    p.add_argument("--count", type=int, default=10, metavar="N",
                   help="scenes to make, 1 to 1,000,000 (default 10)")
    p.add_argument("--objects-per-scene", type=_range, default=(3, 5), metavar="A..B",
                   help="objects drawn per scene, uniform in A..B (default 3..5)")
    p.add_argument("--views", type=int, default=4, metavar="K",
                   help="camera views per scene, 0 to 64 (default 4)")
    p.add_argument("--grasps", default=None, metavar="DATASET",
                   help="read each object's grasps from this dataset folder or folder of "
                        "grasp files (default: sample them)")
    p.add_argument("--grasps-per-object", type=int, default=200, metavar="GRASPS",
                   help="grasps sampled per object without --grasps (default 200)")
    p.add_argument("--max-approach-angle", type=float, default=None, metavar="DEGREES",
                   help="keep only grasps approaching within this angle of straight down, 0 to "
                        "180 (default: every approach)")
    p.add_argument("--view-files", action="store_true",
                   help="also write each view as OUT/views/NNNNNN_VV.npz for Contact-GraspNet's "
                        "inference (depth, K, segmap, camera_pose, pc_cam; ~5 MB a view)")
    p.add_argument("--settle", action="store_true",
                   help="keep only the resting poses a MuJoCo drop-and-settle check holds "
                        "(< 2 mm and 2 degrees over 1 s; pip install 'meshgrasp[physics]')")
    p.add_argument("--support", choices=("table", "plane"), default="table",
                   help="what the objects rest on (default table)")
    p.add_argument("--table", type=_extents, default=(1.0, 1.2, 0.6), metavar="X,Y,Z",
                   help="table size in metres (default 1.0,1.2,0.6; a plane: its area)")
    _options.add(p, "--gripper")
    _options.add(p, "--scale")
    _options.add(p, "--seed")
    _options.add(p, "--workers")
    _options.add(p, "--executor")
    p.add_argument("--overwrite", action="store_true",
                   help="make every scene again (also when the folder holds scenes made "
                        "with other parameters)")
    _options.add(p, "--no-progress")
    return p


def run(args: argparse.Namespace) -> int:
    """Make the scenes and print the summary; 1 when some scene failed, else 0."""
    # late import: `meshgrasp --help` stays fast
    from meshgrasp.scene.generate import generate_scenes

    summary = generate_scenes(
        args.objects, args.out, count=args.count, objects_per_scene=args.objects_per_scene,
        views=args.views, grasps=args.grasps, grasps_per_object=args.grasps_per_object,
        max_approach_angle=args.max_approach_angle, settle=bool(args.settle),
        view_files=bool(args.view_files),
        support=args.support,
        table=args.table, gripper=args.gripper, scale=args.scale, seed=args.seed,
        workers=args.workers, executor=args.executor, overwrite=bool(args.overwrite),
        progress=not args.no_progress)
    print(summary.table())
    return 1 if summary.failed else 0
