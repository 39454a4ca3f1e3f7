"""meshgrasp.viz and ``meshgrasp view``: recordings saved to .rrd and read back with rerun's
own reader (``rerun.chunk.RrdReader``), no viewer."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import rerun as rr
from _rerun import (
    BOX,
    EPSILON,
    TCP_OFFSET,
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

from meshgrasp import viz
from meshgrasp.cli import main
from meshgrasp.grasps import ContactSets
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, fork_marker
from meshgrasp.mesh.objects import load_object

ROOT = pathlib.Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def box():
    return load_object(BOX)


@pytest.fixture(scope="module")
def gripper():
    return ParallelJawGripper()


@pytest.fixture(scope="module")
def scene(box, gripper, tmp_path_factory):
    path = tmp_path_factory.mktemp("viz") / "scene.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), gripper, friction=0.5,
                            summary={"sampler": "by hand"}, recording=rec)
    return path, read_rrd(path)


def timeline_rows(batches: list, name: str, timeline: str = "grasp") -> list:
    """Rows of component ``name`` on ``timeline``, sorted by their step."""
    batches = [b for b in batches if {timeline, name} <= set(b.schema.names)]
    steps = column(batches, timeline)
    rows = column(batches, name)
    return [rows[j] for j in np.argsort(steps, kind="stable")]


def in_frame(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Object-frame points back in the frame ``pose`` maps from."""
    inv = np.linalg.inv(pose)
    return points @ inv[:3, :3].T + inv[:3, 3]


# ---------------------------------------------------------------------------- recordings
def test_saved_recording_holds_the_expected_entities(scene):
    path, data = scene
    expected = {"/world", "/world/object", "/world/object/mesh",
                "/world/object/parts/part_000", "/world/object/center_of_mass",
                "/world/grasps/forks", "/world/grasps/contacts", "/world/selected",
                "/world/selected/fork", "/world/selected/fingers", "/world/selected/palm",
                "/world/selected_contacts/axis", "/world/selected_contacts/points",
                "/world/selected_contacts/normals", "/world/selected_contacts/cones",
                "/legend/bar", "/legend/labels", "/legend/text", "/scores/epsilon",
                "/summary"}
    assert expected <= set(data)
    assert not any(p.startswith(("/world/grasps/fingers", "/world/grasps/palms"))
                   for p in data)  # the crowd is forks only
    assert column(data["/world"], "ViewCoordinates:xyz")  # the up axis, declared once
    reader = rr.chunk.RrdReader(path)
    (blueprint,) = reader.blueprints()  # the default layout went along
    hidden = set()
    for chunk in reader.stream(store=blueprint).collect().stream():
        b = chunk.to_record_batch()
        if "EntityBehavior:visible" in b.schema.names and \
                b.column("EntityBehavior:visible").to_pylist() == [[False]]:
            hidden.add(str(chunk.entity_path).split("/overrides", 1)[1])
    assert hidden == {"/world/object/parts/visualizers"}  # the convex parts, nothing else


def test_every_grasp_is_drawn_once_as_a_fork_in_the_gripper_dimensions(scene, gripper):
    _, data = scene
    grasps = top_grasps()
    stems, us, _ = forks(data)
    assert len(stems) == len(EPSILON)
    idx = which_grasp(stems, grasps)
    assert sorted(idx) == list(range(len(EPSILON)))  # each grasp once
    seg = fork_marker(gripper)
    palm_top, tip = seg[0, 1, 2], seg[2, 1, 2]
    for k, i in enumerate(idx):
        # Back in the base frame: the stem from the origin to the palm, the fingers from
        # the palm to the fingertips at x = +-w/2 (the contacts), joined by the crossbar.
        stem = in_frame(stems[k], grasps.poses[i])
        np.testing.assert_allclose(stem[[0, -1]], [[0, 0, 0], [0, 0, palm_top]], atol=1e-6)
        np.testing.assert_allclose(stem[:, :2], 0, atol=1e-6)  # a straight stem
        u = in_frame(us[k], grasps.poses[i])
        w = grasps.widths[i] / 2
        np.testing.assert_allclose(u, [[-w, 0, tip], [-w, 0, palm_top], [w, 0, palm_top],
                                       [w, 0, tip]], atol=1e-6)
        # The two contacts lie on the two finger lines, between palm and fingertips.
        for c, finger in zip(grasps.contacts[i], (u[:2], u[2:]), strict=True):
            local = in_frame(c[None], grasps.poses[i])[0]
            assert palm_top < local[2] < tip
            np.testing.assert_allclose(local[:2], finger[0, :2], atol=1e-6)
    (contacts,) = column(data["/world/grasps/contacts"], "Points3D:positions")
    assert len(contacts) == 2 * len(EPSILON)


def test_gripper_boxes_are_none_for_a_mesh_gripper_and_exact_at_any_width(gripper):
    import trimesh

    widths = np.array([0.0, 0.013, 0.06, 0.08, 0.5])  # the last one clipped to 0.08
    extents, transforms = viz.gripper_boxes(gripper, widths)
    for w, t in zip(np.minimum(widths, 0.08), transforms, strict=True):
        np.testing.assert_allclose(t, gripper.boxes(w)[1], atol=1e-12)
    np.testing.assert_allclose(extents, gripper.boxes()[0])
    finger = trimesh.creation.box(extents=(0.01, 0.02, 0.04))
    finger.apply_translation((0.005, 0.0, TCP_OFFSET))
    meshy = ParallelJawGripper.from_mesh(finger, max_width=0.08, tcp_offset=TCP_OFFSET)
    assert meshy.has_meshes and not gripper.has_meshes
    assert viz.gripper_boxes(meshy, widths) is None


def test_a_mesh_gripper_crowd_is_forks_and_its_selected_grasp_its_mesh(box, tmp_path):
    import trimesh

    finger = trimesh.creation.box(extents=(0.01, 0.02, 0.04))
    finger.apply_translation((0.005, 0.0, TCP_OFFSET))
    meshy = ParallelJawGripper.from_mesh(finger, max_width=0.08, tcp_offset=TCP_OFFSET)
    path = tmp_path / "mesh.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), meshy, friction=0.5, recording=rec)
    data = read_rrd(path)
    assert "/world/selected/fingers" not in data and "/world/selected/gripper" in data
    assert len(forks(data)[0]) == len(EPSILON)
    (vertices,) = column(data["/world/selected/gripper"], "Mesh3D:vertex_positions")
    np.testing.assert_allclose(np.asarray(vertices), meshy.mesh().vertices, atol=1e-6)
    colours = [rgba(r[0]) for r in timeline_rows(data["/world/selected/gripper"],
                                                  "Mesh3D:albedo_factor")]
    assert colours[0][:3] == tuple(viz.bin_colors()[-1, :3])
    assert colours[-1][:3] == viz.FAILURE_COLOR[:3]
    assert {c[3] for c in colours} == {viz.SELECTED_ALPHA}


#: The component each archetype of the step-through cannot be drawn without.
REQUIRED = ("Boxes3D:half_sizes", "Mesh3D:vertex_positions", "LineStrips3D:strips",
            "Points3D:positions", "Arrows3D:vectors")


@pytest.mark.parametrize("hand", ["boxes", "mesh"])
def test_the_step_through_draws_nothing_off_the_grasp_timeline(box, gripper, hand, tmp_path):
    """On another timeline (``sim_time`` of ``view --replay``, rerun's ``log_tick``) no
    grasp is selected, so nothing of world/selected may be drawn there: a static
    required component was drawn at the origin (the Franka palm's 20 cm outline and its
    fingers around the object, in rerun's default colour, a mesh gripper's mesh)."""
    import trimesh

    hand_gripper = gripper
    if hand == "mesh":
        finger = trimesh.creation.box(extents=(0.01, 0.02, 0.04))
        finger.apply_translation((0.005, 0.0, TCP_OFFSET))
        hand_gripper = ParallelJawGripper.from_mesh(finger, max_width=0.08,
                                                    tcp_offset=TCP_OFFSET)
    path = tmp_path / "steps.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), hand_gripper, friction=0.5, recording=rec)
    data = read_rrd(path)
    selected = [p for p in data if p.startswith(("/world/selected/", "/world/selected_"))]
    assert len(selected) >= 6
    for entity in selected:
        for batch in data[entity]:
            drawn = [name for name in REQUIRED if name in batch.schema.names]
            if drawn:  # only ever on the grasp timeline, one row per step or from step 0
                assert "grasp" in batch.schema.names, (entity, drawn)

def test_epsilon_over_the_grasp_timeline_is_best_first(scene):
    _, data = scene
    batches = data["/scores/epsilon"]
    values = np.concatenate([np.asarray(v) for v in column(batches, "Scalars:scalars")])
    steps = np.asarray(column(batches, "grasp"))
    np.testing.assert_allclose(values[np.argsort(steps)], np.sort(EPSILON)[::-1])
    np.testing.assert_array_equal(np.sort(steps), np.arange(len(EPSILON)))


def test_selected_pose_at_step_i_is_the_ith_best_grasp(scene):
    _, data = scene
    translations = np.asarray([r[0] for r in timeline_rows(data["/world/selected"],
                                                           "Transform3D:translation")])
    best_first = top_grasps().sorted_best_first()
    np.testing.assert_allclose(translations, best_first.poses[:, :3, 3], atol=1e-6)
    points = column(data["/world/selected_contacts/points"], "Points3D:positions")
    assert [len(p) for p in points] == [2] * len(EPSILON)


def _bin_of(colour) -> int:
    """The epsilon bin of a drawn colour, -1 for the failure colour."""
    if tuple(colour[:3]) == viz.FAILURE_COLOR[:3]:
        return -1
    (b,) = np.flatnonzero((viz.bin_colors()[:, :3] == np.asarray(colour[:3])).all(axis=1))
    return int(b)


def test_colours_follow_epsilon_over_all_grasps(scene):
    _, data = scene
    grasps = top_grasps()
    stems, _, colours = forks(data)
    assert (colours[:, 0] == colours[:, 1]).all()  # stem and fingers of a grasp alike
    assert (colours[:, :, 3] == viz.crowd_alpha(len(EPSILON))).all()
    idx = which_grasp(stems, grasps)
    expected = viz.epsilon_colors(EPSILON, EPSILON > 0)  # the colours the metric gives
    np.testing.assert_array_equal(colours[:, 0, :3], expected[idx, :3])
    where = {int(i): _bin_of(c) for i, c in zip(idx, colours[:, 0], strict=True)}
    assert where[int(np.argmax(EPSILON))] == viz.NUM_BINS - 1
    assert {where[i] for i in np.flatnonzero(EPSILON == 0)} == {-1}  # failures: red
    fc = np.flatnonzero(EPSILON > 0)
    bins = [where[i] for i in fc[np.argsort(EPSILON[fc])]]
    assert bins == sorted(bins) and bins[0] < bins[-1]
    # The step-through: grasp i's fork and fingers in its colour, best first.
    best = np.sort(EPSILON)[::-1]
    expected = viz.epsilon_colors(best, best > 0)
    rows = [[rgba(c) for c in r] for r in timeline_rows(data["/world/selected/fingers"],
                                                        "Boxes3D:colors")]
    assert [r[0][:3] for r in rows] == [tuple(c[:3]) for c in expected]
    fork_rows = [[rgba(c) for c in r] for r in timeline_rows(data["/world/selected/fork"],
                                                             "LineStrips3D:colors")]
    assert [r[0][:3] for r in fork_rows] == [tuple(c[:3]) for c in expected]
    palms = [[rgba(c) for c in r] for r in timeline_rows(data["/world/selected/palm"],
                                                         "Boxes3D:colors")]
    assert {r[0][3] for r in palms} == {viz.SELECTED_PALM_ALPHA}  # faint


def test_crowd_fades_as_it_grows():
    alphas = [viz.crowd_alpha(n) for n in (1, viz.CROWD_FEW, 4 * viz.CROWD_FEW, 10**6)]
    assert alphas[0] == alphas[1] == viz.CROWD_ALPHA
    assert alphas[2] == round(viz.CROWD_ALPHA / 2)  # 1 / sqrt(4)
    assert alphas[3] == viz.CROWD_MIN_ALPHA  # the floor


def test_selected_fingers_close_on_each_grasp_width(scene, gripper):
    _, data = scene
    centres = [np.asarray(r) for r in timeline_rows(data["/world/selected/fingers"],
                                                    "Boxes3D:centers")]
    best_first = top_grasps().sorted_best_first()
    for j, c in enumerate(centres):
        np.testing.assert_allclose(c, gripper.boxes(best_first.widths[j])[1][:2, :3, 3],
                                   atol=1e-6)
    axes = column(data["/world/selected_contacts/axis"], "LineStrips3D:strips")
    assert len(axes) == len(EPSILON)


def test_summary_counts_quantiles_and_legend(box, gripper):
    text = viz.summary_markdown(top_grasps(), {"object": "box"})
    assert "grasps: 7" in text and "force closure: 5" in text and "not force closure: 2" in text
    assert "| 0.01 | 0.05 | 0.1 | 0.15 | 0.2 |" in text  # min, quartiles, max of the 5
    assert "epsilon: purple 0 to yellow 0.2, over all 7 grasps; red: not force closure (2)" \
        in text


def test_legend_names_the_metric_its_range_and_red(scene):
    _, data = scene
    (text,) = column(data["/legend/text"], "TextDocument:text")
    assert text[0] == ("epsilon: purple 0 to yellow 0.2, over all 7 grasps; red: not force "
                       "closure (2)")
    (labels,) = column(data["/legend/labels"], "Points2D:labels")
    assert labels == ["0", "0.2", "red"]
    (bar,) = column(data["/legend/bar"], "Image:buffer")
    assert len(bar) > 0


def test_max_grasps_spreads_over_the_ranking_unless_best(box, gripper, tmp_path):
    ranked = np.argsort(-EPSILON, kind="stable")
    for best, expected in ((False, ranked[[0, 3, 6]]), (True, ranked[:3])):
        path = tmp_path / f"three_{best}.rrd"
        with viz.open_recording(save=path) as rec:
            viz.log_grasp_scene(box, top_grasps(), gripper, max_grasps=3, best=best,
                                recording=rec)
        data = read_rrd(path)
        drawn = which_grasp(forks(data)[0], top_grasps())
        assert sorted(drawn) == sorted(expected)
        assert len(column(data["/scores/epsilon"], "grasp")) == len(EPSILON)
        assert len(column(data["/world/selected"], "grasp")) == len(EPSILON)
        assert "/world/selected_contacts/cones" not in data  # no friction given, no cones
        (text,) = column(data["/summary"], "TextDocument:text")
        assert "grasps: 7" in text[0]
        assert ("the best 3" if best else "spread over the ranking") in text[0]
    assert EPSILON[ranked[6]] == 0  # the spread shows a failure


def test_default_camera_frames_the_object_and_the_drawn_forks(box, gripper):
    grasps = top_grasps()
    centre, radius = viz.scene_frame(box, grasps, gripper)
    stems, us = viz.fork_points(gripper, grasps.widths)
    from meshgrasp.viz.geometry import posed

    points = np.concatenate([posed(grasps.poses, stems).reshape(-1, 3),
                             posed(grasps.poses, us).reshape(-1, 3), box.mesh.vertices])
    assert (np.linalg.norm(points - centre, axis=1) <= radius + 1e-9).all()
    # tight: some point is on the sphere, and the forks reach past the object's sphere
    assert np.isclose(np.linalg.norm(points - centre, axis=1).max(), radius)
    assert radius > np.linalg.norm(box.mesh.vertices - box.mesh.bounds.mean(axis=0),
                                   axis=1).max()


def test_contact_sets_are_linked_and_drawn_over_a_faded_object(box, tmp_path):
    sets = ContactSets(contacts=np.array([[[0.03, 0, 0], [-0.03, 0, 0], [0, 0.02, 0]]] * 2),
                       normals=np.array([[[-1.0, 0, 0], [1, 0, 0], [0, -1, 0]]] * 2),
                       force_closure=np.array([True, False]), epsilon=np.array([0.1, 0.0]))
    path = tmp_path / "sets.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, sets, None, friction=0.4, recording=rec)
    data = read_rrd(path)
    (points,) = column(data["/world/contact_sets/points"], "Points3D:positions")
    assert len(points) == 6
    (links,) = column(data["/world/contact_sets/links"], "LineStrips3D:strips")
    assert len(links) == 2  # one closed triangle per set
    np.testing.assert_allclose(links[0], np.vstack([sets.contacts[0], sets.contacts[0][:1]]))
    (link_colours,) = column(data["/world/contact_sets/links"], "LineStrips3D:colors")
    assert rgba(link_colours[1])[:3] == viz.FAILURE_COLOR[:3]
    assert [len(p) for p in column(data["/world/selected_contacts/points"],
                                   "Points3D:positions")] == [3, 3]
    assert [len(s) for s in column(data["/world/selected_contacts/links"],
                                   "LineStrips3D:strips")] == [1, 1]
    assert len(column(data["/world/selected_contacts/cones"], "Mesh3D:vertex_positions")) == 2
    (albedo,) = column(data["/world/object/mesh"], "Mesh3D:albedo_factor")
    assert rgba(albedo[0])[3] < 255  # the object see-through: contacts behind it show


# ---------------------------------------------------------------------------- geometry
@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 1.5), st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 0.1))
def test_cone_mesh_is_the_true_cone_outside_the_surface(mu, normal):
    n = np.asarray(normal) / np.linalg.norm(normal)
    p = np.array([[0.01, -0.02, 0.03]])
    vertices, triangles = viz.cone_meshes(p, n[None], mu, 0.05, segments=12)
    assert vertices.shape == (13, 3) and triangles.shape == (12, 3)
    np.testing.assert_allclose(vertices[0], p[0])
    rim = vertices[1:] - p[0]
    along = rim @ -n  # the cone opens out of the object, along -n
    np.testing.assert_allclose(along, 0.05, atol=1e-12)
    radial = np.linalg.norm(rim - np.outer(along, -n), axis=1)
    np.testing.assert_allclose(radial / along, mu, rtol=1e-9)  # half-angle atan(mu)
    edges = viz.cone_edge_segments(p, n[None], mu, 0.05, 6)
    np.testing.assert_allclose(edges[:, 1], np.repeat(p, 6, axis=0))  # end at the contact
    e = edges[:, 0] - p[0]
    np.testing.assert_allclose(e @ -n, 0.05, atol=1e-12)  # inscribed: on the rim circle
    np.testing.assert_allclose(np.linalg.norm(e - np.outer(e @ -n, -n), axis=1), mu * 0.05)
    from meshgrasp.statics.wrench import cone_edges  # the very edges the wrench matrix uses

    np.testing.assert_allclose(-e / 0.05, cone_edges(n[None], np.array([mu]), 6)[0],
                               atol=1e-12)


def test_log_contacts_draws_arrows_that_end_at_the_contacts(tmp_path):
    p = np.array([[0.0, 0.0, 0.05], [0.03, 0.0, 0.0]])
    n = np.array([[0.0, 0.0, -2.0], [-1.0, 0.0, 0.0]])  # inward, not unit: normalised
    path = tmp_path / "contacts.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_contacts(p, n, friction=0.5, num_edges=8, length=0.01, recording=rec)
    data = read_rrd(path)
    (origins,) = column(data["/world/contacts/normals"], "Arrows3D:origins")
    (vectors,) = column(data["/world/contacts/normals"], "Arrows3D:vectors")
    np.testing.assert_allclose(np.add(origins, vectors), p, atol=1e-7)
    np.testing.assert_allclose(np.asarray(vectors), 0.01 * n / np.linalg.norm(n, axis=1)[:, None],
                               atol=1e-7)
    (strips,) = column(data["/world/contacts/cone_edges"], "LineStrips3D:strips")
    assert len(strips) == 16
    assert "/world/contacts/cones" in data


def test_colormap_is_viridis_and_bins_are_monotone():
    ends = viz.colormap([0.0, 1.0])
    np.testing.assert_array_equal(ends[:, :3], [[68, 1, 84], [253, 231, 37]])
    bins = viz.epsilon_bins([0.0, 0.05, 0.1, 0.2, 0.3], [True, True, True, True, False],
                            epsilon_max=0.2)
    np.testing.assert_array_equal(bins, [0, 4, 8, 15, -1])
    colours = viz.epsilon_colors([0.2, 0.0], [True, False])
    np.testing.assert_array_equal(colours[1], viz.FAILURE_COLOR)


@pytest.mark.slow  # imports matplotlib (0.2 s), which nothing else in the quick run needs
def test_colormap_is_matplotlibs_viridis():
    import matplotlib as mpl
    t = np.linspace(0, 1, 33)
    np.testing.assert_allclose(viz.colormap(t)[:, :3] / 255,
                               mpl.colormaps["viridis"](t)[:, :3], atol=0.02)


# ---------------------------------------------------------------------------- recordings
def test_open_recording_refuses_bad_destinations(monkeypatch):
    with pytest.raises(ValueError, match="at most one"):
        viz.open_recording(save="x.rrd", connect="rerun+http://127.0.0.1:9876/proxy")
    with pytest.raises(ValueError, match="connect must be a rerun URL"):
        viz.open_recording(connect="localhost:9876")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.raises(viz.ViewerUnavailableError, match="no display"):
        viz.open_recording(spawn=True)
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setenv("PATH", "")
    with pytest.raises(viz.ViewerUnavailableError, match="no `rerun` executable"):
        viz.open_recording(spawn=True)


def test_open_recording_writes_no_file_when_its_block_raised(box, tmp_path):
    path = tmp_path / "partial.rrd"
    with pytest.raises(KeyError, match="boom"):
        with viz.open_recording(save=path) as rec:
            viz.log_object(box, recording=rec)
            raise KeyError("boom")
    assert list(tmp_path.iterdir()) == []  # no recording, no temporary
    with viz.open_recording(save=path) as rec:  # the same block, not raising: written
        viz.log_object(box, recording=rec)
    assert "/world/object/mesh" in read_rrd(path)
    with pytest.raises(ValueError, match="flush_timeout"):
        viz.open_recording(flush_timeout=0)
    with pytest.raises(ValueError, match="save: folder"):
        viz.open_recording(save=tmp_path / "missing" / "x.rrd")


def test_entity_paths_lists_what_a_file_holds_at_and_below_a_prefix(box, tmp_path):
    path = tmp_path / "box.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_object(box, recording=rec)
        rr.log("/world/object2", rr.Points3D([[0.0, 0.0, 0.0]]), recording=rec)
    everything = viz.entity_paths(path)
    assert everything == sorted(str(p) for p in read_rrd(path))
    below = viz.entity_paths(path, "/world/object")
    assert below[0] == "/world/object" and "/world/object/mesh" in below
    assert "/world/object2" not in below and "/world/object2" in everything
    assert viz.entity_paths(path, "/world/object/") == below
    assert viz.entity_paths(path, "/nothing") == []
    with pytest.raises(FileNotFoundError, match="path: no such recording file"):
        viz.entity_paths(tmp_path / "missing.rrd")


def test_log_functions_validate_their_inputs(box, gripper):
    rec = viz.open_recording()
    with pytest.raises(ValueError, match="grasps must be"):
        viz.log_grasps(np.zeros((3, 4, 4)), gripper, recording=rec)
    with pytest.raises(ValueError, match="same shape"):
        viz.log_contacts(np.zeros((2, 3)), np.ones((3, 3)), recording=rec)
    with pytest.raises(ValueError, match="gripper is required"):
        viz.log_grasp_scene(box, top_grasps(), None, recording=rec)


# ---------------------------------------------------------------------------- command line
def test_view_mesh_save_runs_headless(tmp_path, monkeypatch, capsys):
    headless(monkeypatch)
    out = tmp_path / "out.rrd"
    assert main(["view", str(BOX), "--save", str(out), "--count", "20", "--seed", "1"]) == 0
    assert "rerun " + str(out) in capsys.readouterr().out
    data = read_rrd(out)
    drawn = len(forks(data)[0])
    assert 0 < drawn <= 20
    steps = column(data["/scores/epsilon"], "grasp")
    assert len(steps) == drawn


def test_view_without_flag_and_display_saves_next_to_you(tmp_path, monkeypatch, capsys,
                                                         box, gripper):
    from meshgrasp.formats.graspfile import write_grasp_file

    headless(monkeypatch)
    grasp_file = write_grasp_file(tmp_path / "box_grasps.h5", top_grasps(), obj=box,
                                  gripper=gripper, params={"friction": 0.5})
    monkeypatch.chdir(tmp_path)
    assert main(["view", str(grasp_file)]) == 0
    out = capsys.readouterr().out
    assert "box_grasps.rrd" in out and "open it with: rerun" in out
    data = read_rrd(tmp_path / "box_grasps.rrd")
    values = np.concatenate([np.asarray(v) for v in column(data["/scores/epsilon"],
                                                           "Scalars:scalars")])
    np.testing.assert_allclose(np.sort(values), np.sort(EPSILON))
    assert "/world/selected_contacts/cones" in data  # the file's friction sizes the cones


def test_view_dataset_folder_picks_the_named_object(tmp_path, monkeypatch, box, gripper):
    from meshgrasp.formats.graspfile import write_grasp_file

    headless(monkeypatch)
    (tmp_path / "data" / "grasps").mkdir(parents=True)
    write_grasp_file(tmp_path / "data" / "grasps" / "a.h5", top_grasps()[:2], obj=box,
                     gripper=gripper)
    write_grasp_file(tmp_path / "data" / "grasps" / "box.h5", top_grasps(), obj=box,
                     gripper=gripper)
    out = tmp_path / "b.rrd"
    assert main(["view", str(tmp_path / "data"), "--object", "box", "--save", str(out)]) == 0
    assert len(column(read_rrd(out)["/scores/epsilon"], "grasp")) == len(EPSILON)
    assert main(["view", str(tmp_path / "data"), "--object", "nope", "--save", str(out)]) == 2


def test_view_spawn_without_display_says_so_and_fails(monkeypatch, capsys):
    headless(monkeypatch)
    assert main(["view", str(BOX), "--spawn"]) == 1
    assert "no display" in capsys.readouterr().err


@pytest.mark.parametrize("spec, words", [
    ("nosuch", "--gripper must be a preset"),
    ('{"bogus": 1}', "unknown gripper parameters: 'bogus'"),
])
def test_view_refuses_a_bad_gripper_before_reading_the_mesh(tmp_path, monkeypatch, capsys,
                                                            spec, words):
    headless(monkeypatch)
    damaged = tmp_path / "damaged.obj"
    damaged.write_text("not a mesh")
    argv = ["view", str(damaged), "--save", str(tmp_path / "v.rrd")]
    assert main([*argv, "--gripper", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err
    assert main(argv) == 2  # the mesh's own error without the bad gripper
    assert "damaged.obj" in capsys.readouterr().err


@pytest.mark.slow
def test_python_m_meshgrasp_view_saves_in_a_subprocess(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = tmp_path / "sub.rrd"
    proc = subprocess.run([sys.executable, "-m", "meshgrasp", "view", str(BOX), "--save",
                           str(out), "--count", "10"], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and "/world/object/mesh" in read_rrd(out)


@pytest.mark.slow
def test_view_connect_streams_to_a_running_proxy(tmp_path, monkeypatch, capsys):
    import shutil
    import socket
    import time

    rerun_exe = shutil.which("rerun") or shutil.which("rerun", path=os.path.dirname(
        sys.executable))
    if rerun_exe is None:
        pytest.skip("no rerun executable")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # Its own process group: the `rerun` script starts the viewer binary as a child, and
    # both must go at the end.
    proxy = subprocess.Popen([rerun_exe, "--serve-grpc", "--port", str(port)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    try:
        # A generous wait, and a clear failure if the proxy never listens: on a loaded
        # 2-core machine the viewer binary can take well over 10 s to start.
        deadline = time.monotonic() + 60
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert proxy.poll() is None, "the rerun proxy exited before it listened"
            assert time.monotonic() < deadline, f"no rerun proxy on port {port} after 60 s"
            time.sleep(0.05)
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        assert main(["view", str(BOX), "--count", "5", "--connect", url]) == 0
        assert f"to the viewer at {url}" in capsys.readouterr().out
    finally:
        import signal

        os.killpg(proxy.pid, signal.SIGTERM)
        proxy.wait(timeout=10)
    assert main(["view", str(BOX), "--connect", "localhost:9876"]) == 2  # not a rerun URL
    assert "rerun URL" in capsys.readouterr().err


def test_view_npz_archive_needs_and_uses_the_mesh(tmp_path, monkeypatch, gripper):
    import dataclasses
    import json

    headless(monkeypatch)
    g = top_grasps()
    archive = tmp_path / "box.npz"
    np.savez(archive, **{f.name: getattr(g, f.name) for f in dataclasses.fields(g)},
             gripper=json.dumps(gripper.to_dict()), params=json.dumps({"friction": 0.5}))
    out = tmp_path / "npz.rrd"
    assert main(["view", str(archive), "--save", str(out)]) == 2  # no --mesh: told to give it
    assert main(["view", str(archive), "--mesh", str(BOX), "--save", str(out)]) == 0
    values = np.concatenate([np.asarray(v) for v in column(read_rrd(out)["/scores/epsilon"],
                                                           "Scalars:scalars")])
    np.testing.assert_allclose(values, np.sort(EPSILON)[::-1])


def test_view_dataset_folder_of_grasp_files_finds_objects_by_key_or_stem(
        tmp_path, monkeypatch, capsys, box, gripper):
    from meshgrasp.formats.graspfile import write_grasp_file

    headless(monkeypatch)
    grasps = tmp_path / "data" / "grasps"
    grasps.mkdir(parents=True)
    for stem in ("a", "box", "shelf__mug"):  # a key "shelf/mug" names shelf__mug.h5
        write_grasp_file(grasps / f"{stem}.h5", top_grasps()[:2], obj=box, gripper=gripper)
    out = tmp_path / "v.rrd"
    assert main(["view", str(tmp_path / "data"), "--object", "shelf/mug", "--save",
                 str(out)]) == 0
    assert "box: 2 grasps" in capsys.readouterr().out
