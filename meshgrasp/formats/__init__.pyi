# The public face of meshgrasp.formats, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.formats.graspfile import SUCCESS_ANALYTIC as SUCCESS_ANALYTIC
from meshgrasp.formats.graspfile import GraspFile as GraspFile
from meshgrasp.formats.graspfile import read_grasp_file as read_grasp_file
from meshgrasp.formats.graspfile import read_params as read_params
from meshgrasp.formats.graspfile import read_qualities as read_qualities
from meshgrasp.formats.graspfile import write_grasp_file as write_grasp_file
from meshgrasp.formats.graspnpz import read_grasp_npz as read_grasp_npz
from meshgrasp.formats.graspnpz import write_grasp_npz as write_grasp_npz
from meshgrasp.formats.posefiles import GRASPNET_AXES as GRASPNET_AXES
from meshgrasp.formats.posefiles import PoseFile as PoseFile
from meshgrasp.formats.posefiles import poses_from_graspnet as poses_from_graspnet
from meshgrasp.formats.posefiles import read_acronym as read_acronym
from meshgrasp.formats.posefiles import read_poses as read_poses

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
