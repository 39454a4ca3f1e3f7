"""Scenes: how fast meshgrasp renders what a camera sees (and, in a later section, how fast
it makes whole scenes).

Section ``views``: views per second of a 640 x 480 depth image plus instance segmentation
(:func:`meshgrasp.scene.render.render_view`, one batched embree cast per view through
:func:`meshgrasp.mesh.surface.first_faces`) on one core, against casting the same rays one
view at a time through trimesh's generic ``intersects_first`` on a
``trimesh.ray.ray_triangle.RayMeshIntersector`` (its numpy engine), ratio in the same run;
and, for reference, through ``intersects_first`` of trimesh's embree wrapper
(``ray_pyembree``, what ``mesh.ray`` is with embreex). The scene: a 0.8 x 0.6 m table and
the five bundled objects of ``assets/`` standing on it; cameras from
:func:`meshgrasp.scene.camera.hemisphere_cameras` (seed 0). Goal: >= 20 views/s/core.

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


#: The sections, in order: (name, function returning its markdown).
SECTIONS: list[tuple[str, Callable[[argparse.Namespace], str]]] = [
    ("views", lambda args: bench_views(args.views, args.stride, args.chunk)),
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
