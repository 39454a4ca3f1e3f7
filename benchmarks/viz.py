"""Logging many grasps to rerun: batched (meshgrasp.viz) vs one rr.log call per grasp; and
a whole dataset on the ``object`` timeline vs one scene per object.

The batched path draws every grasp as a fork marker (one ``LineStrips3D`` batch, two
strips per grasp) plus one batch of contacts, and sends the per-grasp step-through (pose,
fork, finger boxes, palm, contact axis, contacts, normals, cones) and the epsilon plot as
columns (``send_columns``). A gripper built from meshes (``ParallelJawGripper.from_mesh``)
gets the same forks and its mesh for the step-through; that path is timed too. The naive
baseline does what a first script does: for each grasp, set the ``grasp`` time and log its
transform, its gripper mesh (coloured) and its epsilon, one ``rr.log`` call per item. All
write to a saved .rrd file; the times are those of the logging calls (what the caller
waits for) and, separately, of the final flush to disk.

The dataset part writes a synthetic dataset (the bundled objects cycled, 200 grasps each,
a manifest) and times :func:`meshgrasp.viz.datasets.log_dataset` per object against the
baseline of one :func:`meshgrasp.viz.log_grasp_scene` recording per object (what stepping
through a dataset object by object with ``meshgrasp view DIR --object KEY`` costs).

    python benchmarks/viz.py                      # 10,000 grasps batched, 1,000 naive
    python benchmarks/viz.py --quick              # 2,000 batched, 200 naive
    python benchmarks/viz.py --dataset 1000       # also a 1,000-object dataset
"""

from __future__ import annotations

import argparse
import dataclasses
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


def synthetic_dataset(folder: pathlib.Path, count: int, grasps: int = 200) -> list[str]:
    """A dataset folder of ``count`` objects: the bundled meshes cycled, each with
    ``grasps`` synthetic grasps about its centre, written as grasp files with a manifest."""
    from meshgrasp.dataset import FORMAT
    from meshgrasp.formats.graspfile import write_grasp_file
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import load_object

    rng = np.random.default_rng(1)
    meshes = sorted((ROOT / "assets").glob("*.obj"))
    objects = [load_object(m) for m in meshes]
    gripper = ParallelJawGripper()
    (folder / "grasps").mkdir(parents=True)
    entries = []
    for i in range(count):
        obj = objects[i % len(objects)]
        g = dataclasses.replace(synthetic_grasps(grasps, rng),
                                tcp_offsets=np.full(grasps, gripper.tcp_offset))
        key = f"{obj.name}_{i:04d}"
        write_grasp_file(folder / "grasps" / f"{key}.h5", g, obj=obj, gripper=gripper)
        entries.append({"key": key, "output": f"grasps/{key}.h5"})
    (folder / "manifest.json").write_text(json.dumps({"format": FORMAT, "objects": entries}))
    return [e["key"] for e in entries]


def dataset_timing(count: int, baseline: int) -> dict[str, float]:
    """Seconds per object: log_dataset over ``count`` objects vs one log_grasp_scene
    recording per object over the first ``baseline`` (load_object, sample-free)."""
    from meshgrasp import viz
    from meshgrasp.formats.graspfile import read_grasp_file
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.viz.datasets import find_mesh, gripper_of, log_dataset

    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp) / "data"
        t0 = time.perf_counter()
        keys = synthetic_dataset(folder, count)
        written = time.perf_counter() - t0
        with viz.open_recording(save=pathlib.Path(tmp) / "warm.rrd") as rec:
            log_dataset(folder, recording=rec)  # warm: imports, first mesh loads
        t0 = time.perf_counter()
        with viz.open_recording(save=pathlib.Path(tmp) / "all.rrd") as rec:
            result = log_dataset(folder, recording=rec)
        whole = time.perf_counter() - t0
        size = (pathlib.Path(tmp) / "all.rrd").stat().st_size
        t0 = time.perf_counter()
        for key in keys[:baseline]:
            path = folder / "grasps" / f"{key}.h5"
            gf = read_grasp_file(path)
            obj = load_object(find_mesh(gf.object_info["file"], path))
            with viz.open_recording(save=pathlib.Path(tmp) / "one.rrd") as rec:
                viz.log_grasp_scene(obj, gf.grasps, gripper_of(gf.gripper), max_grasps=50,
                                    recording=rec)
        one = (time.perf_counter() - t0) / baseline
    return {"objects": result["objects"], "write_s": written, "dataset_s": whole,
            "per_object_s": whole / count, "per_object_baseline_s": one,
            "file_mb": size / 1e6}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a short run")
    parser.add_argument("--grasps", type=int, default=None, help="batched grasps")
    parser.add_argument("--naive", type=int, default=None, help="naive subset size")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    parser.add_argument("--dataset", type=int, default=0, metavar="N",
                        help="also time a synthetic dataset of N objects (0: skip)")
    args = parser.parse_args()
    n = args.grasps or (2000 if args.quick else 10_000)
    m = args.naive or (200 if args.quick else 1000)

    import rerun as rr
    import trimesh

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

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
    data = None
    if args.dataset:
        data = dataset_timing(args.dataset, baseline=min(args.dataset, 50))
        print(f"\ndataset of {data['objects']} objects (200 grasps each, 50 drawn): "
              f"{data['dataset_s']:.2f} s, {1e3 * data['per_object_s']:.1f} ms per object "
              f"({data['file_mb']:.1f} MB); one log_grasp_scene recording per object: "
              f"{1e3 * data['per_object_baseline_s']:.1f} ms per object; ratio "
              f"{data['per_object_baseline_s'] / data['per_object_s']:.1f}x")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "viz.json").write_text(json.dumps({
        "rerun": rr.__version__, "repeats": args.repeats,
        "batched": {"grasps": n, **fast}, "batched_subset": {"grasps": m, **fast_few},
        "batched_mesh_gripper": {"grasps": n, **meshy},
        "naive": {"grasps": m, **slow},
        "per_grasp_ratio": per_slow / per_fast, "dataset": data}, indent=2))


if __name__ == "__main__":
    main()
