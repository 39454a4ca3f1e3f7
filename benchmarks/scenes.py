"""Scenes: how fast meshgrasp renders what a camera sees, and how fast it makes whole scenes.

Section ``views``: views per second of a 640 x 480 depth image plus instance segmentation
(:func:`meshgrasp.scene.render.render_view`, one batched embree cast per view through
:func:`meshgrasp.mesh.surface.first_faces`) on one core, against casting the same rays one
view at a time through trimesh's generic ``intersects_first`` on a
``trimesh.ray.ray_triangle.RayMeshIntersector`` (its numpy engine), ratio in the same run;
and, for reference, through ``intersects_first`` of trimesh's embree wrapper
(``ray_pyembree``, what ``mesh.ray`` is with embreex). The scene: a 0.8 x 0.6 m table and
the five bundled objects of ``assets/`` standing on it; cameras from
:func:`meshgrasp.scene.camera.hemisphere_cameras` (seed 0). Goal: >= 20 views/s/core.

Section ``scenes``: scenes per second of :func:`meshgrasp.scene.generate.generate_scenes`
for 5-object scenes with 4 views and 200 grasps per object filtered in each scene, serial
and on a pool of 2 worker processes, wall and CPU time. Goal: >= 5 scenes/s on 2 cores.

Each section is a function returning its markdown (``SECTIONS``, in order); ``main`` runs
those asked for and writes them, one after another, to ``--markdown``.

  python benchmarks/scenes.py --markdown benchmarks/scenes_results.md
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
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from trimesh.ray.ray_triangle import RayMeshIntersector  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.mesh import surface  # noqa: E402
from meshgrasp.scene.camera import hemisphere_cameras  # noqa: E402
from meshgrasp.scene.render import (  # noqa: E402
    FIRST_OBJECT_ID,
    SUPPORT_ID,
    RenderScene,
    render_view,
)

ASSETS = ["mug", "box", "cylinder", "torus", "t_shape"]
TABLE = (0.8, 0.6, 0.04)
SPOTS = [(-0.2, -0.1), (0.0, -0.12), (0.2, -0.08), (-0.1, 0.12), (0.12, 0.12)]


def table_scene() -> tuple[RenderScene, int]:
    """The benchmark scene: the table (top at z = 0) and the five assets upright on it,
    and its face count."""
    table = trimesh.creation.box(extents=TABLE)
    meshes, poses = [table], [np.eye(4)]
    poses[0][2, 3] = -TABLE[2] / 2
    for name, (x, y) in zip(ASSETS, SPOTS, strict=True):
        mesh = trimesh.load(ROOT / "assets" / f"{name}.obj", force="mesh")
        pose = np.eye(4)
        pose[:3, 3] = (x, y, -mesh.bounds[0, 2])
        meshes.append(mesh)
        poses.append(pose)
    ids = [SUPPORT_ID] + [FIRST_OBJECT_ID + i for i in range(len(ASSETS))]
    scene = RenderScene(meshes, ids, poses)
    return scene, len(scene)


def _timed(fn: Callable[[], object]) -> tuple[object, float, float]:
    """``fn()``, its wall seconds and its CPU seconds (this process, all its threads)."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def bench_views(views: int = 40, stride: int = 16, chunk: int = 4096) -> str:
    """The ``views`` section (module docstring)."""
    t0 = time.perf_counter()
    scene, faces = table_scene()
    t_build = time.perf_counter() - t0
    cameras = hemisphere_cameras(views, rng=0)
    render_view(scene, cameras[0])  # build embree's scene once, as a scene's first view
    rendered, wall_fast, cpu_fast = _timed(lambda: [render_view(scene, c) for c in cameras])
    k = cameras[0].intrinsics
    rays = k.width * k.height
    hit = float(np.mean([(v.depth > 0).mean() for v in rendered]))  # type: ignore[attr-defined]

    wrapped = scene.mesh.ray  # trimesh's embree wrapper (ray_pyembree) with embreex
    wrapped.intersects_first(*cameras[0].rays())  # its BVH, built once
    cast = [c.rays() for c in cameras]
    faces_wrapped, wall_wrapped, cpu_wrapped = _timed(
        lambda: [wrapped.intersects_first(o, d) for o, d in cast])
    agree = min(float(np.mean(surface.first_faces(scene.mesh, o, d) == f))
                for (o, d), f in zip(cast, faces_wrapped, strict=True))  # type: ignore

    # the numpy engine on every stride-th image row of the first view, in chunks (a
    # whole image at once needs tens of GB), scaled to a whole view
    generic = RayMeshIntersector(scene.mesh)
    rows = (np.arange(k.height)[::stride, None] * k.width + np.arange(k.width)).reshape(-1)
    origins, directions = cast[0][0][rows], cast[0][1][rows]
    faces_generic, wall_generic, cpu_generic = _timed(lambda: np.concatenate([
        generic.intersects_first(origins[i:i + chunk], directions[i:i + chunk])
        for i in range(0, len(rows), chunk)]))
    agree = min(agree, float(np.mean(surface.first_faces(scene.mesh, origins, directions)
                                     == faces_generic)))
    scale = rays / len(rows)
    engine = surface.ray_engine_name(scene.mesh)
    head = (f"## Views: 640 x 480 depth + segmentation\n\n"
            f"Measured {time.strftime('%Y-%m-%d %H:%M')} on {platform.machine()} (Python "
            f"{platform.python_version()}, trimesh {trimesh.__version__}, ray engine "
            f"{engine}; one thread, BLAS pinned to it; the machine's 2 cores shared with "
            f"other jobs, load average {os.getloadavg()[0]:.1f} at the end, so the rates "
            "are per CPU second of this process (`time.process_time`), wall time beside). "
            f"The table and the 5 assets ({faces:,} faces), {views} cameras on the "
            f"hemisphere (seed 0), {rays:,} rays a view, {hit:.0%} of them hitting. "
            "`python benchmarks/scenes.py`.\n\n"
            "| how | views | CPU s / view | views / CPU s | rays / CPU s | ratio | "
            "wall s / view |\n|---|---|---|---|---|---|---|\n")
    rows_md = [
        ("`render_view`: one `first_faces` cast, float64 depth, segmentation", views,
         cpu_fast / views, wall_fast / views),
        ("trimesh `intersects_first`, its embree wrapper (`ray_pyembree`)", views,
         cpu_wrapped / views, wall_wrapped / views),
        (f"trimesh `intersects_first`, generic `RayMeshIntersector` (numpy engine; every "
         f"{stride}th row of view 0, {chunk:,} rays a call, scaled to a view)",
         f"1/{stride}", cpu_generic * scale, wall_generic * scale),
    ]
    base = cpu_fast / views
    body = "".join(f"| {name} | {n} | {cpu:.4f} | {1 / cpu:.3g} | {rays / cpu:,.0f} | "
                   f"{cpu / base:,.1f}x | {wall:.4f} |\n"
                   for name, n, cpu, wall in rows_md)
    foot = (f"\nBuilding the scene (concatenating {len(ASSETS) + 1} posed meshes): "
            f"{t_build * 1e3:.1f} ms, once per scene. Rays meeting the same first face in "
            f"`first_faces` and both baselines: {agree:.4%} (a ray through an edge that two "
            f"faces share may meet either). Goal >= 20 views per second per core: "
            f"{'met' if 1 / base >= 20 else 'NOT met'} ({1 / base:.1f}).\n")
    return head + body + foot


#: The objects of the ``scenes`` section (the sphere never rests: left out).
SCENE_ASSETS = ["mug", "box", "cylinder", "torus", "t_shape", "l_bracket"]


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its finished children (pool workers)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def bench_scenes(scenes: int = 20, workers: int = 2) -> str:
    """The ``scenes`` section: whole scenes per second, 5 objects, 4 views, the grasps of
    a 200-per-object dataset filtered in each scene, both files written; serial in this
    process and on a pool of ``workers`` processes. Rates per CPU second (this process and
    its workers together) stand beside wall time, as the views section does: the machine
    is shared."""
    import tempfile

    from meshgrasp.dataset import generate
    from meshgrasp.scene.generate import generate_scenes

    objects = [ROOT / "assets" / f"{name}.obj" for name in SCENE_ASSETS]
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        data = pathlib.Path(folder) / "grasps"
        generate(objects, data, grasps_per_object=200, executor="serial", progress=False)
        for executor, count in (("serial", 1), ("process", workers)):
            out = pathlib.Path(folder) / f"scenes-{executor}"
            wall, cpu = time.perf_counter(), _cpu_seconds()
            summary = generate_scenes(objects, out, count=scenes, objects_per_scene=(5, 5),
                                      views=4, grasps=str(data), executor=executor,
                                      workers=count, progress=False)
            rows.append((executor, count, time.perf_counter() - wall, _cpu_seconds() - cpu,
                         summary))
        same = all((pathlib.Path(folder) / "scenes-serial" / sub / p.name).read_bytes()
                   == p.read_bytes()
                   for sub in ("scenes", "scene_contacts")
                   for p in (pathlib.Path(folder) / "scenes-process" / sub).iterdir())
    load = os.getloadavg()[0]
    head = ("## Scenes: 5 objects, 4 views, 200 grasps per object filtered\n\n"
            f"Measured {time.strftime('%Y-%m-%d %H:%M')} on {platform.machine()} (load "
            f"average {load:.1f} at the end on the 2 shared cores): `generate_scenes` of "
            f"{scenes} scenes over {len(SCENE_ASSETS)} assets ({', '.join(SCENE_ASSETS)}), "
            "5 objects a scene, 4 views of 640 x 480, each object's 200 grasps read from a "
            "dataset (made first, not timed) and filtered against the table and the other "
            "objects, both files written; from the call to its return, loading the objects, "
            "their placements and a pool's start-up included. CPU seconds are this "
            "process's and its workers' together. "
            "`python benchmarks/scenes.py --section scenes`.\n\n"
            "| executor | workers | wall s | scenes / wall s | CPU s | scenes / CPU s | "
            "grasps kept / scene | removed by the table, by objects / scene |\n"
            "|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {ex} | {n} | {w:.1f} | {scenes / w:.2f} | {c:.1f} | {scenes / c:.2f} | "
        f"{sm.grasps / scenes:.0f} | {sm.removed['support'] / scenes:.0f}, "
        f"{sm.removed['objects'] / scenes:.0f} |\n" for ex, n, w, c, sm in rows)
    per_cpu = scenes / rows[-1][3]
    two = workers * per_cpu
    foot = (f"\nOn {workers} cores of their own the pool run's CPU time gives "
            f"{two:.2f} scenes/s ({workers} x {per_cpu:.2f} per CPU second); measured "
            f"here, on cores shared with other work, {scenes / rows[-1][2]:.2f}. Goal "
            f">= 5 scenes/s on 2 cores: {'met' if two >= 5 else 'NOT met'}. The pool's "
            f"files are byte-identical to the serial run's: {'yes' if same else 'NO'}.\n")
    return head + body + foot


#: The sections, in order: (name, function returning its markdown).
SECTIONS: list[tuple[str, Callable[[argparse.Namespace], str]]] = [
    ("views", lambda args: bench_views(args.views, args.stride, args.chunk)),
    ("scenes", lambda args: bench_scenes(args.scenes, args.workers)),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--views", type=int, default=40, help="views rendered (section views)")
    parser.add_argument("--stride", type=int, default=16,
                        help="the numpy engine casts every STRIDE-th row of one view "
                             "(a whole view takes minutes)")
    parser.add_argument("--chunk", type=int, default=4096,
                        help="rays per call of the numpy engine's intersects_first")
    parser.add_argument("--scenes", type=int, default=120,
                        help="scenes made per run (section scenes)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the pool run (section scenes)")
    parser.add_argument("--section", action="append", choices=[n for n, _ in SECTIONS],
                        help="run only these sections (default: all)")
    parser.add_argument("--markdown", type=pathlib.Path)
    args = parser.parse_args()
    if surface.ray_engine_name(trimesh.creation.box()) != "ray_pyembree":
        sys.exit("embreex is not installed here: this benchmark measures the embree path")
    chosen = args.section or [n for n, _ in SECTIONS]
    parts = [fn(args) for name, fn in SECTIONS if name in chosen]
    text = "# Scenes: rendering views and making scenes\n\n" + "\n".join(parts)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
