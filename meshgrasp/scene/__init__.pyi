# The public face of meshgrasp.scene, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.scene.camera import DISTANCE_RANGE as DISTANCE_RANGE
from meshgrasp.scene.camera import ELEVATION_RANGE as ELEVATION_RANGE
from meshgrasp.scene.camera import REALSENSE_D435 as REALSENSE_D435
from meshgrasp.scene.camera import Camera as Camera
from meshgrasp.scene.camera import Intrinsics as Intrinsics
from meshgrasp.scene.camera import PixelRays as PixelRays
from meshgrasp.scene.camera import depth_to_points as depth_to_points
from meshgrasp.scene.camera import hemisphere_cameras as hemisphere_cameras
from meshgrasp.scene.camera import look_at as look_at
from meshgrasp.scene.camera import opengl_pose as opengl_pose
from meshgrasp.scene.camera import pixel_rays as pixel_rays
from meshgrasp.scene.camera import project as project
from meshgrasp.scene.camera import world_to_camera as world_to_camera
from meshgrasp.scene.files import CGN_KEYS as CGN_KEYS
from meshgrasp.scene.files import SceneFile as SceneFile
from meshgrasp.scene.files import read_scene_h5 as read_scene_h5
from meshgrasp.scene.files import write_scene_contacts as write_scene_contacts
from meshgrasp.scene.files import write_scene_h5 as write_scene_h5
from meshgrasp.scene.files import write_view_npz as write_view_npz
from meshgrasp.scene.generate import SceneOptions as SceneOptions
from meshgrasp.scene.generate import SceneSummary as SceneSummary
from meshgrasp.scene.generate import generate_scenes as generate_scenes
from meshgrasp.scene.generate import scene_name as scene_name
from meshgrasp.scene.grasps import REASONS as REASONS
from meshgrasp.scene.grasps import ObjectGrasps as ObjectGrasps
from meshgrasp.scene.grasps import SceneGrasps as SceneGrasps
from meshgrasp.scene.grasps import filter_scene_grasps as filter_scene_grasps
from meshgrasp.scene.layout import PLANE_SLAB as PLANE_SLAB
from meshgrasp.scene.layout import TABLE_EXTENTS as TABLE_EXTENTS
from meshgrasp.scene.layout import Scene as Scene
from meshgrasp.scene.layout import SceneObject as SceneObject
from meshgrasp.scene.layout import Support as Support
from meshgrasp.scene.layout import arrange_scene as arrange_scene
from meshgrasp.scene.layout import draw_objects as draw_objects
from meshgrasp.scene.layout import place_objects as place_objects
from meshgrasp.scene.noise import DepthNoise as DepthNoise
from meshgrasp.scene.noise import apply_depth_noise as apply_depth_noise
from meshgrasp.scene.noise import depth_edges as depth_edges
from meshgrasp.scene.placement import MIN_PROBABILITY as MIN_PROBABILITY
from meshgrasp.scene.placement import MIN_TIPPING_ANGLE as MIN_TIPPING_ANGLE
from meshgrasp.scene.placement import Placements as Placements
from meshgrasp.scene.placement import stable_placements as stable_placements
from meshgrasp.scene.placement import support_margin as support_margin
from meshgrasp.scene.render import BACKGROUND_ID as BACKGROUND_ID
from meshgrasp.scene.render import FIRST_OBJECT_ID as FIRST_OBJECT_ID
from meshgrasp.scene.render import SUPPORT_ID as SUPPORT_ID
from meshgrasp.scene.render import VISIBLE_DEPTH_TOL as VISIBLE_DEPTH_TOL
from meshgrasp.scene.render import RenderScene as RenderScene
from meshgrasp.scene.render import View as View
from meshgrasp.scene.render import render_view as render_view
from meshgrasp.scene.render import render_views as render_views
from meshgrasp.scene.render import visible_contacts as visible_contacts
from meshgrasp.scene.settling import MAX_SETTLE_SHIFT as MAX_SETTLE_SHIFT
from meshgrasp.scene.settling import MAX_SETTLE_TURN as MAX_SETTLE_TURN
from meshgrasp.scene.settling import SETTLE_TIMESTEP as SETTLE_TIMESTEP
from meshgrasp.scene.settling import settle as settle

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
