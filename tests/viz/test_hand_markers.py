"""Each grasp drawn in its gripper's own shape, the gripper its grasp file records: the
contact sheet's box outlines (pads, palm, links) and the rerun step-through's boxes, closed
to the grasp's width."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from _rerun import BOX, column, headless, read_rrd

from meshgrasp.cli import main
from meshgrasp.formats.graspfile import write_grasp_file
from meshgrasp.gripper import preset
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps
from meshgrasp.viz.datasets import read_object
from meshgrasp.viz.geometry import box_edges, quaternions_xyzw
from meshgrasp.viz.sheet import contact_sheet, hand_outlines


@pytest.fixture(scope="module")
def grasps_2f140(tmp_path_factory):
    """A grasp file of 4 grasps on the box sampled for the Robotiq 2F-140, in a folder of
    its own (a dataset of copied grasp files), and the gripper."""
    gripper = preset("robotiq-2f140")
    obj = load_object(BOX)
    grasps = sample_antipodal_grasps(obj, gripper, 4, rng=0)
    folder = tmp_path_factory.mktemp("hands") / "data"
    folder.mkdir()
    path = write_grasp_file(folder / "box.h5", grasps, obj=obj, gripper=gripper)
    return path, gripper


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    poses[:, :3, 3] = rng.uniform(-0.2, 0.2, (n, 3))
    return poses


def test_box_edges_are_the_twelve_edges_of_each_box():
    rng = np.random.default_rng(0)
    extents = rng.uniform(0.01, 0.1, (3, 3))
    transforms = _random_poses(rng, 3)
    edges = box_edges(extents, transforms)
    assert edges.shape == (3, 12, 2, 3)
    for e, t, seg in zip(extents, transforms, edges, strict=True):
        corners = trimesh.creation.box(extents=e, transform=t).vertices
        ends = seg.reshape(-1, 3)
        # every end is a corner, every corner ends three edges
        d = np.linalg.norm(ends[:, None] - corners[None], axis=2)
        assert d.min(axis=1).max() < 1e-12
        np.testing.assert_array_equal(np.bincount(d.argmin(axis=1), minlength=8), 3)
        # four edges along each of the box's own axes, each as long as that side
        direction = (seg[:, 1] - seg[:, 0]) @ t[:3, :3]  # in the box's frame
        np.testing.assert_allclose(np.sort(np.abs(direction).max(axis=1)),
                                   np.sort(np.repeat(e, 4)), atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "robotiq-2f85", "robotiq-2f140"])
def test_hand_outlines_are_the_grippers_boxes_closed_and_posed(name):
    gripper = preset(name)
    rng = np.random.default_rng(1)
    poses = _random_poses(rng, 4)
    widths = rng.uniform(gripper.min_width, gripper.max_width, 4)
    segments, pads = hand_outlines(gripper, poses, widths)
    m = len(gripper.boxes()[0])
    assert m == 3 + 2 * len(gripper.links)  # fingers, palm and both sides of every link
    assert segments.shape == (4 * m * 12, 2, 3) and pads.shape == (4 * m * 12,)
    drawn = segments.reshape(4, m, 12, 2, 3)
    for i in range(4):
        extents, transforms = gripper.boxes(widths[i])  # the boxes fcl checks at width i
        expected = box_edges(extents, poses[i] @ transforms)
        np.testing.assert_allclose(drawn[i], expected, atol=1e-12)
    fingers = np.broadcast_to(np.arange(m)[None, :, None] < 2, (4, m, 12))
    np.testing.assert_array_equal(pads.reshape(4, m, 12), fingers)


def test_hand_outlines_of_a_mesh_gripper_are_none():
    finger = trimesh.creation.box(extents=(0.01, 0.02, 0.04))
    finger.apply_translation((0.005, 0.0, 0.1))
    gripper = ParallelJawGripper.from_mesh(finger, max_width=0.08, tcp_offset=0.1)
    assert hand_outlines(gripper, np.eye(4)[None], [0.04]) is None


@pytest.mark.slow  # matplotlib renders the sheet
def test_contact_sheet_draws_the_hand_the_grasp_file_records(grasps_2f140, tmp_path,
                                                             monkeypatch):
    import mpl_toolkits.mplot3d.art3d as art3d

    drawn: list[np.ndarray] = []

    class Recorded(art3d.Line3DCollection):
        def __init__(self, segments, *args, **kwargs):
            if len(segments):  # the axes make empty ones of their own
                drawn.append(np.asarray(segments, dtype=np.float64))
            super().__init__(segments, *args, **kwargs)

    monkeypatch.setattr(art3d, "Line3DCollection", Recorded)
    path, gripper = grasps_2f140
    done = contact_sheet(path.parent, tmp_path / "sheet.png", max_grasps=None, dpi=20)
    assert done["objects"] == 1 and done["skipped"] == []
    assert len(drawn) == 1
    stored = read_object("box", path).grasps  # best first, as the sheet draws them
    expected, _ = hand_outlines(gripper, stored.poses, stored.widths)
    assert drawn[0].shape == (len(stored) * 11 * 12, 2, 3)  # 11 boxes per 2F-140 hand
    np.testing.assert_allclose(drawn[0], expected, atol=1e-9)
    panda, _ = hand_outlines(ParallelJawGripper(), stored.poses, stored.widths)
    assert len(panda) != len(drawn[0])  # not the default hand


def test_view_steps_through_the_hand_the_grasp_file_records(grasps_2f140, tmp_path,
                                                            monkeypatch):
    """`meshgrasp view` of a 2F-140 grasp file: the selected grasp's fingers are its two
    finger boxes and its palm entity the palm and both sides of its four links, each box
    at its size and lean, closed to that grasp's width."""
    headless(monkeypatch)
    path, gripper = grasps_2f140
    out = tmp_path / "box.rrd"
    assert main(["view", str(path), "--rrd", str(out)]) == 0
    data = read_rrd(out)
    stored = read_object("box", path).grasps
    extents, open_hand = gripper.boxes()
    assert len(extents) == 11
    for entity, sel in (("/world/selected/fingers", slice(0, 2)),
                        ("/world/selected/palm", slice(2, None))):
        batches = data[entity]
        np.testing.assert_allclose(column(batches, "Boxes3D:half_sizes")[0],
                                   0.5 * extents[sel], atol=1e-6)
        np.testing.assert_allclose(column(batches, "Boxes3D:quaternions")[0],
                                   quaternions_xyzw(open_hand[sel, :3, :3]), atol=1e-6)
        rows = [np.asarray(r) for r in column(batches, "Boxes3D:centers")]
        assert len(rows) == len(stored)
        expected = [gripper.boxes(w)[1][sel, :3, 3] for w in stored.widths]
        for r in rows:  # each grasp's boxes at its own width
            assert any(np.allclose(r, e, atol=1e-6) for e in expected)
        assert not np.allclose(rows[0], open_hand[sel, :3, 3])  # closed, not open


def test_physics_replay_draws_each_hand_box_at_its_lean_and_opening(tmp_path):
    """The replayed trial's hand is the gripper's boxes at each frame's opening, the 2F-85's
    leaning links rotated as fcl and the step-through have them (not axis-aligned)."""
    from meshgrasp.physics.simulate import Trajectory
    from meshgrasp.viz import open_recording
    from meshgrasp.viz.physics_replay import log_trial

    gripper = preset("robotiq-2f85")
    hand = np.eye(4)
    hand[2, 3] = -gripper.tcp_offset
    openings = [gripper.max_width, 0.04]
    trial = Trajectory(times=[0.0, 0.5], object_poses=[np.eye(4)] * 2,
                       hand_poses=[hand] * 2, opening=openings)
    out = tmp_path / "trial.rrd"
    with open_recording(save=out) as rec:
        log_trial(load_object(BOX), gripper, trial, recording=rec)
    batches = read_rrd(out)["/world/trial/hand/boxes"]
    quaternions = [np.asarray(q) for q in column(batches, "Boxes3D:quaternions")]
    centres = [np.asarray(c) for c in column(batches, "Boxes3D:centers")]
    assert len(quaternions) == len(centres) == 2
    for width, q, c in zip(openings, quaternions, centres, strict=True):
        extents, transforms = gripper.boxes(width)
        assert len(q) == len(extents) == 3 + 2 * len(gripper.links)
        expected = quaternions_xyzw(transforms[:, :3, :3])
        same = np.isclose(np.abs(np.sum(q * expected, axis=1)), 1.0, atol=1e-6)  # q ~ -q
        assert same.all()
        np.testing.assert_allclose(c, transforms[:, :3, 3], atol=1e-6)
    assert not np.allclose(np.abs(quaternions[0][:, 3]), 1.0)  # some boxes lean
