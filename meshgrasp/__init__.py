"""meshgrasp: analytic grasp sampling and evaluation on triangle meshes.

The public names below are imported lazily, on first use, so ``import meshgrasp`` stays
cheap and has no side effects (no trimesh, fcl, rerun or coacd import until needed).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "wrench_matrix": "meshgrasp.wrench",
    "is_force_closure": "meshgrasp.closure",
    "is_force_closure_exact": "meshgrasp.closure_exact",
    "epsilon_quality": "meshgrasp.quality",
    "volume_quality": "meshgrasp.quality",
    "load_object": "meshgrasp.objects",
    "GraspObject": "meshgrasp.objects",
    "sample_contacts": "meshgrasp.sampling",
    "sample_antipodal_grasps": "meshgrasp.sampling",
    "sample_contact_sets": "meshgrasp.sampling",
    "ParallelJawGripper": "meshgrasp.grippers",
    "Grasps": "meshgrasp.grasps",
    "ContactSets": "meshgrasp.grasps",
    "evaluate_poses": "meshgrasp.poseeval",
    "close_jaws": "meshgrasp.jaws",
    "read_poses": "meshgrasp.posefiles",
}

__all__ = [
    "ContactSets",
    "GraspObject",
    "Grasps",
    "ParallelJawGripper",
    "__version__",
    "close_jaws",
    "epsilon_quality",
    "evaluate_poses",
    "is_force_closure",
    "is_force_closure_exact",
    "load_object",
    "read_poses",
    "sample_antipodal_grasps",
    "sample_contact_sets",
    "sample_contacts",
    "volume_quality",
    "wrench_matrix",
]

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.closure import is_force_closure
    from meshgrasp.closure_exact import is_force_closure_exact
    from meshgrasp.grasps import ContactSets, Grasps
    from meshgrasp.grippers import ParallelJawGripper
    from meshgrasp.jaws import close_jaws
    from meshgrasp.objects import GraspObject, load_object
    from meshgrasp.poseeval import evaluate_poses
    from meshgrasp.posefiles import read_poses
    from meshgrasp.quality import epsilon_quality, volume_quality
    from meshgrasp.sampling import sample_antipodal_grasps, sample_contact_sets, sample_contacts
    from meshgrasp.wrench import wrench_matrix


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'meshgrasp' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
