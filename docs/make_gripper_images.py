"""Make docs/images/gripper_<preset>.png: each preset's hand on the mug, as the marker draws it.

    python docs/make_gripper_images.py        # writes docs/images/gripper_<preset>.rrd
    for p in panda robotiq-2f85 robotiq-2f140; do
        rerun --headless docs/images/gripper_$p.rrd \
            --screenshot-to /tmp/gripper_$p.png --window-size 960x720
    done
    python docs/make_gripper_images.py --join /tmp   # docs/images/grippers_presets.png

The best sampled grasp of each preset (seed 0, 100 grasps on ``assets/mug.obj``), its
hand's boxes (fingers, palm and links: ``viz.geometry.gripper_boxes``, what the rerun
step-through draws) closed to the grasp's width, its contacts and its fork
(``viz.geometry.fork_points``, what the crowd and the contact sheet draw). The best grasp
from the side is drawn (approach within 20 degrees of horizontal), seen from beside the
hand.
"""

from __future__ import annotations

import pathlib

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from meshgrasp import viz
from meshgrasp.gripper.description import PRESET_FILES
from meshgrasp.gripper.parallel_jaw import preset
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps
from meshgrasp.viz.geometry import (
    fork_points,
    fork_strips,
    gripper_boxes,
    posed,
    quaternions_xyzw,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    obj = load_object(ROOT / "assets" / "mug.obj")
    for name in PRESET_FILES:
        gripper = preset(name)
        grasps = sample_antipodal_grasps(obj, gripper, 100, rng=0).sorted_best_first()
        # the best grasp from the side (approach within 20 degrees of horizontal), on the
        # mug's body: the hand's shape shows best there
        side = np.flatnonzero(np.abs(grasps.poses[:, 2, 2]) < np.sin(np.radians(20)))
        best = grasps[side[:1]] if len(side) else grasps[:1]
        out = ROOT / "docs" / "images" / f"gripper_{name}.rrd"
        with viz.open_recording(save=out) as rec:
            viz.log_world(recording=rec)
            viz.log_object(obj, recording=rec)
            extents, transforms = gripper_boxes(gripper, best.widths)
            t = best.poses[0] @ transforms[0]  # object-from-box
            for path, sel, color in (("world/hand/pads", slice(0, 2), (40, 170, 90, 255)),
                                     ("world/hand/body", slice(2, None), (90, 110, 200, 255))):
                rec.log(path, rr.Boxes3D(half_sizes=0.5 * extents[sel],
                                         centers=t[sel, :3, 3],
                                         quaternions=quaternions_xyzw(t[sel, :3, :3]),
                                         colors=color, fill_mode="TransparentFillMajorWireframe",
                                         radii=rr.Radius.ui_points(1.0)), static=True)
            stems, forks = fork_points(gripper, best.widths)
            strips = fork_strips(posed(best.poses, stems), posed(best.poses, forks))
            rec.log("world/fork", rr.LineStrips3D(strips, colors=(220, 150, 40, 255),
                                                  radii=rr.Radius.ui_points(2.0)),
                    static=True)
            rec.log("world/contacts", rr.Points3D(best.contacts.reshape(-1, 3), radii=0.002,
                                                  colors=(220, 50, 50, 255)), static=True)
            # look at the hand's middle from beside it: along its y axis, a little above
            pose = best.poses[0]
            middle = pose[:3, :3] @ np.array([0.0, 0.0, gripper.tcp_offset * 0.55]) + pose[:3, 3]
            side_dir = pose[:3, 1] + np.array([0.0, 0.0, 0.6])
            position = middle + 0.42 * side_dir / np.linalg.norm(side_dir)
            # the hand a little left of the picture's centre (the viewer's notices sit on
            # the right when it renders headless; the PNG is cropped to the left part)
            right = np.cross(middle - position, (0.0, 0.0, 1.0))
            shift = 0.07 * right / np.linalg.norm(right)
            eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position + shift,
                                    look_target=middle + shift, eye_up=(0.0, 0.0, 1.0))
            rec.send_blueprint(rrb.Blueprint(
                rrb.Spatial3DView(origin="world", name=f"{name} on the mug",
                                  eye_controls=eye,
                                  overrides={"world/object/parts":
                                             rrb.EntityBehavior(visible=False)}),
                rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                rrb.TimePanel(state="collapsed")), make_active=True, make_default=True)
        print(out)


def join(folder: pathlib.Path) -> None:
    """The three screenshots side by side, cropped to the scene (below the view's title,
    left of the viewer's notices), at half size: docs/images/grippers_presets.png."""
    from PIL import Image

    crops = [Image.open(folder / f"gripper_{name}.png").crop((0, 75, 1180, 1370))
             for name in PRESET_FILES]
    out = Image.new("RGB", (sum(c.size[0] for c in crops), crops[0].size[1]))
    x = 0
    for crop in crops:
        out.paste(crop, (x, 0))
        x += crop.size[0]
    out = out.resize((out.size[0] // 2, out.size[1] // 2))
    path = ROOT / "docs" / "images" / "grippers_presets.png"
    out.save(path, optimize=True)
    print(path)


if __name__ == "__main__":
    import sys

    if sys.argv[1:2] == ["--join"]:
        join(pathlib.Path(sys.argv[2]))
    else:
        main()
