"""``meshgrasp sample`` on primitives written to temporary files."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


def test_sample_prints_its_summary_and_writes_an_hdf5_file(box_file, tmp_path, capsys):
    from meshgrasp.formats.graspfile import read_grasp_file

    out = tmp_path / "box.h5"
    assert main(["sample", str(box_file), "--count", "20", "--seed", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for words in ("candidates tried", "collision-free", "force closure", "epsilon",
                  "median", "seconds", "collision", "scoring", str(out)):
        assert words in text
    f = read_grasp_file(out)
    assert len(f.grasps) == 20
    assert np.all(np.diff(f.grasps.epsilon) <= 0)  # written best first
    assert f.gripper["max_width"] == pytest.approx(0.08)
    assert f.params["seed"] == 1 and f.params["friction"] == 0.5


def test_json_summary_counts_and_same_seed_same_file(box_file, tmp_path, capsys):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    args = ["sample", str(box_file), "--count", "15", "--friction", "0.4", "--num-edges",
            "6", "--torsion", "0.002", "--max-width", "0.07", "--json"]
    assert main(args + ["--out", str(a)]) == 0
    summary = json.loads(capsys.readouterr().out)
    counts = summary["counts"]
    assert counts["returned"] == 15
    assert counts["candidates"] >= counts["collision_free"] >= counts["returned"]
    assert summary["torsion"] == 0.002 and summary["gripper"]["max_width"] == 0.07
    assert set(summary["epsilon"]) == {"min", "q25", "median", "q75", "max"}
    assert main(args + ["--out", str(b)]) == 0
    with np.load(a) as fa, np.load(b) as fb:
        np.testing.assert_array_equal(fa["poses"], fb["poses"])
        assert fa["widths"].max() <= 0.07
        assert json.loads(str(fa["gripper"]))["max_width"] == 0.07


def test_gripper_option_takes_presets_and_json(box_file, capsys):
    assert main(["sample", str(box_file), "--count", "5", "--gripper", "robotiq-2f85",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gripper"]["max_width"] == 0.085
    assert main(["sample", str(box_file), "--count", "5", "--gripper",
                 '{"max_width": 0.06}', "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gripper"]["max_width"] == 0.06


@pytest.mark.parametrize("extra, name", [
    (["--friction", "0"], "--friction"),
    (["--count", "0"], "--count"),
    (["--num-edges", "2"], "--num-edges"),
    (["--max-width", "-1"], "--max-width"),
    (["--gripper", "nope"], "--gripper"),
    (["--scale", "0"], "--scale"),
])
def test_bad_options_exit_2_naming_them(box_file, capsys, extra, name):
    assert main(["sample", str(box_file), *extra]) == 2
    err = capsys.readouterr().err
    assert f"error: {name} " in err  # the option, as it was typed


@pytest.mark.parametrize("extra, words", [
    (["--count", "0"], "--count must be >= 1, got 0"),
    (["--friction", "nan"], "--friction must be finite and > 0, got nan"),
    (["--torsion", "-1"], "--torsion must be finite and >= 0 (metres), got -1.0"),
    (["--num-edges", "2"], "--num-edges must be >= 3, got 2"),
    (["--approach-angles", "0"], "--approach-angles must be >= 1, got 0"),
    (["--negatives", "1.5"], "--negatives must be a fraction in [0, 1], got 1.5"),
])
def test_sampler_options_are_refused_before_the_mesh_is_read(tmp_path, capsys, extra,
                                                             words):
    damaged = tmp_path / "damaged.obj"
    damaged.write_text("not a mesh")
    assert main(["sample", str(damaged), *extra]) == 2
    assert capsys.readouterr().err == f"meshgrasp sample: error: {words}\n"
    assert main(["sample", str(damaged)]) == 2  # the mesh's own error without them
    assert "damaged.obj" in capsys.readouterr().err


@pytest.mark.parametrize("option, name, words", [
    ("--out", "grasps.json", "--out must name a .h5, .hdf5 or .npz file"),
    ("--rrd", "view.txt", "--rrd must name an .rrd file"),
])
def test_an_output_name_the_writer_does_not_make_is_refused_before_the_mesh_is_read(
        tmp_path, capsys, option, name, words):
    damaged = tmp_path / "damaged.obj"
    damaged.write_text("not a mesh")
    assert main(["sample", str(damaged), option, str(tmp_path / name)]) == 2
    assert capsys.readouterr().err.startswith(f"meshgrasp sample: error: {words}, got ")
    assert not (tmp_path / name).exists()


def test_missing_mesh_exits_2(tmp_path, capsys):
    assert main(["sample", str(tmp_path / "none.obj")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_folder_given_as_the_mesh_is_pointed_to_generate(tmp_path, capsys):
    assert main(["sample", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (f"meshgrasp sample: error: MESH: {tmp_path} is a folder, "
                                       f"not a mesh file (for every mesh in it: meshgrasp "
                                       f"generate {tmp_path} --out DIR)\n")


def test_rrd_option_saves_a_recording(box_file, tmp_path, capsys):
    import rerun as rr
    rrd = tmp_path / "box.rrd"
    assert main(["sample", str(box_file), "--count", "5", "--rrd", str(rrd)]) == 0
    assert rrd.is_file() and rrd.stat().st_size > 0
    assert str(rrd) in capsys.readouterr().out
    # A recording of this object and its grasps, not just some bytes.
    entities = {c.entity_path for c in rr.chunk.RrdReader(rrd).stream().collect().stream()}
    assert {"/world/object/mesh", "/world/grasps/forks", "/world/selected",
            "/scores/epsilon"} <= entities


def test_help_teaches_units_defaults_and_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["sample", "--help"])
    text = capsys.readouterr().out
    for words in ("metres", "default 0.5", "Example", "--count", "approaches", "seed"):
        assert words in text


def test_summary_names_the_characteristic_length_extents_and_what_each_total_covers(
        box_file, capsys):
    assert main(["sample", str(box_file), "--count", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["extents"] == pytest.approx([0.05, 0.04, 0.1])
    seconds = summary["seconds"]
    assert {"load", "sampler_total", "total"} <= set(seconds)
    assert seconds["total"] >= seconds["load"] + seconds["sampler_total"]
    assert main(["sample", str(box_file), "--count", "3"]) == 0
    text = capsys.readouterr().out
    rho = f"{summary['characteristic_length']:.3g}"
    assert f"characteristic length {rho} m, extents 0.05 x 0.04 x 0.1 m)" in text
    assert " size " not in text
    assert "sampler total" in text and "load" in text


def test_no_grasps_found_exits_3_and_still_writes_the_file(tmp_path, capsys):
    from meshgrasp.formats.graspfile import read_grasp_file

    big = tmp_path / "big.obj"  # wider than the gripper opens, every way
    trimesh.creation.box(extents=[0.3, 0.3, 0.3]).export(big)
    out = tmp_path / "big.h5"
    assert main(["sample", str(big), "--count", "5", "--out", str(out)]) == 3
    assert "no grasps found on big (exit status 3)" in capsys.readouterr().err
    assert len(read_grasp_file(out).grasps) == 0
