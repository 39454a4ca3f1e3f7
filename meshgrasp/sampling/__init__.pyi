# The public face of meshgrasp.sampling, listed once: type checkers read these imports and
# __init__.py's lazy loader reads the same lines (meshgrasp._lazy.stub_exports).
from typing import Any

from meshgrasp.sampling.antipodal import PATCH_RADIUS_FRACTION as PATCH_RADIUS_FRACTION
from meshgrasp.sampling.antipodal import SamplingStats as SamplingStats
from meshgrasp.sampling.antipodal import check_antipodal_sizes as check_antipodal_sizes
from meshgrasp.sampling.antipodal import default_torsion as default_torsion
from meshgrasp.sampling.antipodal import sample_antipodal_grasps as sample_antipodal_grasps
from meshgrasp.sampling.antipodal import sample_contacts as sample_contacts
from meshgrasp.sampling.contact_sets import check_contact_count as check_contact_count
from meshgrasp.sampling.contact_sets import check_contact_set_sizes as check_contact_set_sizes
from meshgrasp.sampling.contact_sets import sample_contact_sets as sample_contact_sets
from meshgrasp.sampling.negatives import check_fraction as check_fraction
from meshgrasp.sampling.negatives import normal_approach_poses as normal_approach_poses
from meshgrasp.sampling.negatives import sample_negative_grasps as sample_negative_grasps

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
