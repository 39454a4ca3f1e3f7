"""Pose evaluation: poses closed on the mesh and scored per second, batched vs a per-pose loop.

For each object (bundled assets and a ~5k-triangle mug), a mix of poses such as a user
brings: half the antipodal sampler's grasps, half ACRONYM-style candidates (approach along
the surface normal at a random roll and standoff: collisions, misses and failures among
them). Measured on one core (BLAS threads pinned to one):

* ``evaluate_poses(..., epsilon=False)``: collision, jaw closing, patches, force closure
  at mu = 0.5 and the minimum friction on GraspNet's grid: poses per second (goal
  >= 1,000), by wall and by process CPU time;
* the same with epsilon (hulls of growing column subsets per closure grasp,
  certified on every column), stated separately;
* the baseline: a per-pose loop, each pose closed with its own collision and trimesh ray
  query and its minimum friction found by trying the grid's coefficients in turn
  (graspnetAPI's loop), the same patch statics; run here in the same process, its
  verdicts compared with the batched ones, and the ratio printed.

  python benchmarks/poses.py --quick
  python benchmarks/poses.py --markdown benchmarks/poses_results.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshgrasp.evaluate.poses import GRASPNET_FRICTIONS, evaluate_poses, patch_wrenches  # noqa: E402
from meshgrasp.gripper.jaws import close_jaws  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.sampling.antipodal import default_torsion, sample_antipodal_grasps  # noqa: E402
from meshgrasp.sampling.negatives import normal_approach_poses  # noqa: E402
from meshgrasp.statics.closure import is_force_closure  # noqa: E402


def objects(quick: bool) -> dict[str, object]:
    mug = trimesh.load(ROOT / "assets" / "mug.obj", force="mesh")
    out = {name: ROOT / "assets" / f"{name}.obj" for name in ("mug", "box", "torus")}
    if not quick:
        out["t_shape"] = ROOT / "assets" / "t_shape.obj"
        out["mug-5k"] = trimesh.Trimesh(*trimesh.remesh.subdivide(mug.vertices, mug.faces))
    return {name: load_object(src, name=name) for name, src in out.items()}


def pose_mix(obj, gripper, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    grasps = sample_antipodal_grasps(obj, gripper, n // 2, rng=rng)
    return np.concatenate([grasps.poses, normal_approach_poses(obj, gripper, n - len(grasps),
                                                               rng)])


def baseline(obj, gripper, poses: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pose loop: closure at mu and the minimum grid friction, one pose at a time."""
    closure = np.zeros(len(poses), dtype=bool)
    min_mu = np.full(len(poses), np.nan)
    for i, pose in enumerate(poses):
        jaws = close_jaws(obj, gripper, pose)  # its own fcl check and trimesh ray query
        if not jaws.contact[0]:
            continue

        def closed(value: float, jaws=jaws) -> bool:
            W = patch_wrenches(jaws.patch_points, jaws.patch_normals, jaws.patch_corners,
                               friction=value, torsion=default_torsion(gripper, value),
                               num_edges=8, center=obj.center_of_mass,
                               characteristic_length=obj.characteristic_length)
            return bool(is_force_closure(W[0]))

        closure[i] = closed(mu)
        min_mu[i] = np.inf
        for value in GRASPNET_FRICTIONS:
            if closed(value):
                min_mu[i] = value
                break
    return closure, min_mu


def timed(fn, *args, **kwargs):
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--poses", type=int, default=2000, help="poses per object")
    parser.add_argument("--baseline-poses", type=int, default=200,
                        help="poses per object for the per-pose loop")
    parser.add_argument("--quick", action="store_true", help="fewer objects and poses")
    parser.add_argument("--markdown", type=pathlib.Path, default=None)
    args = parser.parse_args()
    n = 400 if args.quick else args.poses
    nb = min(n, 100 if args.quick else args.baseline_poses)
    gripper = ParallelJawGripper()
    rows = []
    for name, obj in objects(args.quick).items():
        poses = pose_mix(obj, gripper, n, seed=1)
        evaluate_poses(obj, gripper, poses[:64], epsilon=False)  # warm: embree, fcl
        res, wall, cpu = timed(evaluate_poses, obj, gripper, poses, epsilon=False)
        eps_res, eps_wall, _ = timed(evaluate_poses, obj, gripper, poses[:nb])
        (b_closure, b_mu), b_wall, b_cpu = timed(baseline, obj, gripper, poses[:nb], 0.5)
        agree = (np.array_equal(b_closure, res.force_closure[:nb])
                 and np.array_equal(np.nan_to_num(b_mu, nan=-1),
                                    np.nan_to_num(res.min_friction[:nb], nan=-1)))
        row = {"object": name, "faces": len(obj.mesh.faces), "poses": n,
               "collides": res.collides.mean(), "scored": res.scored.mean(),
               "closure": res.force_closure.mean(),
               "rate": n / wall, "rate_cpu": n / cpu, "rate_eps": nb / eps_wall,
               "base_rate": nb / b_wall, "ratio": (n / wall) / (nb / b_wall),
               "agree": agree, "pad_points": len(res.jaws.grid)}
        rows.append(row)
        print(f"{name:8s} {row['faces']:5d} faces  {n} poses  collide {row['collides']:.0%} "
              f"scored {row['scored']:.0%} closure {row['closure']:.0%}  "
              f"batched {row['rate']:.0f}/s (cpu {row['rate_cpu']:.0f}/s), with epsilon "
              f"{row['rate_eps']:.0f}/s  per-pose loop {row['base_rate']:.0f}/s  "
              f"ratio {row['ratio']:.1f}x  same verdicts {agree}", flush=True)
    if args.markdown:
        lines = [
            "# Pose evaluation (benchmarks/poses.py)", "",
            f"{platform.machine()}, {os.cpu_count()} cores (shared with other work: the "
            "ratio is what matters), Python "
            f"{platform.python_version()}, one BLAS thread; {rows[0]['pad_points']} pad "
            "points per finger (3 mm grid), 8 cone edges, mu = 0.5 and GraspNet's grid "
            "0.2 ... 1.2.", "",
            "Poses: half the antipodal sampler's grasps, half ACRONYM-style candidates "
            "(approach along the normal, random roll and standoff). *batched*: "
            "`evaluate_poses(epsilon=False)` (collision, closing, patches, closure, "
            "min friction); *cpu*: the same by process CPU time; *with epsilon*: plus "
            "epsilon (hulls of growing column subsets per closure grasp); *per-pose "
            "loop*: each pose closed with its own "
            "collision check and trimesh ray query, the grid tried coefficient by "
            "coefficient (graspnetAPI's loop).", "",
            "| object | faces | collide | scored | closure | batched poses/s | cpu poses/s "
            "| with epsilon poses/s | per-pose loop poses/s | ratio | same verdicts |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['object']} | {r['faces']} | {r['collides']:.0%} | "
                         f"{r['scored']:.0%} | {r['closure']:.0%} | {r['rate']:.0f} | "
                         f"{r['rate_cpu']:.0f} | {r['rate_eps']:.0f} | {r['base_rate']:.0f} "
                         f"| {r['ratio']:.1f}x | {r['agree']} |")
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
