"""Make docs/images/scene_views.png: one scene's views, depth beside segmentation.

    python docs/make_scene_image.py

The scene is the first of ``meshgrasp scene assets/ --count 1 --views 2 --seed 0``
(docs/scenes.md), made in a temporary folder and read back from its HDF5 file; each row
is one camera: the depth image (metres, dark = near; black: nothing seen) and the
instance segmentation (background, the table, each object), the projected contacts of
the kept grasps that view sees marked on the depth.
"""

from __future__ import annotations

import pathlib
import tempfile

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from meshgrasp.scene.camera import project, world_to_camera  # noqa: E402
from meshgrasp.scene.files import read_scene_h5  # noqa: E402
from meshgrasp.scene.generate import generate_scenes  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        generate_scenes(ROOT / "assets", pathlib.Path(folder) / "scenes", count=1,
                        objects_per_scene=(3, 5), views=2, grasps_per_object=50, seed=0,
                        progress=False, executor="serial")
        scene = read_scene_h5(pathlib.Path(folder) / "scenes" / "scenes" / "000000.h5")
    fig, axes = plt.subplots(len(scene.views), 2, figsize=(10, 3.8 * len(scene.views)))
    axes = np.atleast_2d(axes)
    for row, (view, seen) in enumerate(zip(scene.views, scene.visible, strict=True)):
        depth = np.where(view.depth > 0, view.depth, np.nan)
        axes[row, 0].imshow(depth, cmap="viridis")
        both = seen.all(axis=1)
        points = world_to_camera(scene.grasps.contacts[both].reshape(-1, 3), view.camera.pose)
        uv = project(points, view.camera.intrinsics)
        axes[row, 0].scatter(uv[:, 0], uv[:, 1], s=4, c="red")
        axes[row, 0].set_title(f"view {row}: depth; red: {int(both.sum())} grasps' contacts")
        axes[row, 1].imshow(view.segmentation, cmap="tab10", vmin=0, vmax=9,
                            interpolation="nearest")
        axes[row, 1].set_title(f"segmentation: table and {len(scene.scene)} objects")
        for ax in axes[row]:
            ax.set_axis_off()
    fig.tight_layout()
    out = ROOT / "docs" / "images" / "scene_views.png"
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
