"""Issue 22's done-when: a folder of 10 PyBullet-style ``.urdf`` objects generates with the
sizes their URDFs state (mesh files in other units, each URDF's ``scale`` bringing them to
metres) and no size warning, and records each URDF's mass."""

from __future__ import annotations

import logging
import pathlib

import pytest
import trimesh

from meshgrasp.dataset import generate
from meshgrasp.formats.graspfile import read_grasp_file

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"

#: (asset, URDF scale, mass in kg): ten objects, PyBullet's 0.015 and other scales.
TEN = [("box.obj", 0.015, 0.1), ("cylinder.obj", 0.015, 0.2), ("mug.obj", 0.01, 0.3),
       ("sphere.obj", 0.02, 0.1), ("torus.obj", 0.05, 0.15), ("t_shape.obj", 0.015, 0.25),
       ("l_bracket.obj", 0.001, 0.4), ("box.obj", 0.1, 0.5), ("mug.obj", 0.015, 0.05),
       ("cylinder.obj", 0.0254, 0.12)]


@pytest.mark.slow  # generate over ten objects
def test_ten_urdfs_generate_at_their_stated_sizes_and_masses(tmp_path, caplog,
                                                              pybullet_urdf_writer):
    folder = tmp_path / "random_urdfs"
    for i, (asset, scale, mass) in enumerate(TEN):
        pybullet_urdf_writer(folder, f"{i:03d}", asset, scale=scale, mass=mass)
    out = tmp_path / "data"
    with caplog.at_level(logging.WARNING):
        summary = generate([folder], out, grasps_per_object=2, executor="serial",
                           progress=False)
    assert summary.done == 10 and not summary.failures
    assert "scale=" not in caplog.text  # no size warning: each URDF's scale applied
    for i, (asset, scale, mass) in enumerate(TEN):
        info = read_grasp_file(out / "grasps" / f"{i:03d}__{i:03d}.h5").object_info
        assert info["description"]["mesh_scales"] == [[scale, scale, scale]]
        assert info["mass"] == pytest.approx(mass)
        # the asset's own volume in m^3: a wrong scale would be off by its cube
        volume = trimesh.load(ASSETS / asset, force="mesh").volume
        assert info["volume"] == pytest.approx(volume, rel=1e-3), asset
