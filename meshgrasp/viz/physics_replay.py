"""rerun views of the physics check: a replayed trial over simulated time, and grasps
coloured by their physics label.

:func:`log_trial` logs what :func:`meshgrasp.physics.simulate.replay_grasp` recorded: the object
and the gripper (palm and fingers at their opening) at every frame on the ``sim_time``
timeline, under ``world/trial``. :func:`log_physics_labels` logs a crowd of grasps (the
contact axis and grasp centre of each) coloured green where the object was held and red
where it was lost, under ``world/physics``, beside the epsilon-coloured crowd of
:mod:`meshgrasp.viz`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp.viz.colors import OBJECT_COLOR
from meshgrasp.viz.recording import rerun_sdk, stream
from meshgrasp.viz.writers import mesh3d

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

    from meshgrasp.grasps import Grasps
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject
    from meshgrasp.physics.simulate import PhysicsResults, Trajectory

__all__ = ["SIM_TIMELINE", "TRIAL", "log_physics_labels", "log_trial", "physics_colors"]

SIM_TIMELINE = "sim_time"
#: Where :func:`log_trial` logs a trial by default.
TRIAL = "world/trial"
HELD_COLOR = (40, 170, 70, 255)
LOST_COLOR = (210, 50, 40, 255)
GRIPPER_COLOR = (90, 90, 110, 255)


def physics_colors(held: Any) -> np.ndarray:
    """(n, 4) uint8 RGBA: green where held, red where lost.

    Examples
    --------
    >>> from meshgrasp.viz.physics_replay import physics_colors
    >>> physics_colors([True, False])
    array([[ 40, 170,  70, 255],
           [210,  50,  40, 255]], dtype=uint8)
    """
    held = np.asarray(held, dtype=bool)
    return np.where(held[:, None], np.array(HELD_COLOR, np.uint8),
                    np.array(LOST_COLOR, np.uint8)).astype(np.uint8)


def _quat_xyzw(r: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_quat()


def log_trial(obj: GraspObject, gripper: ParallelJawGripper, trajectory: Trajectory,
              result: PhysicsResults | None = None, *,
              recording: rr.RecordingStream | None = None,
              entity: str = TRIAL) -> None:
    """Log a recorded trial: object and gripper poses over simulated time.

    Parameters
    ----------
    obj : GraspObject
    gripper : ParallelJawGripper
    trajectory : Trajectory
        From :func:`meshgrasp.physics.simulate.replay_grasp`.
    result : PhysicsResults, optional
        Its one-row result; the gripper is drawn green (held) or red (lost) at the end.
    recording : rerun.RecordingStream, optional
        Default: the global recording.
    entity : str
        Root entity; children ``object`` (mesh, moved per frame) and ``hand`` (boxes).

    Examples
    --------
    A two-frame trajectory written by hand (:func:`meshgrasp.physics.simulate.replay_grasp` records
    real ones), read back from the file:

    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object
    >>> from meshgrasp.physics.simulate import Trajectory
    >>> from meshgrasp.viz.physics_replay import log_trial
    >>> from meshgrasp.viz import entity_paths, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> hand = np.eye(4)
    >>> hand[2, 3] = -0.1034  # the grasp centre at the box's centre
    >>> trial = Trajectory(times=[0.0, 0.5], object_poses=[np.eye(4)] * 2,
    ...                    hand_poses=[hand] * 2, opening=[0.08, 0.05])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "trial.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_trial(box, ParallelJawGripper(), trial, recording=rec)
    ...     found = entity_paths(path, "/world")
    >>> found  # doctest: +NORMALIZE_WHITESPACE
    ['/world/trial/hand', '/world/trial/hand/boxes', '/world/trial/object',
     '/world/trial/object/mesh']
    """
    rerun = rerun_sdk()
    rec = stream(recording)
    rec.log(f"{entity}/object/mesh", mesh3d(rerun, obj.mesh, OBJECT_COLOR), static=True)
    end_color = GRIPPER_COLOR
    if result is not None:
        end_color = HELD_COLOR if bool(result.held[0]) else LOST_COLOR
    frames = len(trajectory.times)
    for k, t in enumerate(trajectory.times):
        rec.set_time(SIM_TIMELINE, duration=float(t))
        o, h = trajectory.object_poses[k], trajectory.hand_poses[k]
        rec.log(f"{entity}/object", rerun.Transform3D(translation=o[:3, 3],
                                                      quaternion=_quat_xyzw(o[:3, :3])))
        rec.log(f"{entity}/hand", rerun.Transform3D(translation=h[:3, 3],
                                                    quaternion=_quat_xyzw(h[:3, :3])))
        width = float(np.clip(trajectory.opening[k], gripper.min_width, gripper.max_width))
        extents, transforms = gripper.boxes(width)
        color = end_color if k == frames - 1 else GRIPPER_COLOR
        # a link's box leans (its ry_deg): each box at its own rotation, not axis-aligned
        rec.log(f"{entity}/hand/boxes",
                rerun.Boxes3D(centers=transforms[:, :3, 3], sizes=extents,
                              quaternions=_quat_xyzw(transforms[:, :3, :3]),
                              colors=[color] * len(extents), fill_mode="solid"))


def log_physics_labels(grasps: Grasps, results: PhysicsResults, *,
                       recording: rr.RecordingStream | None = None,
                       entity: str = "world/physics") -> None:
    """Log the grasps' contact axes and grasp centres coloured by the physics label.

    Parameters
    ----------
    grasps : Grasps
    results : PhysicsResults
        One row per grasp (:func:`meshgrasp.physics.simulate.simulate_grasps`).
    recording : rerun.RecordingStream, optional
    entity : str

    Examples
    --------
    Two grasps with hand-written labels (:func:`meshgrasp.physics.simulate.simulate_grasps` gives
    real ones):

    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.physics.simulate import PhysicsResults
    >>> from meshgrasp.viz.physics_replay import log_physics_labels
    >>> from meshgrasp.viz import entity_paths, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> grasps = sample_antipodal_grasps(box, ParallelJawGripper(), 2, rng=0)
    >>> nan = np.full(2, np.nan)
    >>> labels = PhysicsResults(held=np.array([True, False]), drift=nan, rotation=nan,
    ...                         time_of_loss=nan, contacts=np.zeros((2, 2), dtype=np.int64),
    ...                         protocol="shake")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "labels.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_physics_labels(grasps, labels, recording=rec)
    ...     found = entity_paths(path, "/world")
    >>> found
    ['/world/physics/axes', '/world/physics/centres', '/world/physics/summary']
    """
    if len(grasps) != len(results):
        raise ValueError(f"results has {len(results)} rows for {len(grasps)} grasps")
    rerun = rerun_sdk()
    rec = stream(recording)
    colors = physics_colors(results.held)
    contacts = np.asarray(grasps.contacts, dtype=np.float64)
    rec.log(f"{entity}/axes", rerun.LineStrips3D(contacts, colors=colors), static=True)
    rec.log(f"{entity}/centres",
            rerun.Points3D(contacts.mean(axis=1), colors=colors, radii=0.002,
                           labels=[("held" if h else "lost") for h in results.held],
                           show_labels=False), static=True)
    rec.log(f"{entity}/summary", rerun.TextDocument(
        f"{int(results.held.sum())} of {len(results)} held ({results.source})"), static=True)
