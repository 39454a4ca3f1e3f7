"""Antipodal sampling: per-stage time, scored grasps per second, collision vs trimesh.

For each object (the bundled assets, trimesh primitives, ~5k-triangle meshes: an
icosphere with 5,120 faces and the bundled mug subdivided once, 5,680 faces; and, where
installed, the first objects of PyBullet's random_urdfs set):

* per-stage seconds: load (``load_object`` from a file), decompose (CoACD, cold cache, with
  ``--decompose``), then the sampler's own stages: sample (surface points and ray
  directions), rays, pairs (filters and poses), collision, scoring;
* end-to-end collision-free, scored grasps per second on one core (BLAS threads pinned to
  one; goal >= 200 on the 5k-triangle objects);
* the collision stage against ``trimesh.collision.CollisionManager.in_collision_single``
  on the same poses (the sampler's candidates, colliding and free), both run here in the
  same process, with their per-pose times, ratio (goal >= 5x) and agreement.

Writes benchmarks/results/sampling.json and, with ``--markdown FILE``, the summary table
(the committed copy is benchmarks/sampling_results.md).

  python benchmarks/sampling.py --quick
  python benchmarks/sampling.py --count 500 --markdown benchmarks/sampling_results.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh import surface as _surface  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.sampling import antipodal as sampling  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
STAGES = ("sample", "rays", "pairs", "collision", "scoring")


def make_objects(folder: pathlib.Path, quick: bool) -> dict[str, pathlib.Path]:
    """Mesh files to benchmark (written to ``folder`` where they are made here)."""
    mug = trimesh.load(ROOT / "assets" / "mug.obj", force="mesh")
    made = {
        "icosphere-5k": trimesh.creation.icosphere(subdivisions=4, radius=0.035),
        "mug-5k": trimesh.Trimesh(*trimesh.remesh.subdivide(mug.vertices, mug.faces)),
        "box-prim": trimesh.creation.box(extents=[0.05, 0.04, 0.1]),
        "cylinder-prim": trimesh.creation.cylinder(radius=0.03, height=0.1, sections=64),
    }
    files = {}
    for name, m in made.items():
        path = folder / f"{name}.obj"
        m.export(path)
        files[name] = path
    if not quick:
        for path in sorted((ROOT / "assets").glob("*.obj")):
            files[f"assets/{path.stem}"] = path
        files.update(pybullet_objects(folder, PYBULLET_COUNT))
    return files


PYBULLET_COUNT = 5  # the first objects of the public set, when it is installed
PYBULLET_SCALE = 0.015  # the scale in every random_urdfs/NNN/NNN.urdf


def pybullet_objects(folder: pathlib.Path, count: int) -> dict[str, pathlib.Path]:
    """The first ``count`` of PyBullet's random_urdfs objects, in metres, if installed.

    ``pip install -e '.[objectsets]'`` installs them (pybullet_data); without it, none.
    """
    try:
        import pybullet_data
    except ImportError:
        return {}
    source = pathlib.Path(pybullet_data.getDataPath()) / "random_urdfs"
    files = {}
    for path in sorted(source.glob("*/*.obj"))[:count]:
        mesh = trimesh.load(path, force="mesh")
        mesh.apply_scale(PYBULLET_SCALE)
        out = folder / f"pybullet-{path.stem}.obj"
        mesh.export(out)
        files[f"pybullet/{path.stem}"] = out
    return files


def candidate_poses(obj, gripper, count: int, rng: np.random.Generator) -> np.ndarray:
    """The sampler's candidate poses (every approach angle, before the collision filter)."""
    p1, n1, _ = _surface.sample_surface(obj.mesh, count, rng)
    dirs = _surface.cone_directions(n1, np.arctan(0.5), 1, rng)[:, 0]
    offset = sampling._RAY_OFFSET * obj.characteristic_length  # as the sampler does
    ok, p2, _ = _surface.cast_exit_rays(obj.mesh, p1 + offset * n1, dirs, 2.0 * offset)
    width = np.linalg.norm(p2 - p1, axis=1)
    keep = ok & (width > 0) & (width <= gripper.max_width)
    angles = rng.random((int(keep.sum()), 1)) * 2 * np.pi + np.arange(8) * (np.pi / 4)
    return sampling._poses(p1[keep], p2[keep], angles).reshape(-1, 4, 4)


def collision_vs_trimesh(obj, gripper, poses: np.ndarray) -> dict:
    body = gripper.body()
    # warm-up on every pose: the fcl geometry is built lazily on first use, as trimesh's
    # manager builds its BVH in add_object, before either clock starts
    obj.collision.in_collision(body, poses)
    t0 = time.perf_counter()
    ours = obj.collision.in_collision(body, poses)
    t_ours = time.perf_counter() - t0
    manager = trimesh.collision.CollisionManager()
    manager.add_object("object", obj.mesh)
    open_mesh = gripper.mesh()
    t0 = time.perf_counter()
    theirs = np.array([manager.in_collision_single(open_mesh, transform=p) for p in poses])
    t_theirs = time.perf_counter() - t0
    n = len(poses)
    return {"poses": n, "colliding_fraction": float(ours.mean()),
            "ours_us_per_pose": 1e6 * t_ours / n, "trimesh_us_per_pose": 1e6 * t_theirs / n,
            "speedup": t_theirs / t_ours,
            # trimesh tests surfaces only: it misses a body inside the object, never more
            "agreement": float(np.mean(ours == theirs)),
            "trimesh_only_hits": int(np.sum(theirs & ~ours))}


def bench_object(name: str, path: pathlib.Path, gripper, count: int, decompose: bool,
                 cache: pathlib.Path, collision_poses: int) -> dict:
    t0 = time.perf_counter()
    obj = load_object(path)
    t_load = time.perf_counter() - t0
    t_decompose = None
    if decompose:
        t0 = time.perf_counter()
        load_object(path, decompose=True, cache_dir=cache)
        t_decompose = time.perf_counter() - t0 - t_load
    obj.mesh.ray  # noqa: B018 -- build the ray scene outside the timed sampler
    t0, c0 = time.perf_counter(), time.process_time()
    grasps, stats = sampling.sample_antipodal_grasps(obj, gripper, count, rng=0,
                                                     return_stats=True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    row = {"object": name, "faces": int(len(obj.mesh.faces)), "load_s": t_load,
           "decompose_s": t_decompose, **{f"{s}_s": stats.seconds[s] for s in STAGES},
           "sampler_s": wall, "sampler_cpu_s": cpu, "returned": len(grasps),
           "candidates": stats.candidates,
           "collision_free": stats.collision_free,
           "force_closure_fraction": float(np.mean(grasps.force_closure)) if len(grasps)
           else 0.0,
           "grasps_per_s": len(grasps) / wall, "grasps_per_cpu_s": len(grasps) / cpu,
           "scored_pairs": stats.scored_pairs, "ray_engine": stats.ray_engine,
           "rays_per_s": stats.rays_cast / max(stats.seconds["rays"], 1e-12),
           "epsilon_median": float(np.median(grasps.epsilon)) if len(grasps) else 0.0}
    poses = candidate_poses(obj, gripper, max(collision_poses // 8, 1),
                            np.random.default_rng(1))
    row["collision"] = collision_vs_trimesh(obj, gripper, poses)
    return row


def markdown(rows: list[dict], meta: dict) -> str:
    out = ["# Sampling benchmark (benchmarks/sampling.py)", "",
           f"Measured {meta['date']} on {meta['machine']} (Python {meta['python']}, "
           f"{meta['cores']} cores shared with other jobs; BLAS pinned to 1 thread; "
           f"ray engine {rows[0]['ray_engine']}). {meta['count']} collision-free grasps "
           "requested per object, seed 0, default Panda-like gripper, friction 0.5, 8 cone "
           "edges, 8 approach angles, soft fingers (default torsion).", "",
           "## Per-stage seconds and end-to-end rate", "",
           "| object | faces | load | decompose | sample | rays | pairs | collision | "
           "scoring | sampler wall | sampler CPU | grasps | scored pairs | grasps/s wall | "
           "grasps/CPU-s | FC % |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        dec = "-" if r["decompose_s"] is None else f"{r['decompose_s']:.2f}"
        out.append(f"| {r['object']} | {r['faces']} | {r['load_s']:.3f} | {dec} | "
                   + " | ".join(f"{r[f'{s}_s']:.3f}" for s in STAGES)
                   + f" | {r['sampler_s']:.3f} | {r['sampler_cpu_s']:.3f} | {r['returned']} | "
                   f"{r['scored_pairs']} | {r['grasps_per_s']:.0f} | "
                   f"{r['grasps_per_cpu_s']:.0f} | {100 * r['force_closure_fraction']:.0f} |")
    out += ["", "## Collision stage vs trimesh CollisionManager.in_collision_single", "",
            "Same poses (the sampler's candidates before the filter), same process.", "",
            "| object | poses | colliding | ours us/pose | trimesh us/pose | speedup | "
            "agreement |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        c = r["collision"]
        out.append(f"| {r['object']} | {c['poses']} | {100 * c['colliding_fraction']:.0f} % | "
                   f"{c['ours_us_per_pose']:.1f} | {c['trimesh_us_per_pose']:.1f} | "
                   f"{c['speedup']:.1f}x | {100 * c['agreement']:.2f} % |")
    five = [r for r in rows if r["faces"] >= 4000]
    if five:
        out += ["", "Goals: >= 200 collision-free scored grasps/s on a 5k-triangle object "
                "(measured, per CPU-second of this process: "
                + ", ".join(f"{r['object']} {r['grasps_per_cpu_s']:.0f}/s" for r in five)
                + "); collision >= 5x faster per pose than trimesh (measured: "
                + ", ".join(f"{r['object']} {r['collision']['speedup']:.1f}x" for r in five)
                + ")."]
    out += ["", "Scoring (epsilon: a 6-D convex hull of 32 soft-finger wrenches per contact "
            "pair; each pair scored once for all its collision-free approach angles) "
            "dominates. Disagreements with trimesh are poses where a gripper piece lies "
            "inside the object without crossing its surface: ours reports a collision, "
            "trimesh's surface test does not.", ""]
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="the made objects only, 100 grasps, 400 collision poses")
    parser.add_argument("--count", type=int, default=500, help="grasps per object")
    parser.add_argument("--collision-poses", type=int, default=2000)
    parser.add_argument("--decompose", action="store_true", help="also time CoACD (cold)")
    parser.add_argument("--markdown", type=pathlib.Path, default=None,
                        help="write the summary table here")
    args = parser.parse_args()
    count = 100 if args.quick else args.count
    poses = 400 if args.quick else args.collision_poses
    gripper = ParallelJawGripper()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for name, path in make_objects(tmp, args.quick).items():
            row = bench_object(name, path, gripper, count, args.decompose, tmp / "cache",
                               poses)
            rows.append(row)
            c = row["collision"]
            print(f"{name:22s} {row['faces']:6d} faces  load {row['load_s']:.3f}s  "
                  + "  ".join(f"{s} {row[f'{s}_s']:.3f}" for s in STAGES)
                  + f"  -> {row['returned']} grasps, {row['grasps_per_s']:.0f}/s wall, "
                  f"{row['grasps_per_cpu_s']:.0f}/CPU-s, "
                  f"FC {100 * row['force_closure_fraction']:.0f}%  | collision "
                  f"{c['ours_us_per_pose']:.1f} vs trimesh {c['trimesh_us_per_pose']:.1f} "
                  f"us/pose = {c['speedup']:.1f}x (agree {100 * c['agreement']:.2f}%)",
                  flush=True)
    meta = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": platform.machine(),
            "python": platform.python_version(), "cores": os.cpu_count(), "count": count,
            "trimesh": trimesh.__version__}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "sampling.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    text = markdown(rows, meta)
    print()
    print(text)
    if args.markdown is not None:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
