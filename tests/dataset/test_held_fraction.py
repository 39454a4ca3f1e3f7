"""physics_held_fraction: the share of several trials that held, stored beside the verdict,
written by generate --physics and simulate, read by dataset.load() and the Parquet export."""

from __future__ import annotations

import json

import h5py
import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main
from meshgrasp.dataset import GenerateOptions, export_parquet, generate, load, physics_labels
from meshgrasp.dataset.physics_labels import read_physics_labels, simulate_trials
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics import simulate as physics

GRIPPER = ParallelJawGripper()


def _top_down(z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = (0.0, 0.0, z)
    pose[:3, 3] -= pose[:3, 2] * GRIPPER.tcp_offset
    return pose


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))


def _fake_results(held):
    held = np.asarray(held, dtype=bool)
    n = len(held)
    return physics.PhysicsResults(held=held, drift=np.arange(n, dtype=float),
                                  rotation=np.zeros(n), time_of_loss=np.full(n, np.nan),
                                  contacts=np.ones((n, 2), dtype=np.int64),
                                  protocol="shake")


def test_the_fraction_is_the_share_of_trials_held_and_the_verdict_the_first(monkeypatch):
    calls = []

    def fake(obj, gripper, poses, rng=None, **kw):
        calls.append(len(poses))
        # trial-major: 3 trials of 2 grasps -> grasp 0 held 1 of 3, grasp 1 held 3 of 3
        return _fake_results([True, True, False, True, False, True])

    monkeypatch.setattr(physics, "simulate_grasps", fake)
    r = simulate_trials(None, GRIPPER, np.stack([np.eye(4)] * 2), trials=3, rng=0)
    assert calls == [6]  # one batched call for every trial
    assert r.held.tolist() == [True, True]
    np.testing.assert_allclose(r.held_fraction, [1 / 3, 1.0])
    np.testing.assert_allclose(r.drift, [0.0, 1.0])  # the first trial's columns


def test_other_protocols_count_in_the_fraction_and_not_in_the_verdict(monkeypatch):
    calls = []
    outcomes = {"shake": [True, True, True, True], "tug": [False, True, False, True]}

    def fake(obj, gripper, poses, protocol="shake", rng=None, **kw):
        calls.append((protocol, len(poses)))
        return _fake_results(outcomes[protocol])

    monkeypatch.setattr(physics, "simulate_grasps", fake)
    r = simulate_trials(None, GRIPPER, np.stack([np.eye(4)] * 2), trials=2, also="tug",
                        protocol="shake", rng=0)
    assert calls == [("shake", 4), ("tug", 4)]
    assert r.held.tolist() == [True, True]  # shake's first trial
    np.testing.assert_allclose(r.held_fraction, [0.5, 1.0])  # 2 + 0 of 4, 2 + 2 of 4


@pytest.mark.parametrize("also, message", [
    ("spin", "'spin'"), ("shake", "other than the label's 'shake'"),
    ("tug,tug", "names a protocol twice")])
def test_bad_other_protocols_are_refused_by_name(also, message):
    with pytest.raises(ValueError, match=message):
        physics_labels.check_also(also, "shake")
    with pytest.raises(ValueError, match="physics_also"):
        GenerateOptions(physics="shake", physics_also=also)


def test_other_protocols_are_stored_only_when_given():
    assert "also" not in physics_labels.label_params(protocol="shake", seed=0, key="k",
                                                     friction=0.5)
    assert physics_labels.label_params(protocol="shake", seed=0, key="k", friction=0.5,
                                       also=("tug",))["also"] == ["tug"]
    options = GenerateOptions(physics="shake", physics_also="tug, six-directions")
    assert options.params()["physics_also"] == ["tug", "six-directions"]
    with pytest.raises(ValueError, match="--physics-also needs --physics"):
        GenerateOptions(physics_also="tug")


@pytest.mark.slow  # MuJoCo rollouts (the verdict-is-the-first-trial rule is quick, faked above)
def test_the_first_of_several_trials_is_the_one_trial_label(box):
    poses = np.stack([_top_down(0.03), _top_down(0.049)])  # the second barely on the box
    kw = dict(friction=0.3, pose_noise=(0.002, np.radians(2)), rng=7)
    one = physics.simulate_grasps(box, GRIPPER, poses, **kw)
    three = simulate_trials(box, GRIPPER, poses, trials=3, **kw)
    assert three.held.tolist() == one.held.tolist()
    np.testing.assert_allclose(three.drift, one.drift, equal_nan=True)
    assert one.held_fraction is None and one.fraction.tolist() == one.held.astype(float).tolist()
    thirds = 3 * three.held_fraction
    np.testing.assert_allclose(thirds, np.round(thirds), atol=1e-12)


@pytest.mark.parametrize("bad", [0, 101, 2.0, True, "3"])
def test_bad_trials_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="trials must be an int from 1 to 100"):
        physics_labels.check_trials(bad)
    with pytest.raises(ValueError, match="physics_trials must be an int from 1 to 100"):
        GenerateOptions(physics="shake", physics_trials=bad)


def test_trials_without_physics_are_refused():
    with pytest.raises(ValueError, match="--physics-trials needs --physics"):
        GenerateOptions(physics_trials=3)


def test_trials_are_stored_in_the_params_only_above_one():
    one = physics_labels.label_params(protocol="shake", seed=0, key="k", friction=0.5)
    assert "trials" not in one  # labels made before trials existed stay current
    assert physics_labels.label_params(protocol="shake", seed=0, key="k", friction=0.5,
                                       trials=4)["trials"] == 4
    assert "physics_trials" not in GenerateOptions(physics="shake").params()
    assert GenerateOptions(physics="shake", physics_trials=2).params()["physics_trials"] == 2


def _grasp_file(tmp_path):
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(tmp_path / "box.obj")
    out = tmp_path / "data"
    generate([tmp_path / "box.obj"], out, grasps_per_object=3, executor="serial",
             progress=False)
    return out, out / "grasps" / "box.h5"


def test_labels_written_before_the_fraction_existed_read_it_as_the_verdict(tmp_path):
    out, path = _grasp_file(tmp_path)
    physics_labels.write_physics_labels(path, _fake_results([True, False, True]), {})
    with h5py.File(path, "a") as f:  # the layout before physics_held_fraction
        del f["grasps/qualities/physics_held_fraction"]
    results, _ = read_physics_labels(path)
    assert results.held_fraction is None
    assert load(out)["physics_held_fraction"].tolist() == [1.0, 0.0, 1.0]


def test_load_has_no_physics_columns_without_a_physics_check(tmp_path):
    out, _ = _grasp_file(tmp_path)
    assert not [c for c in load(out) if c.startswith("physics_")]


@pytest.mark.slow  # MuJoCo trials through generate, simulate, load and the Parquet export
def test_generate_and_simulate_write_the_fraction_and_load_and_parquet_read_it(tmp_path):
    import pyarrow.parquet as pq  # the test extra
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(tmp_path / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24).export(
        tmp_path / "can.obj")
    out = tmp_path / "data"
    summary = generate([tmp_path / "box.obj"], out, grasps_per_object=3, executor="serial",
                       progress=False, physics="shake", physics_trials=2)
    results, params = read_physics_labels(out / "grasps" / "box.h5")
    assert summary.held == int(results.held.sum())  # the summary's "physics held" row
    assert params["trials"] == 2
    assert set(2 * results.held_fraction) <= {0.0, 1.0, 2.0}
    # a second object labelled by simulate, with three trials
    generate([tmp_path / "box.obj", tmp_path / "can.obj"], out, grasps_per_object=3,
             executor="serial", progress=False, physics="shake", physics_trials=2)
    assert main(["simulate", str(out / "grasps" / "can.h5"), "--trials", "3",
                 "--also", "tug"]) == 0
    can, can_params = read_physics_labels(out / "grasps" / "can.h5")
    assert can_params["trials"] == 3 and can_params["also"] == ["tug"]
    sixths = 6 * can.held_fraction  # of 3 shake and 3 tug trials
    np.testing.assert_allclose(sixths, np.round(sixths), atol=1e-12)
    assert ((0 <= sixths) & (sixths <= 6)).all()
    table = load(out)
    assert table["physics_held"].tolist() == table["object_in_gripper"].tolist()
    np.testing.assert_allclose(table["physics_held_fraction"],
                               np.concatenate([results.held_fraction, can.held_fraction]))
    assert table["physics_contacts"].shape == (6, 2)
    parquet = export_parquet(out, tmp_path / "grasps.parquet")
    read = pq.read_table(parquet)
    for column in ("physics_held", "physics_held_fraction", "physics_drift",
                   "physics_rotation", "physics_time_of_loss", "physics_contacts"):
        assert column in read.column_names
    np.testing.assert_allclose(read["physics_held_fraction"].to_numpy(),
                               table["physics_held_fraction"])
    assert json.loads(read.schema.metadata[b"meshgrasp:params"])["physics_trials"] == 2


def test_simulate_refuses_bad_trials_by_name(tmp_path, capsys):
    out, path = _grasp_file(tmp_path)
    assert main(["simulate", str(path), "--trials", "0"]) == 2
    assert "--trials must be an int from 1 to 100, got 0" in capsys.readouterr().err
    assert read_physics_labels(path) is None  # nothing simulated
