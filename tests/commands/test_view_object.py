"""`meshgrasp view DATASET --object NAME` for an object that has no grasp file."""

from __future__ import annotations

import trimesh

from meshgrasp import dataset
from meshgrasp.cli import main


def test_an_object_that_failed_is_named_with_its_reason_not_as_unknown(tmp_path, capsys):
    objects = tmp_path / "objects"
    objects.mkdir()
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(objects / "box.obj")
    (objects / "broken.obj").write_text("not a mesh\n")
    data = tmp_path / "data"
    summary = dataset.generate(objects, data, grasps_per_object=2, executor="serial",
                               progress=False)
    assert (summary.done, summary.failed) == (1, 1)
    capsys.readouterr()
    assert main(["view", str(data), "--object", "broken", "--rrd",
                 str(tmp_path / "b.rrd")]) == 2
    err = capsys.readouterr().err
    assert f"'broken' of {data} has no grasp file: it failed (ValueError: could not read" \
        in err
    assert "failures.jsonl" in err and "no object named" not in err
    assert main(["view", str(data), "--object", "nope", "--rrd", str(tmp_path / "b.rrd")]) == 2
    assert "no object named 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "b.rrd").exists()
