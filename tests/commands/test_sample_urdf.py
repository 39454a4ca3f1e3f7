"""``meshgrasp sample`` and ``view`` on URDF (and MJCF) objects: the file's mesh at its
scale."""

from __future__ import annotations

import logging

import pytest

from meshgrasp.cli import main
from meshgrasp.formats.graspfile import read_grasp_file


@pytest.mark.slow  # the command end to end
def test_sample_a_urdf_uses_its_scale_without_a_size_warning(pybullet_urdfs, tmp_path,
                                                             capsys, caplog):
    urdf = pybullet_urdfs / "000" / "000.urdf"
    out = tmp_path / "box.h5"
    with caplog.at_level(logging.WARNING):
        assert main(["sample", str(urdf), "--count", "5", "--seed", "1",
                     "--out", str(out)]) == 0
    assert "extents 0.06 x 0.04 x 0.1 m" in capsys.readouterr().out
    assert not [r for r in caplog.records if r.name.startswith("meshgrasp.mesh")]
    info = read_grasp_file(out).object_info
    assert info["file"] == str(urdf) and info["scale"] == 1.0
    assert info["mass"] == pytest.approx(0.1)
    assert info["description"]["format"] == "urdf"
    assert info["description"]["geometry"] == "collision"


@pytest.mark.slow  # two rerun recordings
def test_view_saves_a_urdf_object_and_its_grasp_file(pybullet_urdfs, tmp_path):
    urdf = pybullet_urdfs / "001" / "001.urdf"
    out = tmp_path / "bracket.h5"
    assert main(["sample", str(urdf), "--count", "3", "--out", str(out)]) == 0
    assert main(["view", str(urdf), "--save", str(tmp_path / "urdf.rrd")]) == 0
    # the grasp file names the URDF: view finds it through the dataset's resolver
    assert main(["view", str(out), "--save", str(tmp_path / "grasps.rrd")]) == 0
    assert (tmp_path / "urdf.rrd").stat().st_size > 0
    assert (tmp_path / "grasps.rrd").stat().st_size > 0
    mjcf = tmp_path / "brick.xml"  # an MJCF object too
    mjcf.write_text('<mujoco><worldbody><body name="brick"><geom type="box" '
                    'size="0.02 0.03 0.05"/></body></worldbody></mujoco>')
    assert main(["view", str(mjcf), "--save", str(tmp_path / "mjcf.rrd")]) == 0
    assert (tmp_path / "mjcf.rrd").stat().st_size > 0
