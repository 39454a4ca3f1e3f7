"""meshgrasp.viz colour scales, whole datasets and contact sheets: recordings read back with
rerun's own reader, sheets read back as PNG."""

from __future__ import annotations

import pathlib

import h5py
import numpy as np
import pytest
from _rerun import (  # noqa: E402
    BOX,
    EPSILON,
    column,
    forks,
    headless,
    read_rrd,
    rgba,
    top_grasps,
    which_grasp,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp import dataset, viz  # noqa: E402
from meshgrasp.cli import main  # noqa: E402
from meshgrasp.formats.graspfile import read_qualities, write_grasp_file  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.viz.datasets import OBJECT_TIMELINE, read_object  # noqa: E402
from meshgrasp.viz.sheet import cluster_vertices  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    """A real dataset of three objects (20 grasps each), written by generate."""
    out = tmp_path_factory.mktemp("ds") / "data"
    dataset.generate([ASSETS / "box.obj", ASSETS / "cylinder.obj", ASSETS / "torus.obj"], out,
                     grasps_per_object=20, executor="serial", seed=0, progress=False)
    return out


@pytest.fixture(scope="module")
def box():
    return load_object(BOX)


# ---------------------------------------------------------------------------- colour scales
def test_epsilon_scale_spans_all_grasps_whatever_is_drawn():
    fc = EPSILON > 0
    scale = viz.color_scale("epsilon", epsilon=EPSILON, force_closure=fc)
    assert (scale.lo, scale.hi) == (0.0, 0.2)
    np.testing.assert_array_equal(scale.colors(), viz.epsilon_colors(EPSILON, fc))
    part = scale.take([0, 2])  # a subset keeps the range of the whole
    np.testing.assert_array_equal(part.colors(), scale.colors()[[0, 2]])
    assert scale.legend() == ("epsilon: purple 0 to yellow 0.2, over all 7 grasps; red: not "
                              "force closure (2)")


def test_yes_no_metrics_are_green_and_red_and_nan_is_grey():
    fc = EPSILON > 0
    scale = viz.color_scale("force_closure", epsilon=EPSILON, force_closure=fc)
    colours = scale.colors()
    assert {tuple(c) for c in colours[fc]} == {viz.colors.SUCCESS_COLOR}
    assert {tuple(c) for c in colours[~fc]} == {viz.FAILURE_COLOR}
    assert scale.legend() == "force_closure: green yes (5 of 7); red: not force closure (2)"
    drift = np.array([0.0, 0.01, np.nan, 0.02, 0.04, np.nan, 0.03])
    s = viz.color_scale("physics_drift", epsilon=EPSILON, force_closure=fc,
                        metrics={"physics_drift": drift})
    assert (s.lo, s.hi) == (0.0, 0.04) and not s.binary and not s.red.any()
    c = s.colors()
    assert {tuple(x) for x in c[np.isnan(drift)]} == {viz.colors.MISSING_COLOR}
    np.testing.assert_array_equal(c[[0, 4]], viz.colormap([1 / 32, 31 / 32]))  # bin centres
    assert "grey: no value (2)" in s.legend()
    robust = viz.color_scale("robust_epsilon", epsilon=EPSILON, force_closure=fc,
                             metrics={"robust_epsilon": EPSILON / 2})
    assert robust.red_meaning == "not force closure" and (robust.red == ~fc).all()


def test_physics_reads_the_simulation_label_and_unknown_metrics_are_named():
    fc = EPSILON > 0
    held = np.array([1, 1, 0, 0, 1, 0, 1], dtype=np.int64)
    label = "flex/object_in_gripper"
    s = viz.color_scale("physics", epsilon=EPSILON, force_closure=fc, metrics={label: held},
                        sources={label: "mujoco:shake"})
    assert s.name == label and s.binary and s.source == "mujoco:shake"
    assert s.legend().startswith("flex/object_in_gripper (mujoco:shake): green yes (4 of 7)")
    s = viz.color_scale("physics", epsilon=EPSILON, force_closure=fc,
                        metrics={"physics_held": held.astype(bool)},
                        sources={label: "mujoco:tug"})
    assert s.name == "physics_held" and s.source == "mujoco:tug"  # the simulation's columns
    with pytest.raises(ValueError, match="physics labels"):  # an analytic label is not one
        viz.color_scale("physics", epsilon=EPSILON, force_closure=fc, metrics={label: held},
                        sources={label: "analytic:force_closure"})
    with pytest.raises(ValueError, match=r"no metric 'nope'; have epsilon, flex"):
        viz.color_scale("nope", epsilon=EPSILON, force_closure=fc, metrics={label: held})
    with pytest.raises(ValueError, match="one value per grasp"):
        viz.color_scale("x", epsilon=EPSILON, force_closure=fc, metrics={"x": np.ones(3)})


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 300), st.one_of(st.none(), st.integers(0, 400)), st.booleans())
def test_drawn_indices_cover_best_and_worst_without_repeats(count, m, best):
    pick = viz.drawn_indices(count, m, best=best)
    assert len(pick) == (count if m is None else min(count, m))
    assert (np.diff(pick) > 0).all() and (pick >= 0).all() and (pick < max(count, 1)).all()
    if len(pick) >= 2:
        assert pick[0] == 0
        assert pick[-1] == (len(pick) - 1 if best else count - 1)  # the worst is in view


def test_set_links_are_segments_triangles_or_stars():
    rng = np.random.default_rng(0)
    two, three, five = (rng.normal(size=(4, k, 3)) for k in (2, 3, 5))
    np.testing.assert_array_equal(viz.set_links(two), two)
    tri = viz.set_links(three)
    assert tri.shape == (4, 4, 3) and (tri[:, 0] == tri[:, 3]).all()
    star = viz.set_links(five).reshape(4, 5, 2, 3)
    np.testing.assert_allclose(star[:, :, 0], np.repeat(five.mean(axis=1)[:, None], 5, axis=1))
    np.testing.assert_array_equal(star[:, :, 1], five)


# ---------------------------------------------------------------------------- --color-by
def test_view_color_by_a_stored_column_colours_forks_by_it(tmp_path, monkeypatch, box,
                                                           capsys):
    headless(monkeypatch)
    g = top_grasps()
    path = write_grasp_file(tmp_path / "box.h5", g, obj=box, gripper=ParallelJawGripper(),
                            params={"friction": 0.5})
    drift = np.array([0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    with h5py.File(path, "a") as f:  # as the physics check stores its columns
        f["grasps/qualities"].create_dataset("physics_drift", data=drift)
        f["grasps/qualities"].create_dataset("physics_held", data=drift < 0.035)
    columns, sources = read_qualities(path)
    assert {"epsilon", "force_closure", "flex/object_in_gripper", "physics_drift",
            "physics_held"} <= set(columns)
    assert sources["flex/object_in_gripper"] == "analytic:force_closure"
    for metric in ("physics_drift", "physics"):
        out = tmp_path / f"{metric}.rrd"
        assert main(["view", str(path), "--color-by", metric, "--save", str(out)]) == 0
        data = read_rrd(out)
        stems, _, colours = forks(data)
        idx = which_grasp(stems, g)
        name = "physics_held" if metric == "physics" else metric
        expected = viz.color_scale(name, epsilon=g.epsilon, force_closure=g.force_closure,
                                   metrics=columns).colors()
        np.testing.assert_array_equal(colours[:, 0, :3], expected[idx, :3])
        (text,) = column(data["/legend/text"], "TextDocument:text")
        assert text[0].startswith(name)
        # a continuous metric is plotted beside epsilon, a yes/no one is not
        assert (f"/scores/{name}" in data) == (name == "physics_drift")
    assert main(["view", str(path), "--color-by", "nope", "--save",
                 str(tmp_path / "x.rrd")]) == 2
    assert "no metric 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize("source", ["bad.obj", "bad.npz", "bad.urdf"])
@pytest.mark.parametrize("metric, words", [
    ("nope", "--color-by: no metric 'nope'; have epsilon, force_closure"),
    ("physics", "--color-by: 'physics' needs physics labels"),
])
def test_view_refuses_a_color_by_a_mesh_or_npz_cannot_have_before_reading_it(
        tmp_path, monkeypatch, capsys, source, metric, words):
    headless(monkeypatch)
    damaged = tmp_path / source
    damaged.write_text("not a mesh, an archive nor a description")
    argv = ["view", str(damaged), "--save", str(tmp_path / "v.rrd")]
    if source.endswith(".npz"):
        argv += ["--mesh", str(damaged.with_suffix(".obj"))]  # missing too
    assert main([*argv, "--color-by", metric]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err
    assert main(argv) == 2  # the damaged source's own error, without the bad option
    assert source in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [source]


def test_view_checks_color_by_against_the_grasp_files_columns_before_reading_its_mesh(
        tmp_path, monkeypatch, box, capsys):
    headless(monkeypatch)
    path = write_grasp_file(tmp_path / "box.h5", top_grasps(), obj=box,
                            gripper=ParallelJawGripper(), params={"friction": 0.5})
    damaged = tmp_path / "damaged.obj"
    damaged.write_text("not a mesh")
    argv = ["view", str(path), "--mesh", str(damaged), "--save", str(tmp_path / "v.rrd")]
    for extra in ([], ["--replay", "0"]):  # nor simulate a grasp first
        assert main([*argv, *extra, "--color-by", "nope"]) == 2
        err = capsys.readouterr().err
        assert "--color-by: no metric 'nope'; have epsilon, flex/object_in_gripper" in err
    assert main([*argv, "--color-by", "force_closure"]) == 2
    assert "damaged.obj" in capsys.readouterr().err  # the mesh is read after the check
    assert not (tmp_path / "v.rrd").exists()


def test_color_column_names_the_metric_a_colour_name_means():
    assert viz.scales.color_column("epsilon") == "epsilon"
    assert viz.scales.color_column("physics", {"physics_held": 0}) == "physics_held"
    label = "flex/object_in_gripper"
    assert viz.scales.color_column("physics", {label: 0}, {label: "mujoco:shake"}) == label
    with pytest.raises(ValueError, match="'physics' needs physics labels"):
        viz.scales.color_column("physics", {label: 0}, {label: "analytic:force_closure"})
    with pytest.raises(ValueError, match="no metric 'x'; have a, epsilon, force_closure"):
        viz.scales.color_column("x", {"a": 0})
    with pytest.raises(ValueError, match="color_by must be a metric name"):
        viz.scales.color_column(3)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- datasets
def test_view_dataset_steps_through_every_object_on_the_object_timeline(data_dir, tmp_path,
                                                                         monkeypatch, capsys):
    headless(monkeypatch)
    out = tmp_path / "all.rrd"
    assert main(["view", str(data_dir), "--save", str(out), "--max-grasps", "5"]) == 0
    assert "3 objects" in capsys.readouterr().out
    data = read_rrd(out)
    keys = [k for k, _ in dataset.grasp_files(data_dir)]
    meshes = [b for b in data["/world/scene/object/mesh"] if OBJECT_TIMELINE in b.schema.names]
    assert sorted(column(meshes, OBJECT_TIMELINE)) == [0, 1, 2]
    strips = [b for b in data["/world/scene/grasps/forks"] if OBJECT_TIMELINE in b.schema.names]
    assert [len(s) for s in column(strips, "LineStrips3D:strips")] == [10, 10, 10]  # 5 forks
    texts = column(data["/summary"], "TextDocument:text")
    assert [t[0].splitlines()[0] for t in texts] == [f"# {k}" for k in keys]
    # each object's colours are its own epsilon scale
    for (key, path), colours in zip(dataset.grasp_files(data_dir),
                                    column(strips, "LineStrips3D:colors"), strict=True):
        obj = read_object(key, path)
        pick = viz.drawn_indices(len(obj.grasps), 5)
        expected = obj.scale.colors()[pick]
        got = np.asarray([rgba(c) for c in colours[0::2]])
        np.testing.assert_array_equal(got[:, :3], expected[:, :3])
    legends = [b for b in data["/legend/text"] if OBJECT_TIMELINE in b.schema.names]
    assert [t[0].split(":")[0] for t in column(legends, "TextDocument:text")] == \
        ["epsilon"] * 3  # each object's own colour bar and range
    assert len(column(data["/legend/bar"], OBJECT_TIMELINE)) == 3
    fractions = column(data["/scores/force_closure_fraction"], "Scalars:scalars")
    assert len(np.concatenate(fractions)) == 3
    # each object scaled into the unit sphere the camera frames
    translations = column(data["/world/scene"], "Transform3D:translation")
    assert len(translations) == 3


def test_view_dataset_skips_an_unreadable_object_and_logs_the_rest(data_dir, tmp_path,
                                                                    monkeypatch, capsys):
    import shutil

    headless(monkeypatch)
    broken = tmp_path / "data"
    shutil.copytree(data_dir, broken)
    (broken / "grasps" / "cylinder.h5").write_bytes(b"not hdf5")
    out = tmp_path / "two.rrd"
    assert main(["view", str(broken), "--save", str(out)]) == 0
    captured = capsys.readouterr()
    assert "2 objects" in captured.out and "skipped cylinder" in captured.err
    assert len(column(read_rrd(out)["/summary"], "TextDocument:text")) == 2


@pytest.mark.slow
def test_view_dataset_finds_moved_meshes_under_mesh_root(tmp_path, monkeypatch, capsys):
    import shutil

    headless(monkeypatch)
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for name in ("box.obj", "torus.obj"):
        shutil.copy(ASSETS / name, meshes / name)
    data = tmp_path / "data"
    dataset.generate(meshes, data, grasps_per_object=5, executor="serial", progress=False)
    moved = tmp_path / "elsewhere"
    meshes.rename(moved)  # the dataset's stored mesh root no longer exists
    out = tmp_path / "all.rrd"
    assert main(["view", str(data), "--save", str(out)]) == 1
    captured = capsys.readouterr()
    assert "none of the 2 objects" in captured.err and "--mesh-root DIR" in captured.err
    assert not out.exists()  # a failed view writes no recording
    out2 = tmp_path / "all2.rrd"
    assert main(["view", str(data), "--save", str(out2), "--mesh-root", str(moved)]) == 0
    assert "2 objects" in capsys.readouterr().out
    assert len(column(read_rrd(out2)["/summary"], "TextDocument:text")) == 2
    sheet = tmp_path / "sheet.png"
    assert main(["view", str(data), "--sheet", str(sheet), "--mesh-root", str(moved)]) == 0
    assert "contact sheet of 2 objects" in capsys.readouterr().out
    # one object, by its key, with the root; --mesh (one object's file) with a whole dataset
    # is refused by name
    assert main(["view", str(data), "--object", "box", "--save", str(tmp_path / "b.rrd"),
                 "--mesh-root", str(moved)]) == 0
    capsys.readouterr()
    assert main(["view", str(data), "--mesh", str(moved / "box.obj"), "--save",
                 str(tmp_path / "c.rrd")]) == 2
    assert "--mesh-root DIR" in capsys.readouterr().err
    assert main(["view", str(data), "--mesh-root", str(tmp_path / "nope"), "--save",
                 str(tmp_path / "d.rrd")]) == 2


@pytest.mark.slow  # matplotlib renders the sheet
def test_view_dataset_sheet_writes_a_png_grid(data_dir, tmp_path, monkeypatch, capsys):
    from PIL import Image

    headless(monkeypatch)
    sheet = tmp_path / "sheet.png"
    assert main(["view", str(data_dir), "--sheet", str(sheet), "--max-grasps", "10"]) == 0
    assert "contact sheet of 3 objects" in capsys.readouterr().out
    with Image.open(sheet) as im:
        w, h = im.size
        pixels = np.asarray(im.convert("RGB"))
    assert w == 2 * 264 and 2 * 264 < h < 2 * 264 + 60  # 2 x 2 cells of 2.4 in at 110 dpi, legend
    assert (pixels != 255).any(axis=2).mean() > 0.02  # something was drawn
    assert main(["view", str(data_dir), "--sheet", str(tmp_path / "x.jpg")]) == 2
    assert main(["view", str(BOX), "--sheet", str(sheet)]) == 2  # a dataset only


@pytest.mark.slow  # matplotlib renders the sheet (its import alone is 0.5 s)
def test_the_contact_sheet_of_the_example_dataset_is_a_png(tmp_path):
    from meshgrasp.dataset import example_dataset
    from meshgrasp.viz.sheet import contact_sheet

    data = example_dataset(tmp_path / "data", count=10)
    done = contact_sheet(data, tmp_path / "sheet.png", dpi=40)
    assert done == {"path": tmp_path / "sheet.png", "objects": 1, "skipped": []}
    assert (tmp_path / "sheet.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_contact_sheet_refusal_needs_no_matplotlib(data_dir, tmp_path, monkeypatch):
    import sys

    from meshgrasp.viz.sheet import contact_sheet

    for name in ("matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, name, None)  # importing it raises ImportError
    with pytest.raises(ValueError, match="must name a .png file"):
        contact_sheet(data_dir, tmp_path / "s.jpg")
    with pytest.raises(ValueError, match="max_objects"):
        contact_sheet(data_dir, tmp_path / "s.png", max_objects=0)
    with pytest.raises(ValueError, match="has no finished objects"):
        contact_sheet(tmp_path, tmp_path / "s.png")
    with pytest.raises(ImportError, match=r"needs matplotlib: pip install 'meshgrasp\[sheet\]'"):
        contact_sheet(data_dir, tmp_path / "s.png", max_objects=1)


def test_vertex_clustering_reduces_a_mesh_and_keeps_its_extent():
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=5)  # 20,480 faces
    v, f = cluster_vertices(sphere.vertices, sphere.faces, 16)
    assert len(f) < len(sphere.faces) / 5
    assert f.max() < len(v) and (f[:, 0] != f[:, 1]).all()
    np.testing.assert_allclose(v.min(axis=0), sphere.vertices.min(axis=0), atol=0.1)


def test_view_max_grasps_all_and_best_pick_what_is_drawn(tmp_path, monkeypatch, box, capsys):
    headless(monkeypatch)
    g = top_grasps()
    path = write_grasp_file(tmp_path / "box.h5", g, obj=box, gripper=ParallelJawGripper())
    out = tmp_path / "v.rrd"
    assert main(["view", str(path), "--max-grasps", "all", "--save", str(out)]) == 0
    assert sorted(which_grasp(forks(read_rrd(out))[0], g)) == list(range(len(EPSILON)))
    assert main(["view", str(path), "--max-grasps", "2", "--best", "--save", str(out)]) == 0
    drawn = which_grasp(forks(read_rrd(out))[0], g)
    assert sorted(drawn) == sorted(np.argsort(-EPSILON, kind="stable")[:2])
    assert main(["view", str(path), "--max-grasps", "0", "--save", str(out)]) == 0
    data = read_rrd(out)  # 0 is none, as in the library ('all' is all)
    assert "/world/grasps/forks" not in data and "/world/selected" in data
    assert main(["view", str(path), "--max-grasps", "many", "--save", str(out)]) == 2
    assert "--max-grasps must be a count or 'all', got 'many'" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [-1, 2.5, "all"])
def test_dataset_views_refuse_a_bad_max_grasps_by_name(data_dir, tmp_path, bad):
    from meshgrasp.viz.datasets import log_dataset
    from meshgrasp.viz.sheet import contact_sheet

    with pytest.raises(ValueError, match="max_grasps"):
        log_dataset(data_dir, max_grasps=bad, recording=None)
    with pytest.raises(ValueError, match="max_grasps"):
        contact_sheet(data_dir, tmp_path / "s.png", max_grasps=bad)
