"""The training-data recipe of the README and docs/interop.md, run small: generate with
negatives, then read the files with ACRONYM's and GraspGen's loader conventions."""

from __future__ import annotations

import json
import math
import os

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main

GRASPS = 20
NEGATIVES = 0.3
LABEL = "grasps/qualities/flex/object_in_gripper"


pytestmark = pytest.mark.slow  # end to end: generate, export, read back


@pytest.fixture(scope="module")
def recipe(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recipe")
    meshes = tmp / "meshes"
    meshes.mkdir()
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(meshes / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.08, sections=32).export(
        meshes / "can.obj")
    out = tmp / "data"
    assert main(["generate", str(meshes), "--out", str(out), "--grasps-per-object",
                 str(GRASPS), "--negatives", str(NEGATIVES), "--no-progress"]) == 0
    assert main(["export", str(out), "--graspgen", str(out / "graspgen")]) == 0
    return out


@pytest.mark.parametrize("key", ["box", "can"])
def test_acronym_and_graspgen_readings_give_the_same_grasps_with_negatives(recipe, key):
    manifest = json.loads((recipe / "manifest.json").read_text())
    root = manifest["mesh_root"]
    assert manifest["object_in_gripper"] == "analytic:force_closure"
    with h5py.File(recipe / "grasps" / f"{key}.h5", "r") as f:  # ACRONYM's conventions
        T = f["grasps/transforms"][()]
        label = f[LABEL][()].astype(bool)
        source = f[LABEL].attrs["source"]
        closure = f["grasps/qualities/force_closure"][()]
        mesh = trimesh.load(os.path.join(root, f["object/file"][()].decode()))
        mesh.apply_scale(f["object/scale"][()])
    g = json.loads((recipe / "graspgen" / f"{key}.json").read_text())  # GraspGen's
    np.testing.assert_array_equal(np.asarray(g["grasps"]["transforms"]), T)
    np.testing.assert_array_equal(np.asarray(g["grasps"]["object_in_gripper"], bool), label)
    gg_mesh = trimesh.load(os.path.join(root, g["object"]["file"]))
    assert g["object"]["file"] == f"{key}.obj" and len(gg_mesh.faces) == len(mesh.faces)
    assert source == "analytic:force_closure"
    np.testing.assert_array_equal(label, closure)
    assert T.shape == (GRASPS, 4, 4)
    negatives = T[~label]
    assert len(negatives) >= math.ceil(NEGATIVES * GRASPS)  # issue 10: >= 25 %, and >= 5
    assert mesh.is_watertight
