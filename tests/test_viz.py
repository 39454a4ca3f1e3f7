"""meshgrasp.viz and ``meshgrasp view``: recordings saved to .rrd and read back with rerun's
own reader (``rerun.chunk.RrdReader``), no viewer."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

rr = pytest.importorskip("rerun")

from meshgrasp import viz  # noqa: E402
from meshgrasp.cli import main  # noqa: E402
from meshgrasp.grasps import ContactSets, Grasps  # noqa: E402
from meshgrasp.grippers import ParallelJawGripper, base_poses  # noqa: E402
from meshgrasp.objects import load_object  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
BOX = ROOT / "assets" / "box.obj"  # 6 x 4 x 10 cm, centred at the origin


# ---------------------------------------------------------------------------- helpers
def read_rrd(path: pathlib.Path) -> dict[str, list]:
    """Entity path -> record batches of its chunks, via rerun's RRD reader."""
    store = rr.chunk.RrdReader(path).stream().collect()
    out: dict[str, list] = {}
    for chunk in store.stream():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def column(batches: list, name: str) -> list:
    """Every row of component column ``name`` (e.g. ``"Mesh3D:albedo_factor"``)."""
    rows: list = []
    for b in batches:
        if name in b.schema.names:
            rows += b.column(name).to_pylist()
    return rows


def rgba(packed: int) -> tuple[int, int, int, int]:
    """rerun stores colours as 0xRRGGBBAA."""
    return ((packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255, packed & 255)


@pytest.fixture(scope="module")
def box():
    return load_object(BOX)


@pytest.fixture(scope="module")
def gripper():
    return ParallelJawGripper()


# Top grasps on the box: approach -z, close along x across its 6 cm; each at its own centre
# so that a grasp can be found again by its translation. Poses are in the default gripper's
# base frame (its grasp centre TCP_OFFSET along the approach).
TCP_OFFSET = ParallelJawGripper().tcp_offset
EPSILON = np.array([0.05, 0.20, 0.0, 0.10, 0.15, 0.0, 0.01])


def top_grasps(epsilon: np.ndarray = EPSILON) -> Grasps:
    n = len(epsilon)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = np.diag([1.0, -1.0, -1.0])
    poses[:, 1, 3] = np.linspace(-0.015, 0.015, n)
    poses[:, 2, 3] = np.linspace(0.0, 0.03, n)
    x = np.array([1.0, 0.0, 0.0])
    centres = poses[:, :3, 3]
    contacts = np.stack([centres - 0.03 * x, centres + 0.03 * x], axis=1)
    normals = np.broadcast_to(np.stack([x, -x]), (n, 2, 3)).copy()
    return Grasps(poses=base_poses(poses, TCP_OFFSET), widths=np.full(n, 0.06),
                  contacts=contacts, normals=normals, force_closure=epsilon > 0,
                  epsilon=epsilon.astype(float), tcp_offsets=np.full(n, TCP_OFFSET))


@pytest.fixture(scope="module")
def scene(box, gripper, tmp_path_factory):
    path = tmp_path_factory.mktemp("viz") / "scene.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), gripper, friction=0.5,
                            summary={"sampler": "by hand"}, recording=rec)
    return path, read_rrd(path)


def instances_by_entity(data: dict[str, list]) -> dict[str, np.ndarray]:
    """Mesh-gripper crowd: bin entity path -> the instance translations drawn there."""
    out = {}
    for path, batches in data.items():
        if path.startswith("/world/grasps/") and column(batches,
                                                        "InstancePoses3D:translations"):
            (rows,) = column(batches, "InstancePoses3D:translations")
            out[path] = np.asarray(rows)
    return out


def finger_boxes(data: dict[str, list]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Box-gripper crowd: centres (d, 2, 3), half sizes (d, 2, 3), RGBA (d, 2, 4) of the
    two finger boxes of each drawn grasp."""
    batches = data["/world/grasps/fingers"]
    ((centers,), (half,)) = column(batches, "Boxes3D:centers"), column(batches,
                                                                       "Boxes3D:half_sizes")
    (colours,) = column(batches, "Boxes3D:colors")
    return (np.asarray(centers).reshape(-1, 2, 3), np.asarray(half).reshape(-1, 2, 3),
            np.asarray([rgba(c) for c in colours]).reshape(-1, 2, 4))


def which_grasp(finger_centres: np.ndarray, grasps: Grasps, gripper) -> np.ndarray:
    """Index into ``grasps`` of each drawn grasp, found from where its fingers are: their
    midpoint is the base frame's point (0, 0, finger z) whatever the width."""
    z = gripper.tcp_offset + gripper.contact_depth - gripper.finger_length / 2
    expected = grasps.poses[:, :3, 3] + z * grasps.poses[:, :3, 2]
    mid = finger_centres.mean(axis=1)
    return np.argmin(np.linalg.norm(mid[:, None] - expected[None], axis=2), axis=1)


def axes_midpoints(data: dict[str, list]) -> np.ndarray:
    (strips,) = column(data["/world/grasps/axes"], "LineStrips3D:strips")
    return np.asarray([np.mean(s, axis=0) for s in strips])


# ---------------------------------------------------------------------------- recordings
def test_saved_recording_holds_the_expected_entities(scene):
    path, data = scene
    expected = {"/world", "/world/object", "/world/object/mesh",
                "/world/object/parts/part_000", "/world/object/center_of_mass",
                "/world/grasps/fingers", "/world/grasps/palms", "/world/grasps/axes",
                "/world/grasps/contacts", "/world/selected", "/world/selected/fingers",
                "/world/selected/palm", "/world/selected_contacts/axis",
                "/world/selected_contacts/points",
                "/world/selected_contacts/normals", "/world/selected_contacts/cones",
                "/scores/epsilon", "/summary"}
    assert expected <= set(data)
    assert column(data["/world"], "ViewCoordinates:xyz")  # the up axis, declared once
    reader = rr.chunk.RrdReader(path)
    (blueprint,) = reader.blueprints()  # the default layout went along
    hidden = set()
    for chunk in reader.stream(store=blueprint).collect().stream():
        b = chunk.to_record_batch()
        if "EntityBehavior:visible" in b.schema.names and \
                b.column("EntityBehavior:visible").to_pylist() == [[False]]:
            hidden.add(str(chunk.entity_path).split("/overrides", 1)[1])
    # It hides the convex parts and the crowd's palms, and nothing else.
    assert hidden == {"/world/object/parts/visualizers", "/world/grasps/palms/visualizers"}


def test_every_grasp_is_drawn_once_with_the_gripper_boxes_at_its_width(scene, gripper):
    _, data = scene
    grasps = top_grasps()
    centres, half, _ = finger_boxes(data)
    assert len(centres) == len(EPSILON)
    idx = which_grasp(centres, grasps, gripper)
    assert sorted(idx) == list(range(len(EPSILON)))  # each grasp once
    (palms,) = column(data["/world/grasps/palms"], "Boxes3D:centers")
    (palm_half,) = column(data["/world/grasps/palms"], "Boxes3D:half_sizes")
    for k, i in enumerate(idx):
        # Back in the gripper frame the boxes are the gripper's own, closed to the width.
        extents, transforms = gripper.boxes(grasps.widths[i])
        inv = np.linalg.inv(grasps.poses[i])
        local = centres[k] @ inv[:3, :3].T + inv[:3, 3]
        np.testing.assert_allclose(local, transforms[:2, :3, 3], atol=1e-6)
        np.testing.assert_allclose(half[k], extents[:2] / 2, atol=1e-6)
        palm = np.asarray(palms[k]) @ inv[:3, :3].T + inv[:3, 3]
        np.testing.assert_allclose(palm, transforms[2, :3, 3], atol=1e-6)
        np.testing.assert_allclose(palm_half[k], extents[2] / 2, atol=1e-6)
    # The contact axes pass through both contacts of each grasp.
    (strips,) = column(data["/world/grasps/axes"], "LineStrips3D:strips")
    for strip in strips:
        a, b = np.asarray(strip)
        i = int(np.argmin(np.linalg.norm(grasps.tcp_poses[:, :3, 3] - (a + b) / 2, axis=1)))
        for c in grasps.contacts[i]:
            t = (c - a) @ (b - a) / np.dot(b - a, b - a)
            assert 0 < t < 1
            np.testing.assert_allclose(a + t * (b - a), c, atol=1e-6)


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


def test_a_mesh_gripper_is_drawn_as_its_mesh_coloured_by_epsilon(box, tmp_path):
    import trimesh

    finger = trimesh.creation.box(extents=(0.01, 0.02, 0.04))
    finger.apply_translation((0.005, 0.0, TCP_OFFSET))
    meshy = ParallelJawGripper.from_mesh(finger, max_width=0.08, tcp_offset=TCP_OFFSET)
    path = tmp_path / "mesh.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), meshy, friction=0.5, recording=rec)
    data = read_rrd(path)
    assert "/world/grasps/fingers" not in data and "/world/selected/gripper" in data
    grasps = top_grasps()
    by_entity = instances_by_entity(data)
    assert sum(len(t) for t in by_entity.values()) == len(EPSILON)
    assert len(by_entity["/world/grasps/failures"]) == int((EPSILON == 0).sum())
    (vertices,) = column(data["/world/grasps/failures"], "Mesh3D:vertex_positions")
    np.testing.assert_allclose(np.asarray(vertices), meshy.mesh().vertices, atol=1e-6)
    where = {}
    for path_, translations in by_entity.items():
        (albedo,) = column(data[path_], "Mesh3D:albedo_factor")
        colour = rgba(albedo[0])[:3]
        if path_.endswith("failures"):
            assert colour == viz.FAILURE_COLOR[:3]
        else:
            assert colour == tuple(viz.bin_colors()[int(path_.rsplit("_", 1)[1]), :3])
        for t in translations:
            where[int(np.argmin(np.linalg.norm(grasps.poses[:, :3, 3] - t, axis=1)))] = path_
    assert where[int(np.argmax(EPSILON))] == f"/world/grasps/eps_{viz.NUM_BINS - 1:02d}"
    assert {where[i] for i in np.flatnonzero(EPSILON == 0)} == {"/world/grasps/failures"}
    batches = [b for b in data["/world/selected/gripper"] if "grasp" in b.schema.names]
    colours = [rgba(r[0]) for r in column(batches, "Mesh3D:albedo_factor")]
    assert colours[0][:3] == tuple(viz.bin_colors()[-1, :3])
    assert colours[-1][:3] == viz.FAILURE_COLOR[:3]


def test_epsilon_over_the_grasp_timeline_is_best_first(scene):
    _, data = scene
    batches = data["/scores/epsilon"]
    values = np.concatenate([np.asarray(v) for v in column(batches, "Scalars:scalars")])
    steps = np.asarray(column(batches, "grasp"))
    np.testing.assert_allclose(values[np.argsort(steps)], np.sort(EPSILON)[::-1])
    np.testing.assert_array_equal(np.sort(steps), np.arange(len(EPSILON)))


def test_selected_pose_at_step_i_is_the_ith_best_grasp(scene):
    _, data = scene
    batches = [b for b in data["/world/selected"] if "grasp" in b.schema.names]
    steps = np.asarray(column(batches, "grasp"))
    translations = np.asarray([row[0] for row in column(batches, "Transform3D:translation")])
    best_first = top_grasps().sorted_best_first()
    np.testing.assert_allclose(translations[np.argsort(steps)], best_first.poses[:, :3, 3],
                               atol=1e-6)
    points = column(data["/world/selected_contacts/points"], "Points3D:positions")
    assert [len(p) for p in points] == [2] * len(EPSILON)


def _bin_of(colour) -> int:
    """The epsilon bin of a drawn colour, -1 for the failure colour."""
    if tuple(colour[:3]) == viz.FAILURE_COLOR[:3]:
        return -1
    (b,) = np.flatnonzero((viz.bin_colors()[:, :3] == np.asarray(colour[:3])).all(axis=1))
    return int(b)


def test_colours_follow_epsilon(scene, gripper):
    _, data = scene
    grasps = top_grasps()
    centres, _, colours = finger_boxes(data)
    assert (colours[:, 0] == colours[:, 1]).all()  # both fingers of a grasp alike
    assert (colours[:, :, 3] == viz.crowd_finger_alpha(len(EPSILON))).all()
    where = {int(i): _bin_of(c) for i, c in zip(which_grasp(centres, grasps, gripper),
                                                 colours[:, 0], strict=True)}
    assert where[int(np.argmax(EPSILON))] == viz.NUM_BINS - 1
    assert {where[i] for i in np.flatnonzero(EPSILON == 0)} == {-1}  # failures: red
    assert all(where[i] >= 0 for i in np.flatnonzero(EPSILON > 0))
    # Among force-closure grasps a larger epsilon never lands in a lower bin.
    fc = np.flatnonzero(EPSILON > 0)
    bins = [where[i] for i in fc[np.argsort(EPSILON[fc])]]
    assert bins == sorted(bins) and bins[0] < bins[-1]
    # The contact axes and contacts carry their grasp's colour.
    (axis_colours,) = column(data["/world/grasps/axes"], "LineStrips3D:colors")
    for mid, c in zip(axes_midpoints(data), axis_colours, strict=True):
        i = int(np.argmin(np.linalg.norm(grasps.tcp_poses[:, :3, 3] - mid, axis=1)))
        assert _bin_of(rgba(c)) == where[i]
    # The palms are the grasp's colour, faint.
    (palm_colours,) = column(data["/world/grasps/palms"], "Boxes3D:colors")
    assert {rgba(c)[3] for c in palm_colours} == {viz.CROWD_PALM_ALPHA}
    # The step-through gripper: best grasp in the top colour, the last one a failure.
    batches = [b for b in data["/world/selected/fingers"] if "grasp" in b.schema.names]
    steps = column(batches, "grasp")
    rows = [[rgba(c) for c in r] for r in column(batches, "Boxes3D:colors")]
    rows = [rows[j] for j in np.argsort(steps)]
    assert all(len(r) == 2 for r in rows)
    expected = viz.epsilon_colors(np.sort(EPSILON)[::-1], np.sort(EPSILON)[::-1] > 0)
    assert [r[0][:3] for r in rows] == [tuple(c[:3]) for c in expected]
    assert rows[0][0][:3] == tuple(viz.bin_colors()[-1, :3])
    assert rows[-1][0][:3] == viz.FAILURE_COLOR[:3]


def test_crowd_fingers_fade_as_the_crowd_grows():
    alphas = [viz.crowd_finger_alpha(n) for n in (1, viz.CROWD_FEW, 4 * viz.CROWD_FEW, 10**6)]
    assert alphas[0] == alphas[1] == viz.CROWD_FINGER_ALPHA
    assert alphas[2] == round(viz.CROWD_FINGER_ALPHA / 2)  # 1 / sqrt(4)
    assert alphas[3] == 30  # the floor


def test_selected_fingers_close_on_each_grasp_width(scene, gripper):
    _, data = scene
    batches = [b for b in data["/world/selected/fingers"] if "grasp" in b.schema.names]
    steps = np.asarray(column(batches, "grasp"))
    centres = [np.asarray(r) for r in column(batches, "Boxes3D:centers")]
    best_first = top_grasps().sorted_best_first()
    for j, step in enumerate(steps):
        np.testing.assert_allclose(centres[j], gripper.boxes(best_first.widths[step])[1][:2,
                                                                                         :3, 3],
                                   atol=1e-6)
    axes = column(data["/world/selected_contacts/axis"], "LineStrips3D:strips")
    assert len(axes) == len(EPSILON)


def test_summary_counts_and_quantiles(box, gripper):
    text = viz.summary_markdown(top_grasps(), {"object": "box"})
    assert "grasps: 7" in text and "force closure: 5" in text and "not force closure: 2" in text
    assert "| 0.01 | 0.05 | 0.1 | 0.15 | 0.2 |" in text  # min, quartiles, max of the 5


def test_max_grasps_draws_the_best_and_steps_through_all(box, gripper, tmp_path):
    path = tmp_path / "best3.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, top_grasps(), gripper, max_grasps=3, recording=rec)
    data = read_rrd(path)
    drawn = axes_midpoints(data)
    best3 = top_grasps().sorted_best_first().tcp_poses[:3, :3, 3]
    np.testing.assert_allclose(np.sort(drawn, axis=0), np.sort(best3, axis=0), atol=1e-6)
    centres, _, _ = finger_boxes(data)
    assert sorted(which_grasp(centres, top_grasps(), gripper)) == sorted(
        np.argsort(-EPSILON, kind="stable")[:3])
    assert len(column(data["/scores/epsilon"], "grasp")) == len(EPSILON)
    assert len(column(data["/world/selected"], "grasp")) == len(EPSILON)
    assert "/world/selected_contacts/cones" not in data  # no friction given, no cones
    (text,) = column(data["/summary"], "TextDocument:text")
    assert "grasps: 7" in text[0] and "drawn together: the best 3" in text[0]


def test_contact_sets_are_logged_without_a_gripper(box, tmp_path):
    sets = ContactSets(contacts=np.array([[[0.03, 0, 0], [-0.03, 0, 0], [0, 0.02, 0]]] * 2),
                       normals=np.array([[[-1.0, 0, 0], [1, 0, 0], [0, -1, 0]]] * 2),
                       force_closure=np.array([True, False]), epsilon=np.array([0.1, 0.0]))
    path = tmp_path / "sets.rrd"
    with viz.open_recording(save=path) as rec:
        viz.log_grasp_scene(box, sets, None, friction=0.4, recording=rec)
    data = read_rrd(path)
    (points,) = column(data["/world/contact_sets/points"], "Points3D:positions")
    assert len(points) == 6
    assert [len(p) for p in column(data["/world/selected_contacts/points"],
                                   "Points3D:positions")] == [3, 3]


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
    from meshgrasp.wrench import cone_edges  # the very edges the wrench matrix uses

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
    mpl = pytest.importorskip("matplotlib")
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


def test_open_recording_flushes_at_the_end_of_its_block_even_after_an_error(box, tmp_path):
    path = tmp_path / "partial.rrd"
    with pytest.raises(KeyError, match="boom"):
        with viz.open_recording(save=path) as rec:
            viz.log_object(box, recording=rec)
            raise KeyError("boom")
    assert "/world/object/mesh" in read_rrd(path)  # what was logged before is kept
    with pytest.raises(ValueError, match="flush_timeout"):
        viz.open_recording(flush_timeout=0)
    with pytest.raises(ValueError, match="save: folder"):
        viz.open_recording(save=tmp_path / "missing" / "x.rrd")


def test_log_functions_validate_their_inputs(box, gripper):
    rec = viz.open_recording()
    with pytest.raises(ValueError, match="grasps must be"):
        viz.log_grasps(np.zeros((3, 4, 4)), gripper, recording=rec)
    with pytest.raises(ValueError, match="same shape"):
        viz.log_contacts(np.zeros((2, 3)), np.ones((3, 3)), recording=rec)
    with pytest.raises(ValueError, match="gripper is required"):
        viz.log_grasp_scene(box, top_grasps(), None, recording=rec)


# ---------------------------------------------------------------------------- command line
def headless(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")


def test_view_mesh_save_runs_headless(tmp_path, monkeypatch, capsys):
    headless(monkeypatch)
    out = tmp_path / "out.rrd"
    assert main(["view", str(BOX), "--save", str(out), "--count", "20", "--seed", "1"]) == 0
    assert "rerun " + str(out) in capsys.readouterr().out
    data = read_rrd(out)
    drawn = len(finger_boxes(data)[0])
    assert 0 < drawn <= 20 and len(axes_midpoints(data)) == drawn
    steps = column(data["/scores/epsilon"], "grasp")
    assert len(steps) == drawn


def test_view_without_flag_and_display_saves_next_to_you(tmp_path, monkeypatch, capsys,
                                                         box, gripper):
    from meshgrasp.graspfile import write_grasp_file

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
    from meshgrasp.graspfile import write_grasp_file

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


def test_python_m_meshgrasp_view_saves_in_a_subprocess(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = tmp_path / "sub.rrd"
    proc = subprocess.run([sys.executable, "-m", "meshgrasp", "view", str(BOX), "--save",
                           str(out), "--count", "10"], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and "/world/object/mesh" in read_rrd(out)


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


def test_view_dataset_folder_without_object_says_which_is_shown_and_how_to_pick(
        tmp_path, monkeypatch, capsys, box, gripper):
    from meshgrasp.graspfile import write_grasp_file

    headless(monkeypatch)
    grasps = tmp_path / "data" / "grasps"
    grasps.mkdir(parents=True)
    for stem in ("a", "box", "shelf__mug"):  # a key "shelf/mug" names shelf__mug.h5
        write_grasp_file(grasps / f"{stem}.h5", top_grasps()[:2], obj=box, gripper=gripper)
    out = tmp_path / "v.rrd"
    assert main(["view", str(tmp_path / "data"), "--save", str(out)]) == 0
    text = capsys.readouterr().out
    assert "showing object a, the first of 3" in text
    assert "2 others" in text and "--object NAME" in text and "--object box" in text
    assert main(["view", str(tmp_path / "data"), "--object", "shelf/mug", "--save",
                 str(out)]) == 0
    assert "showing" not in capsys.readouterr().out  # named: no note


def test_view_dataset_folder_with_one_object_says_it_is_the_only_one(
        tmp_path, monkeypatch, capsys, box, gripper):
    from meshgrasp.graspfile import write_grasp_file

    headless(monkeypatch)
    (tmp_path / "data").mkdir()
    write_grasp_file(tmp_path / "data" / "box.h5", top_grasps()[:2], obj=box, gripper=gripper)
    assert main(["view", str(tmp_path / "data"), "--save", str(tmp_path / "v.rrd")]) == 0
    assert "showing object box, the only one in" in capsys.readouterr().out
