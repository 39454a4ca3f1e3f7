# The public API of meshgrasp, listed once: type checkers and IDEs read these imports, and
# meshgrasp/__init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
# "from MODULE import NAME as NAME" only: an explicit re-export per public name.
from typing import Any

from meshgrasp.dataset import GenerateOptions as GenerateOptions
from meshgrasp.dataset import generate as generate
from meshgrasp.evaluate.poses import evaluate_poses as evaluate_poses
from meshgrasp.formats.posefiles import read_poses as read_poses
from meshgrasp.grasps import ContactSets as ContactSets
from meshgrasp.grasps import Grasps as Grasps
from meshgrasp.gripper.jaws import close_jaws as close_jaws
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper as ParallelJawGripper
from meshgrasp.mesh.objects import GraspObject as GraspObject
from meshgrasp.mesh.objects import load_object as load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps as sample_antipodal_grasps
from meshgrasp.sampling.antipodal import sample_contacts as sample_contacts
from meshgrasp.sampling.contact_sets import sample_contact_sets as sample_contact_sets
from meshgrasp.statics.closure import is_force_closure as is_force_closure
from meshgrasp.statics.closure_exact import is_force_closure_exact as is_force_closure_exact
from meshgrasp.statics.quality import epsilon_quality as epsilon_quality
from meshgrasp.statics.quality import volume_quality as volume_quality
from meshgrasp.statics.wrench import wrench_matrix as wrench_matrix

__version__: str

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
