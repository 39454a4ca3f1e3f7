"""meshgrasp: analytic grasp sampling and evaluation on triangle meshes.

The public API is declared once, in ``_EXPORTS`` below: ``__all__`` and the lazy loader
derive from it, and ``tests/test_package.py`` checks that the ``TYPE_CHECKING`` imports
(what type checkers and IDEs read) list the same names from the same modules. Names are
imported on first use, so ``import meshgrasp`` stays cheap and has no side effects (no
trimesh, fcl, rerun or coacd import until needed). Submodules are reached the same way:
``meshgrasp.dataset.load`` and ``meshgrasp.graspfile.read_qualities`` work after a plain
``import meshgrasp``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from meshgrasp._lazy import attach

__version__ = "0.1.0"

#: public name -> module that defines it: the one list of meshgrasp's public API
_EXPORTS: dict[str, str] = {
    "wrench_matrix": "meshgrasp.statics.wrench",
    "is_force_closure": "meshgrasp.statics.closure",
    "is_force_closure_exact": "meshgrasp.statics.closure_exact",
    "epsilon_quality": "meshgrasp.statics.quality",
    "volume_quality": "meshgrasp.statics.quality",
    "load_object": "meshgrasp.objects",
    "GraspObject": "meshgrasp.objects",
    "sample_contacts": "meshgrasp.sampling",
    "sample_antipodal_grasps": "meshgrasp.sampling",
    "sample_contact_sets": "meshgrasp.contact_sets",
    "ParallelJawGripper": "meshgrasp.grippers",
    "Grasps": "meshgrasp.grasps",
    "ContactSets": "meshgrasp.grasps",
    "evaluate_poses": "meshgrasp.poseeval",
    "close_jaws": "meshgrasp.jaws",
    "read_poses": "meshgrasp.posefiles",
    "generate": "meshgrasp.dataset",
    "GenerateOptions": "meshgrasp.dataset",
}

__all__ = sorted(["__version__", *_EXPORTS])

if TYPE_CHECKING:  # pragma: no cover; kept equal to _EXPORTS by tests/test_package.py
    # "name as name": an explicit re-export, for type checkers and linters
    from meshgrasp.contact_sets import sample_contact_sets as sample_contact_sets
    from meshgrasp.dataset import GenerateOptions as GenerateOptions
    from meshgrasp.dataset import generate as generate
    from meshgrasp.grasps import ContactSets as ContactSets
    from meshgrasp.grasps import Grasps as Grasps
    from meshgrasp.grippers import ParallelJawGripper as ParallelJawGripper
    from meshgrasp.jaws import close_jaws as close_jaws
    from meshgrasp.objects import GraspObject as GraspObject
    from meshgrasp.objects import load_object as load_object
    from meshgrasp.poseeval import evaluate_poses as evaluate_poses
    from meshgrasp.posefiles import read_poses as read_poses
    from meshgrasp.sampling import sample_antipodal_grasps as sample_antipodal_grasps
    from meshgrasp.sampling import sample_contacts as sample_contacts
    from meshgrasp.statics.closure import is_force_closure as is_force_closure
    from meshgrasp.statics.closure_exact import is_force_closure_exact as is_force_closure_exact
    from meshgrasp.statics.quality import epsilon_quality as epsilon_quality
    from meshgrasp.statics.quality import volume_quality as volume_quality
    from meshgrasp.statics.wrench import wrench_matrix as wrench_matrix


__getattr__, __dir__ = attach(globals(), _EXPORTS)
