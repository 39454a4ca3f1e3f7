"""generate --metrics: robust, resistance and linf columns in files, load() and Parquet."""

import numpy as np
import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.cli import main
from meshgrasp.metric_columns import COLUMNS, check_metrics, read_metric_columns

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
