"""The antipodal sampler's CPU time on issue 25's 30 objects, before and after, and the same
grasps bit for bit.

Each side runs in a child process of its own (one BLAS thread): ``--baseline DIR`` (a
folder holding another version's ``meshgrasp`` package, e.g. ``git worktree add DIR
COMMIT``) is the before, this checkout the after. A child loads every object first
(``load_object(path, scale=...)``, not timed), then times ``sample_antipodal_grasps(obj,
ParallelJawGripper(), count, rng=seed)`` over the objects (CPU seconds,
``time.process_time``; objects loaded afresh each round, so every round builds the fcl
BVH and the embree scene again, as a dataset worker does), with the sampler's own
per-stage wall seconds (``SamplingStats.seconds``). The two sides alternate ``--rounds``
times; the best round of each, their ratio and the load average are printed.

The check: both sides sample the 30 objects and every ``--check-every``-th of PyBullet's
1,000 random_urdfs at seeds 0 and 1 and save the returned Grasps; every array (poses,
widths, contacts, normals, force_closure, epsilon, tcp_offsets) must be equal, dtype,
shape and bytes.

  python benchmarks/sampling_stage.py --baseline /tmp/s1-base \\
      --markdown benchmarks/sampling_stage_results.md

``--pybullet-dir``: the random_urdfs folder (``NNN/NNN.obj``); the issue's objects are 7,
19, 33, ..., 990 of it at scale 0.01, 200 grasps each.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
PYBULLET = pathlib.Path("/tmp/h5/pyb/pybullet_data/random_urdfs")
ISSUE_OBJECTS = (7, 19, 33, 46, 88, 101, 150, 177, 222, 260, 301, 345, 389, 420, 467, 501,
                 555, 590, 633, 689, 702, 748, 800, 833, 866, 901, 925, 950, 975, 990)
FIELDS = ("poses", "widths", "contacts", "normals", "force_closure", "epsilon",
          "tcp_offsets")


NOTES = """What changed (every decision the same; the check above):

- collision: `ObjectCollision.collision_prefix` stops at the round's last needed free
  pose (the blocks were checked whole), tests the largest piece (the palm) first, reuses
  one fcl result, runs one parity test for every piece's reference point, and finds the
  object's bodies from one sort of its edges instead of trimesh's face adjacency;
- pairs: only the poses that are checked are made;
- rays: face normals are gathered from one computation per mesh;
- scoring: pair epsilon's cross products and norms without numpy's wrapper overhead.

What is left is mostly the libraries' own work, which the same decisions need: fcl's BVH
of the surface (built once per object), fcl's box-against-BVH calls, embree's scene and
rays, and pair epsilon's array arithmetic.
"""


# ------------------------------------------------------------------------------ child
def _load_all(paths: list[str], scale: float) -> list:
    from meshgrasp.mesh.objects import load_object

    objects = []
    for path in paths:
        try:
            objects.append(load_object(path, scale=scale, name=pathlib.Path(path).stem,
                                       gripper_width=0.08))
        except ValueError:  # a mesh load_object refuses (NaN vertices, ...): skipped
            continue
    return objects


def child(args: argparse.Namespace) -> None:
    """Time or check one side (the ``meshgrasp`` on PYTHONPATH); JSON on stdout."""
    import numpy as np

    import meshgrasp
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    paths = json.loads(pathlib.Path(args.paths).read_text())
    gripper = ParallelJawGripper()
    out: dict = {"package": str(pathlib.Path(meshgrasp.__file__).parent)}
    objects = _load_all(paths, args.scale)
    sample_antipodal_grasps(objects[0], gripper, 5, rng=0)  # lazy imports, not timed
    if args.save:
        arrays = {}
        for obj in objects:
            for seed in (0, 1):
                grasps = sample_antipodal_grasps(obj, gripper, args.count, rng=seed)
                for field in FIELDS:
                    arrays[f"{obj.name}/{seed}/{field}"] = getattr(grasps, field)
        np.savez(args.save, **arrays)
        out["objects"] = len(objects)
    else:
        objects = _load_all(paths, args.scale)  # fresh: no BVH or scene built yet
        stages: dict[str, float] = {}
        start = time.process_time()
        for obj in objects:
            _, stats = sample_antipodal_grasps(obj, gripper, args.count, rng=0,
                                               return_stats=True)
            for stage, seconds in stats.seconds.items():
                stages[stage] = stages.get(stage, 0.0) + seconds
        out.update(cpu=time.process_time() - start, stages=stages, objects=len(objects))
    print(json.dumps(out))


# ----------------------------------------------------------------------------- parent
def _run_side(package: pathlib.Path, args: argparse.Namespace, paths: pathlib.Path,
              save: pathlib.Path | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(package)}
    command = [sys.executable, str(pathlib.Path(__file__).resolve()), "--child",
               "--paths", str(paths), "--scale", str(args.scale), "--count", str(args.count)]
    if save is not None:
        command += ["--save", str(save)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _equal(before: pathlib.Path, after: pathlib.Path) -> tuple[int, list[str]]:
    import numpy as np

    with np.load(before) as a, np.load(after) as b:
        if set(a.files) != set(b.files):
            return len(a.files), ["the two sides returned different objects or seeds"]
        bad = [k for k in a.files if not (a[k].dtype == b[k].dtype
                                          and a[k].shape == b[k].shape
                                          and a[k].tobytes() == b[k].tobytes())]
        return len(a.files), bad


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=pathlib.Path, required=False,
                        help="folder holding the before version's meshgrasp package")
    parser.add_argument("--pybullet-dir", type=pathlib.Path, default=PYBULLET)
    parser.add_argument("--scale", type=float, default=0.01)
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3, help="alternated timing rounds")
    parser.add_argument("--check-every", type=int, default=10,
                        help="also check every k-th of the 1,000 objects (0: only the 30)")
    parser.add_argument("--markdown", type=pathlib.Path)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--paths", help=argparse.SUPPRESS)
    parser.add_argument("--save", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    if args.baseline is None:
        parser.error("--baseline DIR is required (the before version's package folder)")
    if not (args.baseline / "meshgrasp" / "__init__.py").is_file():
        parser.error(f"--baseline {args.baseline}: no meshgrasp package in it")
    issue = [str(args.pybullet_dir / f"{i:03d}" / f"{i:03d}.obj") for i in ISSUE_OBJECTS]
    missing = [p for p in issue if not pathlib.Path(p).is_file()]
    if missing:
        parser.error(f"--pybullet-dir {args.pybullet_dir}: missing {missing[0]}")
    every = sorted(str(p) for p in args.pybullet_dir.glob("*/*.obj"))
    others = every[args.check_every // 2::args.check_every] if args.check_every > 0 else []
    check = issue + [path for path in others if path not in issue]

    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        timed_paths, check_paths = folder / "timed.json", folder / "check.json"
        timed_paths.write_text(json.dumps(issue))
        check_paths.write_text(json.dumps(check))
        load = [os.getloadavg()]
        runs: dict[str, list[dict]] = {"before": [], "after": []}
        for _ in range(args.rounds):
            runs["before"].append(_run_side(args.baseline, args, timed_paths))
            runs["after"].append(_run_side(ROOT, args, timed_paths))
        load.append(os.getloadavg())
        _run_side(args.baseline, args, check_paths, save=folder / "before.npz")
        checked = _run_side(ROOT, args, check_paths, save=folder / "after.npz")
        arrays, bad = _equal(folder / "before.npz", folder / "after.npz")

    best = {side: min(r, key=lambda x: x["cpu"]) for side, r in runs.items()}
    n = best["after"]["objects"]
    lines = [
        f"antipodal sampling, {n} objects of issue 25 (scale {args.scale:g}, {args.count} "
        f"grasps each, seed 0), CPU s over the objects, best of {args.rounds} alternated",
        f"load average {load[0][0]:.2f} before the rounds, {load[1][0]:.2f} after; "
        f"python {sys.version.split()[0]}",
        "",
        "| | before | after | after / before |",
        "|---|---:|---:|---:|",
    ]
    b, a = best["before"]["cpu"], best["after"]["cpu"]
    rounds = {side: ", ".join(f"{r['cpu']:.3f}" for r in runs[side]) for side in runs}
    lines.append(f"| sampling, CPU s (rounds: {rounds['before']} / {rounds['after']}) "
                 f"| {b:.3f} | {a:.3f} | {a / b:.2f} |")
    lines.append(f"| per object, CPU ms | {1e3 * b / n:.1f} | {1e3 * a / n:.1f} | |")
    for stage in ("sample", "rays", "pairs", "collision", "scoring", "total"):
        sb = best["before"]["stages"].get(stage, 0.0)
        sa = best["after"]["stages"].get(stage, 0.0)
        lines.append(f"| {stage}, wall ms per object (best round) | {1e3 * sb / n:.2f} | "
                     f"{1e3 * sa / n:.2f} | {sa / sb if sb else float('nan'):.2f} |")
    lines += ["", f"check: {checked['objects']} objects (the 30 and every "
              f"{args.check_every}th of {len(every)}: {len(check)}, less those load_object "
              f"refuses) x seeds 0 and 1, {arrays} arrays: "
              + ("all equal (dtype, shape, bytes)" if not bad
                 else f"{len(bad)} DIFFER: {', '.join(bad[:5])}")]
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text("# Sampling stage (issue 25)\n\n"
                                 "`python benchmarks/sampling_stage.py --baseline DIR "
                                 "--markdown benchmarks/sampling_stage_results.md`, DIR "
                                 "a worktree of the commit before the change "
                                 "(bfd4807 for the run below), on the shared 2-core "
                                 "machine (CPU seconds; the load average is printed).\n\n"
                                 + text + "\n\n" + NOTES)
    if bad:
        sys.exit(1)


if __name__ == "__main__":
    main()
