# The public face of meshgrasp.evaluate, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.evaluate.contacts import contact_report as contact_report
from meshgrasp.evaluate.poses import GRASPNET_FRICTIONS as GRASPNET_FRICTIONS
from meshgrasp.evaluate.poses import GRASPNET_TOP_K as GRASPNET_TOP_K
from meshgrasp.evaluate.poses import PoseEvaluation as PoseEvaluation
from meshgrasp.evaluate.poses import average_precision as average_precision
from meshgrasp.evaluate.poses import evaluate_poses as evaluate_poses
from meshgrasp.evaluate.poses import patch_wrenches as patch_wrenches
from meshgrasp.evaluate.robust import COLLISIONS as COLLISIONS
from meshgrasp.evaluate.robust import DEXNET_NOISE as DEXNET_NOISE
from meshgrasp.evaluate.robust import PoseNoise as PoseNoise
from meshgrasp.evaluate.robust import RobustQuality as RobustQuality
from meshgrasp.evaluate.robust import perturbed_poses as perturbed_poses
from meshgrasp.evaluate.robust import robust_quality as robust_quality
from meshgrasp.evaluate.scoring import PATCH_RADIUS_FRACTION as PATCH_RADIUS_FRACTION
from meshgrasp.evaluate.scoring import default_torsion as default_torsion

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
