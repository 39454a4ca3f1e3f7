"""Exports read the way GraspGen, GraspNet and DuckDB users read them, frames checked
numerically against the stored contacts."""

from __future__ import annotations

import json
import pathlib
import shlex
import shutil
import subprocess
import sys

import numpy as np
import pytest

from meshgrasp import dataset
from meshgrasp.cli import main
from meshgrasp.dataset.exports import (
    GRASPNET_FROM_BASE,
    check_export_outputs,
    export_files,
    export_graspgen,
    export_graspnet,
    graspnet_array,
    graspnet_depth,
)
from meshgrasp.formats.graspfile import read_grasp_file
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

ROOT = pathlib.Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"
GRASPS = 40


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    base = tmp_path_factory.mktemp("exports")
    meshes = base / "meshes"
    meshes.mkdir()
    for name in ("mug.obj", "box.obj"):
        shutil.copy(ASSETS / name, meshes / name)
    # 8 approach angles (the default): several grasps per contact pair
    dataset.generate(meshes, base / "data", grasps_per_object=GRASPS, seed=5,
                     executor="serial", progress=False, sampler_options={"approach_angles": 8})
    return base


def _stored(data: pathlib.Path, key: str):
    return read_grasp_file(data / "data" / "grasps" / f"{key}.h5")


def test_graspgen_json_has_graspgens_keys_shapes_and_base_frame(data, tmp_path):
    files = export_graspgen(data / "data", tmp_path / "gg")
    assert [f.name for f in files] == ["box.json", "mug.json"]
    for f in files:
        # read as GraspGen's docs read it
        grasps_dict = json.loads(f.read_text())
        object_file = grasps_dict["object"]["file"]
        object_scale = grasps_dict["object"]["scale"]
        grasps = np.array(grasps_dict["grasps"]["transforms"])
        grasp_mask = np.array(grasps_dict["grasps"]["object_in_gripper"])
        contacts = np.array(grasps_dict["grasps"]["contact_locations"])
        assert grasp_mask.dtype == bool and grasps.shape == (len(grasp_mask), 4, 4)
        assert contacts.shape == (len(grasps), 2, 3)
        assert len(grasps[grasp_mask]) + len(grasps[~grasp_mask]) == len(grasps)
        assert object_file == f.stem + ".obj" and object_scale == 1.0
        assert (data / "meshes" / object_file).is_file()  # relative to the mesh root
        stored = _stored(data, f.stem)
        np.testing.assert_array_equal(grasps, stored.grasps.poses)
        np.testing.assert_array_equal(grasp_mask, stored.success)
        # base frame: the contacts lie at (-+w/2, 0, depth) with GraspGen's Franka depth
        # (0.10527 m) within 2 mm of ours
        inv = np.linalg.inv(grasps)
        local = np.einsum("nij,nkj->nki", inv[:, :3, :3], contacts) + inv[:, None, :3, 3]
        np.testing.assert_allclose(local[..., 2], 0.1034, atol=1e-9)
        assert abs(0.1034 - 0.10527) < 0.002
        np.testing.assert_allclose(local[..., 1], 0.0, atol=1e-9)
        np.testing.assert_allclose(local[:, 1, 0] - local[:, 0, 0], stored.grasps.widths,
                                   atol=1e-9)


def test_graspnet_arrays_have_17_floats_in_graspnets_frame(data, tmp_path):
    files = export_graspnet(data / "data", tmp_path / "gn")
    ids = json.loads((tmp_path / "gn" / "objects.json").read_text())["objects"]
    gripper = ParallelJawGripper()
    for object_id, f in enumerate(files):
        arr = np.load(f)
        stored = _stored(data, f.stem).grasps
        assert arr.shape == (len(stored), 17) and arr.dtype == np.float64
        assert ids[object_id]["key"] == f.stem and ids[object_id]["file"] == f.stem + ".obj"
        score, width, height, depth = arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3]
        rot, trans = arr[:, 4:13].reshape(-1, 3, 3), arr[:, 13:16]
        np.testing.assert_array_equal(arr[:, 16], object_id)
        np.testing.assert_array_equal(score, stored.epsilon)
        np.testing.assert_allclose(width, stored.widths)
        assert np.all(depth == graspnet_depth(gripper)) and np.all(height == gripper.finger_width)
        np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
        # GraspNet: width along y, approach along x, and the jaws close depth beyond the
        # translation (graspnetAPI's eval_utils.collision_detection centres its dex-net
        # grasp at translation + depth * x): that line passes through the contacts
        centre = trans + depth[:, None] * rot[:, :, 0]
        np.testing.assert_allclose(centre, stored.contacts.mean(axis=1), atol=1e-9)
        closing = stored.contacts[:, 1] - stored.contacts[:, 0]
        np.testing.assert_allclose(rot[:, :, 1], closing / stored.widths[:, None], atol=1e-9)
        np.testing.assert_allclose(rot[:, :, 0], stored.poses[:, :3, 2], atol=1e-12)
        # in GraspNet's frame the contacts sit at (depth, -+w/2, 0)
        local = np.einsum("nji,nkj->nki", rot, stored.contacts - trans[:, None])
        np.testing.assert_allclose(local[:, :, 0], np.stack([depth, depth], 1), atol=1e-9)
        np.testing.assert_allclose(local[:, :, 2], 0.0, atol=1e-9)
        np.testing.assert_allclose(local[:, 1, 1], width / 2, atol=1e-9)
    assert np.allclose(GRASPNET_FROM_BASE @ GRASPNET_FROM_BASE.T, np.eye(3))


def test_graspnets_box_gripper_at_each_exported_row_has_its_palm_at_our_finger_bases(
        data, tmp_path):
    # graspnetAPI's eval_utils.collision_detection models the gripper in the grasp's frame
    # as fingers from x = -depth_base (0.02 m) to x = depth, 0.01 m thick beyond |y| = w/2,
    # and a bottom (palm) box at x in (-(depth_base + 0.01), -depth_base) between them,
    # 0.02 m high: a grasp whose object lies there is counted a collision
    import trimesh

    depth_base, finger, height = 0.02, 0.01, 0.02
    gripper = ParallelJawGripper()
    for f in export_graspnet(data / "data", tmp_path / "gn"):
        arr = np.load(f)
        stored = _stored(data, f.stem).grasps
        rot, trans, width = arr[:, 4:13].reshape(-1, 3, 3), arr[:, 13:16], arr[:, 1]
        # its palm's front face, in our base frame, is our fingers' base
        palm = trans - depth_base * rot[:, :, 0]
        inv = np.linalg.inv(stored.poses)
        z = np.einsum("nj,nj->n", inv[:, 2, :3], palm) + inv[:, 2, 3]
        np.testing.assert_allclose(
            z, gripper.tcp_offset + gripper.contact_depth - gripper.finger_length, atol=1e-9)
        # so no point of the object lies in its palm box: our hand misses the object
        points, _ = trimesh.sample.sample_surface_even(
            trimesh.load(data / "meshes" / f"{f.stem}.obj"), 4000, seed=1)
        target = np.matmul(points[None] - trans[:, None], rot)
        in_palm = ((np.abs(target[..., 2]) < height / 2)
                   & (np.abs(target[..., 1]) < width[:, None] / 2 + finger)
                   & (target[..., 0] > -(depth_base + finger)) & (target[..., 0] < -depth_base))
        assert not in_palm.any()


def test_graspnet_rotation_is_written_once_and_reads_back_what_export_writes():
    from meshgrasp.formats.posefiles import GRASPNET_AXES, poses_from_graspnet

    np.testing.assert_array_equal(GRASPNET_FROM_BASE, GRASPNET_AXES.T)
    assert not GRASPNET_FROM_BASE.flags.writeable and not GRASPNET_AXES.flags.writeable
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    ours = q * np.sign(np.linalg.det(q))  # a proper rotation
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = ours, [0.1, -0.2, 0.3]
    g = ParallelJawGripper()
    rows = graspnet_array(pose[None], [g.tcp_offset], [0.04], [0.9],
                          depth=g.contact_depth, height=g.finger_width, object_id=3)
    np.testing.assert_allclose(poses_from_graspnet(rows, g)[0], pose, atol=1e-12)


def test_filters_keep_closure_and_large_epsilon_only(data, tmp_path):
    table = dataset.load(data / "data")
    e = float(np.median(table["epsilon"][table["force_closure"]]))
    files = export_graspnet(data / "data", tmp_path / "f", min_epsilon=e)
    kept = np.concatenate([np.load(f) for f in files])
    assert len(kept) == int(np.sum(table["epsilon"] >= e)) and np.all(kept[:, 0] >= e)
    gg = export_graspgen(data / "data", tmp_path / "g", only_closure=True)
    n = sum(len(json.loads(f.read_text())["grasps"]["transforms"]) for f in gg)
    assert n == int(table["force_closure"].sum())
    with pytest.raises(ValueError, match="min_epsilon"):
        export_graspgen(data / "data", tmp_path / "h", min_epsilon=-1.0)


def test_pairs_share_their_epsilon_and_contacts(data):
    table = dataset.load(data / "data")
    for key in ("box", "mug"):
        sel = table["object"] == key
        pair, eps, contacts = table["pair"][sel], table["epsilon"][sel], table["contacts"][sel]
        assert pair[0] == 0 and len(np.unique(pair)) < len(pair)  # approach angles share
        assert np.all(np.diff(np.maximum.accumulate(pair)) <= 1)  # first-appearance order
        for p in np.unique(pair):
            rows = pair == p
            assert len(np.unique(eps[rows])) == 1
            assert len(np.unique(contacts[rows].reshape(rows.sum(), -1), axis=0)) == 1


def test_parquet_metadata_names_frame_units_gripper_and_mesh_root(data, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = dataset.export_parquet(data / "data", tmp_path / "g.parquet")
    table = pq.read_table(path)
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert meta["meshgrasp:frame"].startswith("object-from-gripper-base")
    assert meta["meshgrasp:units"].startswith("metres")
    assert json.loads(meta["meshgrasp:gripper"])["tcp_offset"] == pytest.approx(0.1034)
    assert meta["meshgrasp:mesh_root"] == str((data / "meshes").resolve())
    assert meta["meshgrasp:object_in_gripper"] == "analytic:force_closure"
    assert table.schema.field("pose").type == pa.list_(pa.float64(), 16)
    assert table.schema.field("pair").type == pa.int64()


@pytest.mark.slow
def test_duckdb_reads_poses_as_16_element_arrays_and_runs_the_help_examples(data, tmp_path,
                                                                           capsys):
    import duckdb
    path = dataset.export_parquet(data / "data", tmp_path / "grasps.parquet")
    rows = duckdb.sql(f"SELECT pose::DOUBLE[16] AS pose, typeof(pose::DOUBLE[16]) "
                      f"FROM '{path}'").fetchall()
    assert {r[1] for r in rows} == {"DOUBLE[16]"}
    table = dataset.load(data / "data")
    np.testing.assert_array_equal(np.array([r[0] for r in rows]),
                                  table["pose"].reshape(-1, 16))
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    examples = [ln.strip() for ln in capsys.readouterr().out.splitlines()
                if ln.strip().startswith('python -c "import duckdb')]
    assert len(examples) == 2
    for line in examples:
        argv = shlex.split(line.replace("data/grasps.parquet", str(path)))
        argv[0] = sys.executable
        done = subprocess.run(argv, capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert "object" in done.stdout or "pose" in done.stdout


def test_cli_export_writes_every_format_and_needs_one(data, tmp_path, capsys):
    out = data / "data"
    assert main(["export", str(out), "--graspgen", str(tmp_path / "gg"), "--graspnet",
                 str(tmp_path / "gn"), "--parquet", str(tmp_path / "t.parquet"),
                 "--only-closure"]) == 0
    text = capsys.readouterr().out
    assert "2 GraspGen files" in text and "2 GraspNet arrays" in text
    assert main(["export", str(out)]) != 0
    assert "--parquet" in capsys.readouterr().err


def test_export_files_are_the_files_each_export_writes(data, tmp_path):
    out = data / "data"
    for name, export in (("graspgen", export_graspgen), ("graspnet", export_graspnet)):
        folder = tmp_path / name
        export(out, folder)
        assert sorted(export_files(out, folder, name)) == sorted(folder.iterdir())
    with pytest.raises(ValueError, match="export must be one of graspgen, graspnet"):
        export_files(out, tmp_path, "parquet")


@pytest.mark.parametrize("outputs, blamed, other", [
    ({"graspnet": "gn", "parquet": "gn/objects.json"}, "parquet", "graspnet"),
    ({"graspgen": "gg", "parquet": "gg/box.json"}, "parquet", "graspgen"),
    ({"graspnet": "gn", "parquet": "gn"}, "parquet", "graspnet"),  # a file for the folder
    ({"graspgen": "p/gg", "parquet": "p"}, "parquet", "graspgen"),  # a file above it
    ({"graspgen": "x", "graspnet": "x/mug.json"}, "graspnet", "graspgen"),
])
def test_exports_over_one_path_are_refused_before_anything_is_written(
        data, tmp_path, capsys, outputs, blamed, other):
    args = ["export", str(data / "data")]
    for name, where in outputs.items():
        args += [f"--{name}", str(tmp_path / where)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--{blamed}: cannot write" in err, err
    assert f"--{other} is writing" in err, err
    assert list(tmp_path.iterdir()) == []


def test_pose_exports_of_contact_sets_are_refused_before_the_parquet_is_written(
        data, tmp_path, capsys):
    shutil.copytree(data / "data", tmp_path / "data")
    manifest = json.loads((tmp_path / "data" / "manifest.json").read_text())
    manifest["params"]["sampler"] = "contacts"  # what generate --sampler contacts records
    (tmp_path / "data" / "manifest.json").write_text(json.dumps(manifest))
    out = tmp_path / "out"
    assert main(["export", str(tmp_path / "data"), "--parquet", str(out / "all.parquet"),
                 "--graspnet", str(out / "gn")]) == 2
    err = capsys.readouterr().err
    assert "--graspnet: " in err and "holds contact sets (generate --sampler contacts)" in err
    assert not out.exists()  # the Parquet table, asked first, was not written either


def test_exports_sharing_a_folder_are_allowed(data, tmp_path):
    check_export_outputs(data / "data", graspgen=tmp_path / "x", graspnet=tmp_path / "x",
                         parquet=tmp_path / "x" / "grasps.parquet")
    assert list(tmp_path.iterdir()) == []  # the check writes nothing


@pytest.fixture
def damaged_dataset(tmp_path):
    """A dataset folder whose manifest is not JSON: any read of it fails."""
    folder = tmp_path / "damaged"
    folder.mkdir()
    (folder / "manifest.json").write_text("[1")
    return folder


@pytest.mark.parametrize("export", ["parquet", "graspgen", "graspnet"])
@pytest.mark.parametrize("dataset_kind", ["missing", "damaged"])
@pytest.mark.parametrize("bad", [-1.0, float("nan"), "x"])
def test_exports_refuse_a_bad_min_epsilon_before_reading_the_dataset(
        damaged_dataset, tmp_path, export, dataset_kind, bad):
    source = damaged_dataset if dataset_kind == "damaged" else tmp_path / "nope"
    out = tmp_path / "out"
    call = {"parquet": dataset.export_parquet, "graspgen": export_graspgen,
            "graspnet": export_graspnet}[export]
    with pytest.raises(ValueError, match=r"^min_epsilon must be"):
        call(source, out / "x", min_epsilon=bad)
    assert not out.exists()  # no output folder made either


def test_filter_rows_refuses_a_bad_min_epsilon_on_an_empty_table():
    empty = {"epsilon": np.zeros(0), "force_closure": np.zeros(0, dtype=bool)}
    with pytest.raises(ValueError, match="min_epsilon must be finite and >= 0, got -1"):
        dataset.filter_rows(empty, min_epsilon=-1)
    assert len(dataset.filter_rows(empty, min_epsilon=0.0)["epsilon"]) == 0


@pytest.mark.parametrize("output", ["--parquet", "--graspgen", "--graspnet"])
def test_cli_export_refuses_a_bad_min_epsilon_before_reading_the_dataset(
        damaged_dataset, tmp_path, capsys, output):
    out = tmp_path / "out"
    assert main(["export", str(damaged_dataset), output, str(out / "x"),
                 "--min-epsilon", "-1"]) == 2
    err = capsys.readouterr().err
    assert err == "meshgrasp export: error: --min-epsilon must be finite and >= 0, got -1.0\n"
    assert not out.exists()
    assert main(["export", str(damaged_dataset), output, str(out / "x")]) == 2
    assert "manifest.json is not valid JSON" in capsys.readouterr().err  # it is damaged
