"""Pose files, GraspNet's average precision, ``meshgrasp evaluate --poses`` and the patch
columns of :func:`meshgrasp.evaluate.poses.patch_wrenches`."""

from __future__ import annotations

import json
import pathlib

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main
from meshgrasp.evaluate.poses import GRASPNET_FRICTIONS, average_precision, patch_wrenches
from meshgrasp.formats.posefiles import GRASPNET_AXES, poses_from_graspnet, read_poses
from meshgrasp.gripper.jaws import pad_grid
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.statics.wrench import wrench_matrix

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call

GRIPPER = ParallelJawGripper()
GRID = pad_grid(GRIPPER)
BOX = (0.05, 0.06, 0.06)


def translation(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def good_pose() -> np.ndarray:
    """Pads flat on the box's x faces, palm below the box: force closure."""
    return translation(0.0, 0.0, -BOX[2] / 2 - GRID.uv[:, 1].min() - 0.005)


def graspnet_row(pose: np.ndarray, score: float, depth: float = 0.02,
                 object_id: int = 0) -> np.ndarray:
    """The GraspNet 17-float row of a base-frame pose, built from GraspNet's definition:
    approach along its x, width along its y, its jaws closing ``depth`` beyond the
    translation (graspnetAPI's evaluator centres the grasp at ``t + depth * x``), there
    where ours close (the grasp centre, ``tcp_offset`` along the approach)."""
    approach, closing, height = pose[:3, 2], pose[:3, 0], pose[:3, 1]
    rot = np.column_stack([approach, closing, height])
    centre = pose[:3, 3] + GRIPPER.tcp_offset * approach
    return np.concatenate([[score, 0.08, 0.02, depth], rot.ravel(), centre - depth * approach,
                           [object_id]])


@pytest.fixture(scope="module")
def box_mesh(tmp_path_factory):
    path = tmp_path_factory.mktemp("evaluate") / "box.obj"
    trimesh.creation.box(extents=BOX).export(path)
    return path


# ------------------------------------------------------------------ average precision
def test_average_precision_of_all_successes_is_one():
    per, ap = average_precision(np.arange(60.0), np.full(60, 0.2))
    np.testing.assert_allclose(per, 1.0)
    assert ap == pytest.approx(1.0)


def test_average_precision_counts_missing_ranks_as_failures():
    # two successes, top 4: precisions 1, 1, 2/3, 2/4 (GraspNet divides by k past the end)
    per, ap = average_precision([2.0, 1.0], [0.2, 0.2], top_k=4)
    assert ap == pytest.approx((1 + 1 + 2 / 3 + 2 / 4) / 4)


def test_average_precision_follows_the_ranking_and_the_grid():
    per, ap = average_precision([3.0, 2.0, 1.0], [0.2, 0.6, np.inf], top_k=3)
    expected = [(1 + 1 / 2 + 1 / 3) / 3] * 2 + [(1 + 1 + 2 / 3) / 3] * 4
    np.testing.assert_allclose(per, expected)
    assert ap == pytest.approx(np.mean(expected))
    # the same poses ranked worst first
    _, worse = average_precision([1.0, 2.0, 3.0], [0.2, 0.6, np.inf], top_k=3)
    assert worse < ap


def test_average_precision_treats_unscored_poses_as_failures():
    per, _ = average_precision([1.0, 0.5], [np.nan, 0.4], top_k=2)
    np.testing.assert_allclose(per, [0.0, 0.25, 0.25, 0.25, 0.25, 0.25])


def test_average_precision_rejects_mismatched_inputs():
    with pytest.raises(ValueError, match="scores and min_friction"):
        average_precision([1.0, 2.0], [0.2])
    with pytest.raises(ValueError, match="top_k"):
        average_precision([1.0], [0.2], top_k=0)


# ------------------------------------------------------------------ pose files
def test_graspnet_rows_become_base_frame_poses():
    pose = good_pose()
    rows = np.stack([graspnet_row(pose, 0.9), graspnet_row(pose, 0.5, depth=0.03)])
    np.testing.assert_allclose(poses_from_graspnet(rows, GRIPPER), [pose, pose], atol=1e-12)
    # our x (closing) is GraspNet's y, our z (approach) GraspNet's x
    np.testing.assert_array_equal(GRASPNET_AXES @ [1.0, 0, 0], [0, 1, 0])
    np.testing.assert_array_equal(GRASPNET_AXES @ [0, 0, 1.0], [1, 0, 0])


def test_a_graspnet_row_closes_on_the_line_depth_beyond_its_translation():
    # graspnetAPI's eval_utils.collision_detection scores the dex-net grasp centred at
    # translation + depth * approach, closing along its y: a row written by hand, its
    # translation on the box's bottom face, approaching up (+z), closing along x
    from meshgrasp.evaluate.poses import evaluate_poses
    from meshgrasp.mesh.objects import load_object

    depth = 0.02
    rot = np.column_stack([[0.0, 0, 1], [1.0, 0, 0], [0.0, 1, 0]])  # approach, closing
    row = np.concatenate([[0.9, 0.08, 0.02, depth], rot.ravel(), [0, 0, -BOX[2] / 2],
                          [0]])
    pose = poses_from_graspnet(row[None], GRIPPER)
    obj = load_object(trimesh.creation.box(extents=BOX))
    ev = evaluate_poses(obj, GRIPPER, pose, pad="point", epsilon=False)
    assert ev.force_closure[0]
    closing_line = [-BOX[2] / 2 + depth] * 2
    np.testing.assert_allclose(ev.contacts[0][:, 2], closing_line, atol=1e-9)
    np.testing.assert_allclose(np.sort(ev.contacts[0][:, 0]), [-BOX[0] / 2, BOX[0] / 2],
                               atol=1e-9)


def test_read_graspnet_npy_with_scores_and_object_id(tmp_path):
    rows = np.stack([graspnet_row(good_pose(), 0.9, object_id=3),
                     graspnet_row(good_pose(), 0.1, object_id=4)])
    np.save(tmp_path / "g.npy", rows)
    f = read_poses(tmp_path / "g.npy")
    assert f.format == "graspnet-npy" and len(f) == 2
    np.testing.assert_allclose(f.scores, [0.9, 0.1])
    one = read_poses(tmp_path / "g.npy", object_id=4)
    np.testing.assert_allclose(one.scores, [0.1])
    with pytest.raises(ValueError, match="object_id") as info:
        read_poses(tmp_path / "g.npy", object_id=7)
    # the ids the file holds, to pick from (GraspNet numbers its 88 objects 0 to 87)
    assert str(info.value).endswith(f"in {tmp_path / 'g.npy'} (its rows' object ids: 3, 4)")


def test_read_acronym_h5(tmp_path):
    path = tmp_path / "acronym.h5"
    with h5py.File(path, "w") as f:
        f["grasps/transforms"] = np.stack([good_pose(), translation(0, 0, 1.0)])
        f["grasps/qualities/flex/object_in_gripper"] = np.array([1, 0])
        f["object/file"] = "meshes/Box/abc.obj"
        f["object/scale"] = 0.5
    got = read_poses(path)
    assert got.format == "acronym-h5" and got.scores is None
    np.testing.assert_array_equal(got.labels, [True, False])
    assert got.label_name == "grasps/qualities/flex/object_in_gripper"
    assert got.object_file == "meshes/Box/abc.obj" and got.object_scale == 0.5


def test_read_acronym_json_as_its_load_grasps_and_load_mesh_read_it(tmp_path):
    # acronym_tools: load_grasps takes transforms and quality_flex_object_in_gripper from a
    # .json, load_mesh takes object and object_scale
    poses = np.stack([good_pose(), translation(0, 0, 1.0)])
    path = tmp_path / "Box_abc_0.5.json"
    path.write_text(json.dumps({"transforms": poses.tolist(),
                                "quality_flex_object_in_gripper": [1, 0],
                                "object": "meshes/Box/abc.obj", "object_scale": 0.5}))
    got = read_poses(path)
    assert got.format == "acronym-json" and got.scores is None
    np.testing.assert_array_equal(got.poses, poses)
    np.testing.assert_array_equal(got.labels, [True, False])
    assert got.label_name == "quality_flex_object_in_gripper"
    assert got.object_file == "meshes/Box/abc.obj" and got.object_scale == 0.5


def test_read_graspgen_json(tmp_path):
    path = tmp_path / "graspgen.json"
    path.write_text(json.dumps({
        "object": {"file": "box.obj", "scale": 1.0},
        "grasps": {"transforms": [good_pose().tolist()], "object_in_gripper": [True],
                   "confidence": [0.7]}}))
    got = read_poses(path)
    assert got.format == "graspgen-json" and got.object_file == "box.obj"
    np.testing.assert_allclose(got.scores, [0.7])
    np.testing.assert_array_equal(got.labels, [True])


@pytest.mark.parametrize("content, message", [
    ({"points": [[0, 0, 0]], "normals": [[1, 0, 0]]}, "contact-point grasp"),
    ({"grasps": {"transforms": [[[1.0]]]}}, "grasps.transforms must have shape"),
    ({"grasps": {"transforms": [np.eye(4).tolist()], "object_in_gripper": [1, 0]}},
     "one value per pose"),
])
def test_bad_json_pose_files_are_clear_errors(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(ValueError, match=message):
        read_poses(path)


def test_unknown_or_missing_pose_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_poses(tmp_path / "nope.h5")
    (tmp_path / "p.txt").write_text("1 2 3")
    with pytest.raises(ValueError, match="unknown format"):
        read_poses(tmp_path / "p.txt")
    np.save(tmp_path / "bad.npy", np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"\(n, 17\) or poses"):
        read_poses(tmp_path / "bad.npy")


# ------------------------------------------------------------------ the command
def test_evaluate_poses_command_prints_rates_and_ap(tmp_path, box_mesh, capsys):
    rows = np.stack([graspnet_row(good_pose(), 0.9),  # closes flat: success
                     graspnet_row(translation(0, 0, 0), 0.8),  # palm inside the box
                     graspnet_row(translation(0, 0, -1.0), 0.1)])  # closes on nothing
    np.save(tmp_path / "pred.npy", rows)
    out = tmp_path / "res.npz"
    assert main(["evaluate", "--poses", str(tmp_path / "pred.npy"), "--mesh", str(box_mesh),
                 "--json", "--out", str(out), "--top-k", "3"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["poses"], s["collides"], s["no_contact"], s["scored"]) == (3, 1, 1, 1)
    assert s["success_rate"] == {f"{mu:g}": pytest.approx(1 / 3) for mu in GRASPNET_FRICTIONS}
    # success ranked first, then two failures: precisions 1, 1/2, 1/3
    assert s["average_precision"]["mean"] == pytest.approx((1 + 1 / 2 + 1 / 3) / 3)
    with np.load(out) as res:
        np.testing.assert_array_equal(res["force_closure"], [True, False, False])
        assert res["min_friction"][0] == 0.2 and np.isnan(res["min_friction"][1:]).all()
    assert main(["evaluate", "--poses", str(tmp_path / "pred.npy"), "--mesh",
                 str(box_mesh)]) == 0
    table = capsys.readouterr().out
    assert "success %" in table and "AP %" in table and "collides 1" in table


def test_evaluate_poses_reads_the_mesh_and_labels_from_a_sampled_file(tmp_path, capsys):
    h5 = tmp_path / "mug.h5"
    assert main(["sample", "assets/mug.obj", "--count", "10", "--out", str(h5)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--poses", str(h5), "--pad", "point", "--json",
                 "--no-epsilon"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["mesh"].endswith("mug.obj") and s["poses"] == 10
    # the sampler's own contact model: its labels come back
    assert s["labels"]["agreement"] == 1.0
    assert "epsilon_closure" not in s


@pytest.mark.parametrize("args, message", [
    (["--poses", "P", "--mesh", "nope.obj"], "--mesh: no such file"),
    (["--poses", "P"], "--mesh: give the object's mesh"),
    (["--mesh", "assets/box.obj"], "--mesh needs --poses"),
    (["--poses", "P", "--mesh", "assets/box.obj", "--friction", "0"], "friction must be"),
    (["--poses", "P", "--mesh", "assets/box.obj", "--top-k", "0"], "--top-k must be"),
])
def test_evaluate_poses_errors_are_one_line(tmp_path, args, message, capsys):
    np.save(tmp_path / "p.npy", np.eye(4)[None])
    args = [str(tmp_path / "p.npy") if a == "P" else a for a in args]
    assert main(["evaluate", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize("extra, words", [
    (["--torsion", "-1"], "--torsion must be finite and >= 0 (metres), got -1.0"),
    (["--num-edges", "2"], "--num-edges must be >= 3, got 2"),
    (["--scale", "0"], "--scale must be finite and > 0, got 0.0"),
    (["--friction", "nan"], "--friction must be finite and > 0, got nan"),
])
def test_evaluate_poses_refuses_bad_options_before_reading_the_poses_or_mesh(
        tmp_path, capsys, extra, words):
    damaged = tmp_path / "damaged.h5"
    damaged.write_text("not HDF5")
    argv = ["evaluate", "--poses", str(damaged), "--mesh", str(tmp_path / "damaged.obj")]
    (tmp_path / "damaged.obj").write_text("not a mesh")
    assert main([*argv, *extra]) == 2
    assert capsys.readouterr().err == f"meshgrasp evaluate: error: {words}\n"
    assert main(argv) == 2  # the pose file's own error without the bad option
    assert "damaged.h5" in capsys.readouterr().err


def test_check_pose_options_is_what_evaluate_poses_checks(box_mesh):
    from meshgrasp.evaluate.poses import check_pose_options, evaluate_poses
    from meshgrasp.mesh.objects import load_object

    with pytest.raises(ValueError, match="friction_grid must hold at least one"):
        check_pose_options(friction_grid=[])
    with pytest.raises(ValueError, match="^torsion must be finite and >= 0"):
        evaluate_poses(load_object(box_mesh), GRIPPER, np.eye(4)[None], torsion=-1.0)


def test_evaluate_poses_finds_a_dataset_files_mesh_through_its_mesh_root(tmp_path, capsys):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    trimesh.creation.box(extents=BOX).export(meshes / "crate.obj")
    out = tmp_path / "data"
    assert main(["generate", str(meshes), "--out", str(out), "--grasps-per-object", "10",
                 "--executor", "serial", "--no-progress"]) == 0
    capsys.readouterr()
    with h5py.File(out / "grasps" / "crate.h5") as f:
        assert f["object/file"][()].decode() == "crate.obj"  # relative to the mesh root
    assert main(["evaluate", "--poses", str(out / "grasps" / "crate.h5"), "--json",
                 "--no-epsilon"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert pathlib.Path(s["mesh"]).resolve() == (meshes / "crate.obj").resolve()
    elsewhere = tmp_path / "elsewhere.h5"
    elsewhere.write_bytes((out / "grasps" / "crate.h5").read_bytes())
    assert main(["evaluate", "--poses", str(elsewhere), "--mesh-root", str(meshes),
                 "--json", "--no-epsilon"]) == 0
    assert json.loads(capsys.readouterr().out)["poses"] == 10


def test_pose_evaluation_summary_and_save_from_python(box_mesh, tmp_path):
    """What `evaluate --poses` prints and writes, from the library: one good pose and one
    that closes on nothing."""
    from meshgrasp.evaluate.poses import evaluate_poses
    from meshgrasp.mesh.objects import load_object

    result = evaluate_poses(load_object(box_mesh), GRIPPER,
                            np.stack([good_pose(), translation(0.0, 0.0, 1.0)]))
    s = result.summary(scores=[0.9, 0.1], labels=[True, True], label_name="mine", top_k=2)
    assert (s["poses"], s["collides"], s["no_contact"], s["scored"], s["force_closure"]) \
        == (2, 0, 1, 1, 1)
    assert s["success_rate"]["0.2"] == 0.5 and s["average_precision"]["0.2"] == 0.75
    assert s["labels"] == {"source": "mine", "positive": 2, "agreement": 0.5,
                           "closure_of_positives": 0.5,
                           "closure_of_negatives": s["labels"]["closure_of_negatives"]}
    assert np.isnan(s["labels"]["closure_of_negatives"])
    assert "average_precision" not in result.summary()
    path = result.save(tmp_path / "deep" / "results.data")
    assert path == tmp_path / "deep" / "results.data"
    with np.load(path) as archive:
        np.testing.assert_array_equal(archive["force_closure"], result.force_closure)
        assert set(archive.files) >= {"poses", "min_friction", "friction_grid"}


# ------------------------------------------------------------------ patch columns

@pytest.mark.parametrize("soft", [0, 1])
def test_a_one_point_patch_is_a_soft_finger_beside_a_hard_area_patch(soft):
    # The module docstring's model, finger by finger, for a pose whose fingers differ:
    # the one-point patch is a soft finger (2 m columns, torsion), the other patch's four
    # extreme points are hard contacts (m edges each), each finger in its own 4 m
    # columns. Both fingers alike (all soft or all hard) cannot tell the fingers apart.
    rng = np.random.default_rng(5)
    m, mu, gamma, length = 6, 0.7, 0.004, 0.05
    center = rng.normal(scale=0.005, size=3)
    points, normals = np.zeros((1, 2, 4, 3)), np.zeros((1, 2, 4, 3))
    for finger, side in ((0, -1.0), (1, 1.0)):  # two curved patches facing each other
        points[0, finger] = np.c_[np.full(4, side * 0.025), rng.uniform(-0.01, 0.01, (4, 2))]
        n = np.array([-side, 0.0, 0.0]) + rng.normal(scale=0.1, size=(4, 3))
        normals[0, finger] = n / np.linalg.norm(n, axis=1, keepdims=True)
    points[0, soft], normals[0, soft] = points[0, soft, :1], normals[0, soft, :1]
    corners = np.full((1, 2), 4)
    corners[0, soft] = 1
    W = patch_wrenches(points, normals, corners, friction=mu, torsion=gamma, num_edges=m,
                       center=center, characteristic_length=length)[0]
    common = dict(friction=mu, num_edges=m, center=center, characteristic_length=length)
    own = {soft: wrench_matrix(points[0, soft, :1], normals[0, soft, :1], torsion=gamma,
                               **common),
           1 - soft: wrench_matrix(points[0, 1 - soft], normals[0, 1 - soft], **common)}
    assert W.shape == (6, 8 * m)
    for finger in (0, 1):
        block = W[:, finger * 4 * m:(finger + 1) * 4 * m]
        np.testing.assert_allclose(np.unique(block, axis=1), np.unique(own[finger], axis=1),
                                   rtol=0, atol=1e-15)
