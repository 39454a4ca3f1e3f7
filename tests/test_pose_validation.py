"""One pose validator (frames.check_poses / check_widths) at every entry point that
takes poses: the library calls, the grasp and pose files the commands read."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp import ParallelJawGripper, load_object
from meshgrasp.cli import main
from meshgrasp.evaluate.poses import evaluate_poses
from meshgrasp.formats.graspfile import read_grasp_file, write_grasp_file
from meshgrasp.formats.posefiles import read_poses
from meshgrasp.frames import check_poses, check_widths
from meshgrasp.grasps import Grasps
from meshgrasp.tolerances import POSE_ORTHONORMAL_TOL, WIDTH_SLACK

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call

GRIPPER = ParallelJawGripper()


def _rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _poses(n: int = 5, seed: int = 0) -> np.ndarray:
    poses = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        poses[i, :3, :3] = _rotation(seed + i)
        poses[i, :3, 3] = np.random.default_rng(seed + i).normal(scale=0.05, size=3)
    return poses


def _broken(change: str, index: int = 3) -> np.ndarray:
    poses = _poses()
    if change == "scaled":
        poses[index, :3, :3] *= 2.0
    elif change == "stretched":
        poses[index, :3, 0] *= 1.5
    elif change == "reflected":
        poses[index, :3, 0] *= -1.0
    elif change == "zero":
        poses[index, :3, :3] = 0.0
    elif change == "nan":
        poses[index, 1, 3] = np.nan
    elif change == "last row":
        poses[index, 3, 0] = 0.5
    return poses


@pytest.mark.parametrize("change, words", [
    ("scaled", "poses must be rigid transforms: pose 3: rotation is not orthonormal "
               "(scaled by 2)"),
    ("stretched", "poses must be rigid transforms: pose 3: rotation is not orthonormal "
                  "(its axes are scaled by 1.5, 1, 1)"),
    ("reflected", "poses must be rigid transforms: pose 3: rotation is a reflection "
                  "(determinant -1, not +1)"),
    ("zero", "poses must be rigid transforms: pose 3: rotation is zero"),
    ("nan", "poses must be finite: pose 3 holds NaN or infinity"),
    ("last row", "poses must be homogeneous transforms with last row 0 0 0 1: pose 3 has "
                 "0.5 0 0 1"),
])
def test_check_poses_names_the_pose_and_what_is_wrong(change, words):
    with pytest.raises(ValueError) as info:
        check_poses(_broken(change))
    assert str(info.value) == words


def test_check_poses_takes_rotations_within_the_named_tolerance_and_refuses_beyond():
    poses = _poses()
    within = poses.copy()
    within[:, :3, :3] *= 1 + 0.25 * POSE_ORTHONORMAL_TOL
    np.testing.assert_array_equal(check_poses(within), within)
    beyond = poses.copy()
    beyond[2, :3, :3] *= 1 + 2 * POSE_ORTHONORMAL_TOL
    with pytest.raises(ValueError, match="pose 2: rotation is not orthonormal"):
        check_poses(beyond)


@pytest.mark.parametrize("value, words", [
    (np.zeros((2, 3, 3)), "shape (n, 4, 4), got (2, 3, 3)"),
    ("eye", "must be a numeric (n, 4, 4) array, got str"),
    (np.eye(4) * 1j, "must be real"),
])
def test_check_poses_refuses_shapes_and_types_by_name(value, words):
    with pytest.raises(ValueError, match="^grasps ") as info:
        check_poses(value, "grasps")
    assert words in str(info.value)


@pytest.mark.parametrize("widths, words", [
    ([0.01, np.nan, 0.02], "w must be finite: pose 1 has nan"),
    ([0.01, 0.02, -0.001], "w must be >= 0 m: pose 2 has -0.001 m"),
    ([0.09, 0.02, 0.03], "w must be at most the gripper's max_width (0.08 m): pose 0 has "
                         "0.09 m"),
    ([0.01, 0.02], "w must hold one width per pose (3,), got shape (2,)"),
])
def test_check_widths_names_the_pose_and_the_value(widths, words):
    with pytest.raises(ValueError) as info:
        check_widths(widths, 3, "w", max_width=0.08)
    assert str(info.value) == words


def test_check_widths_takes_the_closed_range_up_to_round_off():
    widths = [0.0, 0.04, 0.08 + 0.5 * WIDTH_SLACK]
    np.testing.assert_array_equal(check_widths(widths, 3, max_width=0.08), widths)


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))


@pytest.mark.parametrize("change", ["scaled", "reflected", "zero", "nan"])
def test_evaluate_poses_refuses_non_rigid_poses_by_index(box, change):
    with pytest.raises(ValueError, match="^poses must .*pose 3"):
        evaluate_poses(box, GRIPPER, _broken(change), epsilon=False)


def _grasps(poses: np.ndarray, widths: np.ndarray | None = None) -> Grasps:
    n = len(poses)
    return Grasps(poses=poses, widths=np.full(n, 0.04) if widths is None else widths,
                  contacts=np.zeros((n, 2, 3)), normals=np.zeros((n, 2, 3)),
                  force_closure=np.zeros(n, dtype=bool), epsilon=np.zeros(n),
                  tcp_offsets=np.full(n, GRIPPER.tcp_offset))


def test_simulate_grasps_refuses_scaled_rotations_and_nan_widths_before_simulating(box):
    from meshgrasp.physics.simulate import simulate_grasps

    with pytest.raises(ValueError, match=r"^grasps must be rigid transforms: pose 3: "
                                         r"rotation is not orthonormal \(scaled by 2\)"):
        simulate_grasps(box, GRIPPER, _broken("scaled"))
    with pytest.raises(ValueError, match=r"^grasps.poses must be rigid .* pose 3"):
        simulate_grasps(box, GRIPPER, _grasps(_broken("scaled")))
    widths = np.full(5, 0.04)
    widths[1] = np.nan
    with pytest.raises(ValueError, match=r"^grasps.widths must be finite: pose 1 has nan"):
        simulate_grasps(box, GRIPPER, _grasps(_poses(), widths))


# ----------------------------------------------------------------------- files and commands
@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A good grasp file of a box, its mesh, and copies broken one way each."""
    folder = tmp_path_factory.mktemp("files")
    mesh = folder / "box.obj"
    trimesh.creation.box(extents=(0.05, 0.04, 0.1)).export(mesh)
    obj = load_object(mesh)
    good = folder / "good.h5"
    write_grasp_file(good, _grasps(_poses()), obj=obj, gripper=GRIPPER, params={"seed": 0})
    return folder, mesh, good


def _broken_file(files, change: str):
    folder, _, good = files
    path = folder / f"{change.replace(' ', '_').replace('/', '_')}.h5"
    path.write_bytes(good.read_bytes())
    with h5py.File(path, "r+") as f:
        if change == "3x3 transforms":
            del f["grasps/transforms"]
            f["grasps/transforms"] = np.tile(np.eye(3), (5, 1, 1))
        elif change == "nan widths":
            f["grasps/widths"][2] = np.nan
        elif change.startswith("no "):
            del f[change[3:]]
        else:
            f["grasps/transforms"][...] = _broken(change)
    return path


@pytest.mark.parametrize("change, words", [
    ("scaled", "grasps/transforms must be rigid transforms: pose 3: rotation is not "
               "orthonormal (scaled by 2)"),
    ("reflected", "grasps/transforms must be rigid transforms: pose 3: rotation is a "
                  "reflection"),
    ("zero", "grasps/transforms must be rigid transforms: pose 3: rotation is zero"),
    ("nan widths", "grasps/widths must be finite: pose 2 has nan"),
    ("3x3 transforms", "grasps/transforms must have shape (n, 4, 4), got (5, 3, 3)"),
])
def test_grasp_file_reader_names_the_file_the_pose_and_the_fault(files, change, words):
    path = _broken_file(files, change)
    with pytest.raises(ValueError) as info:
        read_grasp_file(path)
    assert str(info.value).startswith(f"{path}: {words}")


@pytest.mark.parametrize("change", ["scaled", "reflected"])
def test_pose_file_reader_refuses_non_rigid_poses_naming_the_file(files, change):
    path = _broken_file(files, change)
    with pytest.raises(ValueError, match=f"^poses: {path}: grasps/transforms must be rigid "
                                         "transforms: pose 3"):
        read_poses(path)


@pytest.mark.parametrize("change, words", [
    ("scaled", "rotation is not orthonormal (scaled by 2)"),
    ("zero", "rotation is zero"),
    ("nan widths", "grasps/widths must be finite: pose 2 has nan"),
    ("3x3 transforms", "grasps/transforms must have shape (n, 4, 4)"),
    ("no grasps/transforms", "grasps/transforms is missing"),
    ("no grasps/widths", "grasps/widths is missing"),
    ("no object", "object/file is missing"),
    ("no gripper", "gripper is missing"),
])
def test_view_of_a_broken_grasp_file_is_one_line_naming_it(files, capsys, change, words):
    path = _broken_file(files, change)
    _, mesh, _ = files
    assert main(["view", str(path), "--mesh", str(mesh), "--save",
                 str(path.with_suffix(".rrd"))]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and words in err
    assert not path.with_suffix(".rrd").exists()


@pytest.mark.parametrize("command", ["view", "evaluate"])
def test_evaluate_and_view_refuse_scaled_poses_by_index(files, capsys, command):
    path = _broken_file(files, "scaled")
    _, mesh, _ = files
    argv = (["view", str(path), "--mesh", str(mesh), "--save", str(path.with_suffix(".rrd"))]
            if command == "view" else ["evaluate", "--poses", str(path), "--mesh", str(mesh)])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pose 3: rotation is not orthonormal (scaled by 2)" in err


def _archive(folder, change: str):
    from meshgrasp.formats.graspnpz import write_grasp_npz

    poses, widths = _poses(), np.full(5, 0.04)
    if change == "nan widths":
        widths[4] = np.nan
    elif change != "good":
        poses = _broken(change)
    grasps = _grasps(np.tile(np.eye(4), (5, 1, 1)), widths)
    path = folder / f"{change.replace(' ', '_')}.npz"
    write_grasp_npz(path, grasps, gripper=GRIPPER, params={"seed": 0})
    with np.load(path) as data:
        arrays = dict(data)
    arrays["poses"] = poses
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("change, words", [
    ("scaled", "poses must be rigid transforms: pose 3: rotation is not orthonormal "
               "(scaled by 2)"),
    ("reflected", "poses must be rigid transforms: pose 3: rotation is a reflection"),
    ("nan widths", "widths must be finite: pose 4 has nan"),
])
def test_grasp_archive_reader_names_the_archive_and_the_pose(tmp_path, change, words):
    from meshgrasp.formats.graspnpz import read_grasp_npz

    path = _archive(tmp_path, change)
    with pytest.raises(ValueError) as info:
        read_grasp_npz(path, name="source")
    assert str(info.value).startswith(f"source: {path}: {words}")
    grasps, _, _ = read_grasp_npz(_archive(tmp_path, "good"))
    np.testing.assert_array_equal(grasps.poses, _poses())


def test_view_of_a_damaged_archive_is_one_line_naming_it(files, tmp_path, capsys):
    _, mesh, _ = files
    path = tmp_path / "x.npz"
    path.write_bytes(b"PK\x03\x04" + bytes(100))
    assert main(["view", str(path), "--mesh", str(mesh), "--save",
                 str(tmp_path / "x.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path} is not a numpy .npz archive" in err


def test_graspnet_rows_with_a_scaled_rotation_are_named_by_file_and_row(tmp_path):
    rows = np.zeros((3, 17))
    rows[:, 4:13] = np.eye(3).ravel()
    rows[1, 4:13] *= 3.0
    path = tmp_path / "graspnet.npy"
    np.save(path, rows)
    with pytest.raises(ValueError, match=rf"^poses: {path} must be rigid transforms: pose 1: "
                                         r"rotation is not orthonormal \(scaled by 3\)"):
        read_poses(path)


@pytest.mark.parametrize("change, words", [
    ("scaled", "grasps/transforms must be rigid transforms: pose 3: rotation is not "
               "orthonormal (scaled by 2)"),
    ("nan widths", "grasps/widths must be finite: pose 2 has nan"),
])
def test_simulate_reports_a_file_of_non_rigid_poses_or_nan_widths_by_name(
        files, capsys, change, words):
    path = _broken_file(files, change)
    before = path.read_bytes()
    assert main(["simulate", str(path)]) == 1
    captured = capsys.readouterr()
    assert f"{path}: {words}" in captured.err and "Traceback" not in captured.err
    assert "0 simulated, 0 skipped, 1 failed" in captured.out
    assert path.read_bytes() == before


@pytest.mark.parametrize("obj, words", [
    ({"file": "mug.obj", "scale": "0.01"}, "object.scale must be a finite number > 0, got "
                                           "'0.01'"),
    ({"file": "mug.obj", "scale": -1.0}, "object.scale must be a finite number > 0, got -1.0"),
    ({"file": 3, "scale": 1.0}, "object.file must be a path (a string), got 3"),
])
def test_graspgen_json_with_a_bad_object_entry_is_named(tmp_path, obj, words):
    import json

    path = tmp_path / "g.json"
    path.write_text(json.dumps({"object": obj,
                                "grasps": {"transforms": _poses().tolist()}}))
    with pytest.raises(ValueError) as info:
        read_poses(path)
    assert str(info.value) == f"poses: {path}: {words}"
