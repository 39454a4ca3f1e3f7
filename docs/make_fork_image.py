"""Make docs/images/fork_markers.png: stored grasp poses drawn as ACRONYM-style forks.

    python docs/make_fork_image.py            # writes docs/images/fork_markers.rrd
    rerun --headless docs/images/fork_markers.rrd \
        --screenshot-to docs/images/fork_markers.png --window-size 1280x800

The poses are read back from a grasp file the way ACRONYM's ``load_grasps`` reads them
(``grasps/transforms``, ``grasps/qualities/flex/object_in_gripper``), not from memory.
"""

from __future__ import annotations

import pathlib
import tempfile

import h5py
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from meshgrasp import viz
from meshgrasp.formats.graspfile import write_grasp_file
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    obj = load_object(ROOT / "assets" / "mug.obj")
    gripper = ParallelJawGripper()
    grasps = sample_antipodal_grasps(obj, gripper, 200, rng=0).sorted_best_first()
    with tempfile.TemporaryDirectory() as tmp:
        path = write_grasp_file(pathlib.Path(tmp) / "mug.h5", grasps, obj=obj,
                                gripper=gripper)
        with h5py.File(path, "r") as f:
            transforms = np.array(f["grasps/transforms"])
            success = np.array(f["grasps/qualities/flex/object_in_gripper"])
            contacts = np.array(f["grasps/contacts"])
    # one pose per contact pair, 24 pairs spread over the best-first list
    _, first = np.unique(contacts.reshape(len(contacts), -1), axis=0, return_index=True)
    first = np.sort(first)
    keep = first[np.linspace(0, len(first) - 1, min(24, len(first))).astype(int)]
    colors = np.where(success[keep, None] == 1, [40, 170, 90, 255], [220, 50, 50, 255])
    out = ROOT / "docs" / "images" / "fork_markers.rrd"
    with viz.open_recording(save=out) as rec:
        viz.log_world(recording=rec)
        viz.log_object(obj, recording=rec)
        viz.log_fork_markers(transforms[keep], gripper, colors=colors, width=1.5, recording=rec)
        rec.log("world/contacts", rr.Points3D(contacts[keep].reshape(-1, 3), radii=0.0015,
                                              colors=np.repeat(colors, 2, axis=0)), static=True)
        c = obj.mesh.bounds.mean(axis=0)
        eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=c + [0.14, -0.2, 0.12],
                                look_target=c, eye_up=(0.0, 0.0, 1.0))
        rec.send_blueprint(rrb.Blueprint(
            rrb.Spatial3DView(origin="world", name="stored poses, ACRONYM fork markers",
                              eye_controls=eye,
                              overrides={"world/object/parts": rrb.EntityBehavior(visible=False)}),
            rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
            rrb.TimePanel(state="collapsed")), make_active=True, make_default=True)
    print(out)


if __name__ == "__main__":
    main()
