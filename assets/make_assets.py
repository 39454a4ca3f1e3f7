"""Make the bundled objects in assets/: primitives and a few concave shapes, in metres.

Run from anywhere: ``python assets/make_assets.py [--out DIR]``. The script is
deterministic (fixed tessellations, manifold3d booleans, 8-digit OBJ output), so running it
again rewrites byte-identical files. Every mesh is checked watertight before it is written.

All objects are made here and are under the project's licence (MIT); see assets/README.md.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
import trimesh

HERE = pathlib.Path(__file__).resolve().parent


def _box(extents, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents,
                                transform=trimesh.transformations.translation_matrix(center))


def make_box() -> trimesh.Trimesh:
    """A 6 x 4 x 10 cm box centred at the origin."""
    return _box((0.06, 0.04, 0.10))


def make_cylinder() -> trimesh.Trimesh:
    """A cylinder of radius 3 cm and height 10 cm about z, centred at the origin."""
    return trimesh.creation.cylinder(radius=0.03, height=0.10, sections=48)


def make_sphere() -> trimesh.Trimesh:
    """A sphere of radius 3 cm (icosphere, 3 subdivisions, 642 vertices)."""
    return trimesh.creation.icosphere(subdivisions=3, radius=0.03)


def make_mug() -> trimesh.Trimesh:
    """An 8 cm tall mug: outer radius 3.5 cm, 4 mm wall, 6 mm floor, a ring handle on +x.

    Built as (outer cylinder U torus handle) minus the inner cylinder, so the part of the
    handle ring that would reach into the cup is cut away and the result is one watertight
    solid. The base sits on z = 0.
    """
    height, radius, wall, floor = 0.08, 0.035, 0.004, 0.006
    outer = trimesh.creation.cylinder(
        radius=radius, height=height, sections=64,
        transform=trimesh.transformations.translation_matrix((0, 0, height / 2)))
    inner_height = height - floor + 0.01  # pokes out of the top so the cup is open
    inner = trimesh.creation.cylinder(
        radius=radius - wall, height=inner_height, sections=64,
        transform=trimesh.transformations.translation_matrix(
            (0, 0, floor + inner_height / 2)))
    # Handle: a torus in the xz plane (axis along y), centred on the wall at +x.
    handle_transform = trimesh.transformations.concatenate_matrices(
        trimesh.transformations.translation_matrix((radius, 0, height / 2)),
        trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    handle = trimesh.creation.torus(major_radius=0.022, minor_radius=0.005,
                                    major_sections=48, minor_sections=16,
                                    transform=handle_transform)
    solid = trimesh.boolean.union([outer, handle], engine="manifold")
    return trimesh.boolean.difference([solid, inner], engine="manifold")


def make_l_bracket() -> trimesh.Trimesh:
    """An L-bracket: a 8 x 3 x 1 cm foot and a 1 x 3 x 6 cm upright, 1 cm stock."""
    foot = _box((0.08, 0.03, 0.01), center=(0.04, 0.0, 0.005))
    upright = _box((0.01, 0.03, 0.06), center=(0.005, 0.0, 0.03))
    return trimesh.boolean.union([foot, upright], engine="manifold")


def make_t_shape() -> trimesh.Trimesh:
    """A T: an 8 x 2 x 2 cm bar on top of a 2 x 2 x 6 cm stem (total height 8 cm)."""
    bar = _box((0.08, 0.02, 0.02), center=(0.0, 0.0, 0.07))
    stem = _box((0.02, 0.02, 0.06), center=(0.0, 0.0, 0.03))
    return trimesh.boolean.union([bar, stem], engine="manifold")


def make_torus() -> trimesh.Trimesh:
    """A ring: major radius 3 cm, tube radius 8 mm, about z."""
    return trimesh.creation.torus(major_radius=0.03, minor_radius=0.008,
                                  major_sections=48, minor_sections=16)


MAKERS = {
    "box": make_box,
    "cylinder": make_cylinder,
    "sphere": make_sphere,
    "mug": make_mug,
    "l_bracket": make_l_bracket,
    "t_shape": make_t_shape,
    "torus": make_torus,
}


def write_assets(out_dir: pathlib.Path) -> list[pathlib.Path]:
    """Make every object and write ``out_dir/<name>.obj``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in MAKERS.items():
        mesh = make()
        mesh.merge_vertices()
        if not mesh.is_watertight or not mesh.is_winding_consistent or mesh.volume <= 0:
            raise RuntimeError(f"{name}: not a watertight, outward-wound solid")
        text = trimesh.exchange.obj.export_obj(mesh, include_normals=False, digits=8,
                                               header=f"meshgrasp assets/{name}.obj, metres")
        path = out_dir / f"{name}.obj"
        path.write_text(text)
        written.append(path)
        lo, hi = mesh.bounds
        size = " x ".join(f"{100 * s:.1f}" for s in hi - lo)
        print(f"{path.name:16s} {len(mesh.faces):6d} faces  {size} cm  "
              f"volume {1e6 * mesh.volume:.1f} cm^3")
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=HERE,
                        help="folder to write the meshes to (default: assets/)")
    write_assets(parser.parse_args().out)


if __name__ == "__main__":
    main()
