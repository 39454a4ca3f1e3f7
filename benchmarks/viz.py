"""Logging many grasps to rerun: batched (meshgrasp.viz) vs one rr.log call per grasp.

The batched path draws the default (box) gripper at every pose as one ``Boxes3D`` batch of
wireframe finger boxes (and one of palm boxes) plus one batch of contact axes, and sends the
per-grasp step-through and the epsilon plot as columns (``send_columns``). A gripper built
from meshes (``ParallelJawGripper.from_mesh``) is drawn as instances of one mesh per colour
bin (``InstancePoses3D``); that path is timed too. The naive baseline does what a first
script does: for each grasp, set the ``grasp`` time and log its transform, its gripper
mesh (coloured) and its epsilon, one ``rr.log`` call per item. All write to a saved .rrd
file; the times are those of the logging calls (what the caller waits for) and,
separately, of the final flush to disk.

    python benchmarks/viz.py            # 10,000 grasps batched, 1,000 naive
    python benchmarks/viz.py --quick    # 2,000 batched, 200 naive
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def synthetic_grasps(n: int, rng: np.random.Generator):
    """n grasps about a 6 x 4 x 10 cm box: random orientations, 70 % force closure."""
    from scipy.spatial.transform import Rotation

    from meshgrasp.grasps import Grasps

    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    poses[:, :3, 3] = rng.uniform(-0.03, 0.03, (n, 3))
    x = poses[:, :3, 0]
    c = poses[:, :3, 3]
    fc = rng.random(n) < 0.7
    return Grasps(poses=poses, widths=np.full(n, 0.05),
                  contacts=np.stack([c - 0.025 * x, c + 0.025 * x], axis=1),
                  normals=np.stack([x, -x], axis=1), force_closure=fc,
                  epsilon=np.where(fc, rng.uniform(0.0, 0.2, n), 0.0),
                  tcp_offsets=np.zeros(n))


def batched(grasps, gripper, path: pathlib.Path) -> dict[str, float]:
    from meshgrasp import viz

    with viz.open_recording(save=path) as rec:
        t0 = time.perf_counter()
        viz.log_grasps(grasps, gripper, friction=0.5, recording=rec)
        viz.log_scores(grasps, {"benchmark": "batched"}, recording=rec)
        t1 = time.perf_counter()
        rec.flush()
        t2 = time.perf_counter()
    return {"log_s": t1 - t0, "flush_s": t2 - t1, "bytes": path.stat().st_size}


def naive(grasps, gripper, path: pathlib.Path) -> dict[str, float]:
    import rerun as rr

    from meshgrasp import viz

    with viz.open_recording(save=path) as rec:
        mesh = gripper.mesh()
        vertices = np.asarray(mesh.vertices, dtype=np.float32)
        faces = np.asarray(mesh.faces, dtype=np.uint32)
        normals = np.asarray(mesh.vertex_normals, dtype=np.float32)
        colors = viz.epsilon_colors(grasps.epsilon, grasps.force_closure)
        t0 = time.perf_counter()
        for i in range(len(grasps)):
            rec.set_time(viz.GRASP_TIMELINE, sequence=i)
            pose = grasps.poses[i]
            rec.log(f"world/grasps/g{i}", rr.Transform3D(translation=pose[:3, 3],
                                                         mat3x3=pose[:3, :3]), static=True)
            rec.log(f"world/grasps/g{i}/gripper",
                    rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces,
                              vertex_normals=normals, albedo_factor=colors[i]), static=True)
            rec.log("scores/epsilon", rr.Scalars(grasps.epsilon[i]))
        t1 = time.perf_counter()
        rec.flush()
        t2 = time.perf_counter()
    return {"log_s": t1 - t0, "flush_s": t2 - t1, "bytes": path.stat().st_size}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a short run")
    parser.add_argument("--grasps", type=int, default=None, help="batched grasps")
    parser.add_argument("--naive", type=int, default=None, help="naive subset size")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    n = args.grasps or (2000 if args.quick else 10_000)
    m = args.naive or (200 if args.quick else 1000)

    import rerun as rr
    import trimesh

    from meshgrasp.grippers import ParallelJawGripper

    rng = np.random.default_rng(0)
    gripper = ParallelJawGripper()
    # The same finger as a mesh: the from_mesh gripper path (instanced meshes per bin).
    finger = trimesh.creation.box(extents=(gripper.finger_thickness, gripper.finger_width,
                                           gripper.finger_length))
    finger.apply_translation((gripper.finger_thickness / 2, 0.0, gripper.tcp_offset
                              + gripper.contact_depth - gripper.finger_length / 2))
    mesh_gripper = ParallelJawGripper.from_mesh(finger, max_width=gripper.max_width,
                                                tcp_offset=gripper.tcp_offset)
    many, few = synthetic_grasps(n, rng), synthetic_grasps(m, rng)
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        fast = min((batched(many, gripper, folder / f"b{i}.rrd") for i in range(args.repeats)),
                   key=lambda r: r["log_s"])
        fast_few = min((batched(few, gripper, folder / f"bf{i}.rrd")
                        for i in range(args.repeats)), key=lambda r: r["log_s"])
        meshy = min((batched(many, mesh_gripper, folder / f"m{i}.rrd")
                     for i in range(args.repeats)), key=lambda r: r["log_s"])
        slow = min((naive(few, gripper, folder / f"n{i}.rrd") for i in range(args.repeats)),
                   key=lambda r: r["log_s"])

    per_fast = fast["log_s"] / n
    per_slow = slow["log_s"] / m
    rows = [("batched (meshgrasp.viz)", n, fast),
            ("batched (meshgrasp.viz)", m, fast_few),
            ("batched, mesh gripper (from_mesh)", n, meshy),
            ("naive: rr.log per grasp", m, slow)]
    print(f"rerun-sdk {rr.__version__}, python {platform.python_version()}, "
          f"best of {args.repeats}\n")
    print("| path | grasps | logging s | per grasp us | flush s | file MB |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, count, r in rows:
        print(f"| {name} | {count} | {r['log_s']:.3f} | {1e6 * r['log_s'] / count:.1f} | "
              f"{r['flush_s']:.3f} | {r['bytes'] / 1e6:.2f} |")
    print(f"\nper-grasp ratio naive / batched ({m} vs {n} grasps): "
          f"{per_slow / per_fast:.0f}x; at equal size ({m} grasps): "
          f"{slow['log_s'] / fast_few['log_s']:.1f}x")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "viz.json").write_text(json.dumps({
        "rerun": rr.__version__, "repeats": args.repeats,
        "batched": {"grasps": n, **fast}, "batched_subset": {"grasps": m, **fast_few},
        "batched_mesh_gripper": {"grasps": n, **meshy},
        "naive": {"grasps": m, **slow},
        "per_grasp_ratio": per_slow / per_fast}, indent=2))


if __name__ == "__main__":
    main()
