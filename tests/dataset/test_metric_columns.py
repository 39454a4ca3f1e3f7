"""generate --metrics: robust, resistance and linf columns in files, load() and Parquet."""

import numpy as np
import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.cli import main
from meshgrasp.dataset.metric_columns import COLUMNS, check_metrics, read_metric_columns

ALL = [c for cols in COLUMNS.values() for c in cols]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("objs")
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(folder / "box.obj")
    out = tmp_path_factory.mktemp("data") / "d"
    summary = dataset.generate(folder, out, grasps_per_object=6, seed=3, executor="serial",
                               progress=False, metrics="robust,resistance,linf")
    assert not summary.failures
    return out


def test_files_hold_the_metric_columns_in_range(generated):
    (path,) = sorted((generated / "grasps").glob("*.h5"))
    cols = read_metric_columns(path)
    assert sorted(cols) == sorted(ALL)
    table = dataset.load(generated)
    for name in ALL:
        np.testing.assert_array_equal(table[name], cols[name])
    assert np.all((table["robust_force_closure"] >= 0) & (table["robust_force_closure"] <= 1))
    assert np.all(table["robust_epsilon_q10"] <= table["robust_epsilon"] + 1e-15)
    closure = table["force_closure"]
    assert closure.any()
    # L-infinity epsilon of two contacts lies between the L1 epsilon and twice it
    eps = table["epsilon"]
    assert np.all(table["linf_epsilon"][closure] >= eps[closure] * (1 - 1e-6))
    assert np.all(table["linf_epsilon"][closure] <= 2 * eps[closure] * (1 + 1e-6))
    assert np.all(table["linf_epsilon"][~closure] == 0)
    assert np.all(table["resistance"] >= 0)


def test_export_carries_the_columns_to_parquet(generated, tmp_path):
    import pyarrow.parquet as pq
    path = dataset.export_parquet(generated, tmp_path / "g.parquet")
    t = pq.read_table(path)
    table = dataset.load(generated)
    for name in ALL:
        np.testing.assert_array_equal(t.column(name).to_numpy(), table[name])


def test_cli_takes_metrics_and_refuses_unknown_names(tmp_path, capsys):
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(tmp_path / "box.obj")
    rc = main(["generate", str(tmp_path / "box.obj"), "--out", str(tmp_path / "d"),
               "--grasps-per-object", "3", "--executor", "serial", "--no-progress",
               "--metrics", "resistance"])
    assert rc == 0
    table = dataset.load(tmp_path / "d")
    assert "resistance" in table and "linf_epsilon" not in table
    with pytest.raises(ValueError, match="unknown bogus"):
        check_metrics("robust,bogus")
    with pytest.raises(ValueError, match="antipodal"):
        dataset.generate(tmp_path / "box.obj", tmp_path / "e", sampler="contacts",
                         metrics=["linf"], progress=False)


def test_robust_collision_modes_are_metric_options_recorded_in_the_files(tmp_path):
    import json

    import h5py

    assert check_metrics("linf, robust:score") == ("robust:score", "linf")
    assert COLUMNS["robust:skip"] == COLUMNS["robust"]
    with pytest.raises(ValueError, match="robust:score and robust:skip"):
        check_metrics("robust:score,robust:skip")
    with pytest.raises(ValueError, match="unknown robust:bogus"):
        check_metrics("robust:bogus")
    # on a small box some of Dex-Net's perturbed poses put the open hand into it
    trimesh.creation.box(extents=(0.03, 0.03, 0.035)).export(tmp_path / "box.obj")
    got = {}
    for spec in ("robust", "robust:score", "robust:skip"):
        out = tmp_path / spec.replace(":", "_")
        if spec == "robust:skip":  # the command line passes the option through
            assert main(["generate", str(tmp_path / "box.obj"), "--out", str(out),
                         "--grasps-per-object", "8", "--seed", "4", "--executor", "serial",
                         "--no-progress", "--metrics", spec]) == 0
        else:
            dataset.generate(tmp_path / "box.obj", out, grasps_per_object=8, seed=4,
                             executor="serial", progress=False, metrics=spec)
        (path,) = sorted((out / "grasps").glob("*.h5"))
        with h5py.File(path, "r") as f:
            params = json.loads(f["grasps/qualities"].attrs["metric_params"])
        assert params["metrics"] == [spec]
        assert params["robust"].get("collisions") == (None if spec == "robust"
                                                      else spec.split(":")[1])
        got[spec] = dataset.load(out)
    for spec in ("robust:score", "robust:skip"):  # the same grasps, other robust columns
        np.testing.assert_array_equal(got[spec]["epsilon"], got["robust"]["epsilon"])
        assert not np.array_equal(got[spec]["robust_force_closure"],
                                  got["robust"]["robust_force_closure"])
    with pytest.raises(ValueError, match="parameters"):  # a resumed run keeps its mode
        dataset.generate(tmp_path / "box.obj", tmp_path / "robust", grasps_per_object=8,
                         seed=4, executor="serial", progress=False, metrics="robust:score")
