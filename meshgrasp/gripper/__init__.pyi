# The public face of meshgrasp.gripper, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.gripper.description import Link as Link
from meshgrasp.gripper.description import MujocoModel as MujocoModel
from meshgrasp.gripper.jaws import PAD_COMPLIANCE as PAD_COMPLIANCE
from meshgrasp.gripper.jaws import PAD_SPACING as PAD_SPACING
from meshgrasp.gripper.jaws import PATCH_TOLERANCE as PATCH_TOLERANCE
from meshgrasp.gripper.jaws import JawClosure as JawClosure
from meshgrasp.gripper.jaws import PadGrid as PadGrid
from meshgrasp.gripper.jaws import as_poses as as_poses
from meshgrasp.gripper.jaws import close_jaws as close_jaws
from meshgrasp.gripper.jaws import pad_grid as pad_grid
from meshgrasp.gripper.jaws import tcp_offset as tcp_offset
from meshgrasp.gripper.parallel_jaw import PRESETS as PRESETS
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper as ParallelJawGripper
from meshgrasp.gripper.parallel_jaw import base_poses as base_poses
from meshgrasp.gripper.parallel_jaw import fork_marker as fork_marker
from meshgrasp.gripper.parallel_jaw import gripper_from_spec as gripper_from_spec
from meshgrasp.gripper.parallel_jaw import load_description as load_description
from meshgrasp.gripper.parallel_jaw import preset as preset
from meshgrasp.gripper.parallel_jaw import tcp_poses as tcp_poses

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
