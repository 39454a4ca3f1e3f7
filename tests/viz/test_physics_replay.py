"""rerun views of the physics check, read back from a saved recording."""

from __future__ import annotations

import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import rerun as rr
import trimesh

pytestmark = pytest.mark.slow  # MuJoCo trials

from meshgrasp import viz  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics.simulate import (  # noqa: E402
    START_CLEARANCE,
    replay_grasp,
    simulate_grasps,
)
from meshgrasp.sampling.antipodal import sample_antipodal_grasps  # noqa: E402
from meshgrasp.viz.physics_replay import (  # noqa: E402
    HELD_COLOR,
    LOST_COLOR,
    log_physics_labels,
    log_trial,
    physics_colors,
)

GRIPPER = ParallelJawGripper()


def _read(path):
    store = rr.chunk.RrdReader(path).stream().collect()
    out: dict[str, list] = {}
    for chunk in store.stream():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def _column(batches, name):
    rows: list = []
    for b in batches:
        if name in b.schema.names:
            rows += b.column(name).to_pylist()
    return rows


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))


def test_replayed_trial_logs_object_and_hand_over_sim_time(box, tmp_path):
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = (0.0, 0.0, 0.03 + GRIPPER.tcp_offset)
    result, trajectory = replay_grasp(box, GRIPPER, pose)
    path = tmp_path / "trial.rrd"
    rec = viz.open_recording(save=path)
    log_trial(box, GRIPPER, trajectory, result, recording=rec)
    rec.flush()
    rec.disconnect()
    entities = _read(path)
    frames = len(trajectory.times)
    translations = _column(entities["/world/trial/object"], "Transform3D:translation")
    assert len(translations) == frames
    assert translations[-1][0][2] == pytest.approx(0.05, abs=0.005)  # lifted with the hand
    sizes = _column(entities["/world/trial/hand/boxes"], "Boxes3D:half_sizes")
    assert len(sizes) == frames
    centres = _column(entities["/world/trial/hand/boxes"], "Boxes3D:centers")
    first, last = np.asarray(centres[0]), np.asarray(centres[-1])  # (3 boxes, 3)
    # the fingers closed from 2 mm outside each side (the trial's start) onto the 4 cm box
    assert first[1, 0] - first[0, 0] == pytest.approx(0.04 + 2 * START_CLEARANCE
                                                      + GRIPPER.finger_thickness, abs=1e-4)
    assert last[1, 0] - last[0, 0] == pytest.approx(0.04 + GRIPPER.finger_thickness,
                                                    abs=0.002)
    assert "/world/trial/object/mesh" in entities


def test_physics_crowd_is_coloured_by_the_label(box, tmp_path):
    grasps = sample_antipodal_grasps(box, GRIPPER, 4, rng=0)
    results = simulate_grasps(box, GRIPPER, grasps, rng=0)
    held = results.held.copy()
    held[0] = not held[0]  # both colours present
    results = type(results)(held=held, drift=results.drift, rotation=results.rotation,
                            time_of_loss=results.time_of_loss, contacts=results.contacts,
                            protocol=results.protocol)
    path = tmp_path / "crowd.rrd"
    rec = viz.open_recording(save=path)
    log_physics_labels(grasps, results, recording=rec)
    rec.flush()
    rec.disconnect()
    colors = _column(_read(path)["/world/physics/axes"], "LineStrips3D:colors")[0]
    expected = physics_colors(held)
    packed = [(int(r) << 24) | (int(g) << 16) | (int(b) << 8) | int(a) for r, g, b, a in expected]
    assert colors == packed
    assert tuple(expected[0]) in (HELD_COLOR, LOST_COLOR)
