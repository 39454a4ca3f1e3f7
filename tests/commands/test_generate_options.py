"""``meshgrasp generate`` takes the sampler options ``sample`` takes, with one default count."""

from __future__ import annotations

import argparse
import json
import pathlib
import shutil

import h5py
import pytest

from meshgrasp import cli
from meshgrasp.cli import main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _defaults(command: str) -> dict:
    sub = next(a for a in cli.build_parser()._actions if a.dest == "command").choices[command]
    return {a.dest: a.default for a in sub._actions if a.help != argparse.SUPPRESS}


def test_sample_view_and_generate_default_to_the_same_count():
    counts = {_defaults("sample")["count"], _defaults("view")["count"],
              _defaults("generate")["grasps_per_object"]}
    assert counts == {200}


def test_generate_passes_the_sampler_options_into_every_file(tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    shutil.copy(ROOT / "assets" / "box.obj", meshes / "box.obj")
    out = tmp_path / "data"
    assert main(["generate", str(meshes), "--out", str(out), "--grasps-per-object", "5",
                 "--executor", "serial", "--no-progress", "--approach-angles", "4",
                 "--num-edges", "6", "--torsion", "0.002", "--max-width", "0.07",
                 "--density", "500"]) == 0
    params = json.loads((out / "manifest.json").read_text())["params"]
    assert params["sampler_options"] == {"approach_angles": 4, "num_edges": 6,
                                         "torsion": 0.002}
    assert params["gripper"]["max_width"] == 0.07 and params["density"] == 500
    with h5py.File(out / "grasps" / "box.h5", "r") as f:
        stored = json.loads(f["meta/params"][()])
        assert stored["sampler_options"]["approach_angles"] == 4
        assert f["gripper/max_width"][()] == 0.07
        assert f["object/density"][()] == 500.0
        assert (f["grasps/widths"][()] <= 0.07).all()


@pytest.mark.parametrize("option, value", [("--approach-angles", "4"),
                                           ("--max-width", "0.05")])
def test_jaw_options_with_the_contacts_sampler_are_refused(tmp_path, capsys, option, value):
    status = main(["generate", str(ROOT / "assets" / "box.obj"), "--out", str(tmp_path / "d"),
                   "--sampler", "contacts", "--no-progress", option, value])
    assert status != 0
    assert option in capsys.readouterr().err


def test_a_bad_num_edges_is_refused_before_the_run(tmp_path, capsys):
    status = main(["generate", str(ROOT / "assets" / "box.obj"), "--out", str(tmp_path / "d"),
                   "--no-progress", "--num-edges", "2"])
    assert status != 0 and "--num-edges" in capsys.readouterr().err
    assert not (tmp_path / "d" / "grasps" / "box.h5").exists()
