# The public face of meshgrasp.physics, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.physics.batch import BATCH as BATCH
from meshgrasp.physics.batch import CHUNK as CHUNK
from meshgrasp.physics.batch import available as available
from meshgrasp.physics.batch import run_batched as run_batched
from meshgrasp.physics.protocols import MAX_TRIALS as MAX_TRIALS
from meshgrasp.physics.protocols import PROTOCOLS as PROTOCOLS
from meshgrasp.physics.protocols import Protocol as Protocol
from meshgrasp.physics.protocols import Segment as Segment
from meshgrasp.physics.protocols import acronym as acronym
from meshgrasp.physics.protocols import make_protocol as make_protocol
from meshgrasp.physics.protocols import shake as shake
from meshgrasp.physics.protocols import six_directions as six_directions
from meshgrasp.physics.protocols import tug as tug
from meshgrasp.physics.scene import CLOSING_SPEED as CLOSING_SPEED
from meshgrasp.physics.scene import Scene as Scene
from meshgrasp.physics.scene import SimOptions as SimOptions
from meshgrasp.physics.scene import build_scene as build_scene
from meshgrasp.physics.scene import import_mujoco as import_mujoco
from meshgrasp.physics.scene import mass_properties as mass_properties
from meshgrasp.physics.scene import quat_wxyz as quat_wxyz
from meshgrasp.physics.scene import scene_xml as scene_xml
from meshgrasp.physics.simulate import FORCE_LIMIT as FORCE_LIMIT
from meshgrasp.physics.simulate import MASS as MASS
from meshgrasp.physics.simulate import POSE_NOISE as POSE_NOISE
from meshgrasp.physics.simulate import PhysicsResults as PhysicsResults
from meshgrasp.physics.simulate import Trajectory as Trajectory
from meshgrasp.physics.simulate import hull_fill as hull_fill
from meshgrasp.physics.simulate import object_mass as object_mass
from meshgrasp.physics.simulate import replay_grasp as replay_grasp
from meshgrasp.physics.simulate import simulate_grasps as simulate_grasps
from meshgrasp.physics.simulate import simulation_object as simulation_object

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
