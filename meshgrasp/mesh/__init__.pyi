# The public face of meshgrasp.mesh, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.mesh.collision import BodyPiece as BodyPiece
from meshgrasp.mesh.collision import GripperBody as GripperBody
from meshgrasp.mesh.collision import ObjectCollision as ObjectCollision
from meshgrasp.mesh.collision import body_from_boxes as body_from_boxes
from meshgrasp.mesh.collision import body_from_mesh as body_from_mesh
from meshgrasp.mesh.convex_parts import DEFAULTS as DEFAULTS
from meshgrasp.mesh.convex_parts import DecompositionError as DecompositionError
from meshgrasp.mesh.convex_parts import cache_key as cache_key
from meshgrasp.mesh.convex_parts import coacd_version as coacd_version
from meshgrasp.mesh.convex_parts import decompose as decompose
from meshgrasp.mesh.convex_parts import default_cache_dir as default_cache_dir
from meshgrasp.mesh.description import ObjectDescription as ObjectDescription
from meshgrasp.mesh.description import read_description as read_description
from meshgrasp.mesh.objects import GraspObject as GraspObject
from meshgrasp.mesh.objects import load_object as load_object
from meshgrasp.mesh.repair import check_face_sizes as check_face_sizes
from meshgrasp.mesh.repair import repair_mesh as repair_mesh
from meshgrasp.mesh.repair import repair_with_findings as repair_with_findings
from meshgrasp.mesh.sizes import DEFAULT_GRIPPER_WIDTH as DEFAULT_GRIPPER_WIDTH
from meshgrasp.mesh.sizes import narrowest_width as narrowest_width
from meshgrasp.mesh.sizes import size_hint as size_hint
from meshgrasp.mesh.surface import cast_exit_rays as cast_exit_rays
from meshgrasp.mesh.surface import cone_directions as cone_directions
from meshgrasp.mesh.surface import first_faces as first_faces
from meshgrasp.mesh.surface import first_hits as first_hits
from meshgrasp.mesh.surface import perpendicular as perpendicular
from meshgrasp.mesh.surface import ray_engine_name as ray_engine_name
from meshgrasp.mesh.surface import sample_surface as sample_surface

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
