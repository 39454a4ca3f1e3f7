# The public API of meshgrasp.viz, listed once: type checkers and IDEs read these imports,
# and meshgrasp/viz/__init__.py's lazy loader reads the same lines
# (meshgrasp._lazy.stub_exports). "from MODULE import NAME as NAME" only.
from typing import Any

from meshgrasp.viz.colors import AXIS_WIDTH as AXIS_WIDTH
from meshgrasp.viz.colors import CONE_COLOR as CONE_COLOR
from meshgrasp.viz.colors import CONTACT_COLOR as CONTACT_COLOR
from meshgrasp.viz.colors import CROWD_ALPHA as CROWD_ALPHA
from meshgrasp.viz.colors import CROWD_FEW as CROWD_FEW
from meshgrasp.viz.colors import CROWD_MIN_ALPHA as CROWD_MIN_ALPHA
from meshgrasp.viz.colors import EDGE_COLOR as EDGE_COLOR
from meshgrasp.viz.colors import FAILURE_COLOR as FAILURE_COLOR
from meshgrasp.viz.colors import NUM_BINS as NUM_BINS
from meshgrasp.viz.colors import OBJECT_COLOR as OBJECT_COLOR
from meshgrasp.viz.colors import SELECTED_ALPHA as SELECTED_ALPHA
from meshgrasp.viz.colors import SELECTED_PALM_ALPHA as SELECTED_PALM_ALPHA
from meshgrasp.viz.colors import VIRIDIS as VIRIDIS
from meshgrasp.viz.colors import bin_colors as bin_colors
from meshgrasp.viz.colors import colormap as colormap
from meshgrasp.viz.colors import crowd_alpha as crowd_alpha
from meshgrasp.viz.colors import epsilon_bins as epsilon_bins
from meshgrasp.viz.colors import epsilon_colors as epsilon_colors
from meshgrasp.viz.contact_sets import log_contact_sets as log_contact_sets
from meshgrasp.viz.datasets import log_dataset as log_dataset
from meshgrasp.viz.datasets import read_object as read_object
from meshgrasp.viz.geometry import cone_edge_segments as cone_edge_segments
from meshgrasp.viz.geometry import cone_meshes as cone_meshes
from meshgrasp.viz.geometry import contact_axes as contact_axes
from meshgrasp.viz.geometry import drawn_indices as drawn_indices
from meshgrasp.viz.geometry import fork_points as fork_points
from meshgrasp.viz.geometry import gripper_boxes as gripper_boxes
from meshgrasp.viz.geometry import set_links as set_links
from meshgrasp.viz.jaw_grasps import log_grasps as log_grasps
from meshgrasp.viz.recording import GRASP_TIMELINE as GRASP_TIMELINE
from meshgrasp.viz.recording import OpenRecording as OpenRecording
from meshgrasp.viz.recording import ViewerUnavailableError as ViewerUnavailableError
from meshgrasp.viz.recording import check_can_spawn as check_can_spawn
from meshgrasp.viz.recording import check_connect_url as check_connect_url
from meshgrasp.viz.recording import entity_paths as entity_paths
from meshgrasp.viz.recording import has_display as has_display
from meshgrasp.viz.recording import open_recording as open_recording
from meshgrasp.viz.scales import ColorScale as ColorScale
from meshgrasp.viz.scales import color_scale as color_scale
from meshgrasp.viz.scene import default_blueprint as default_blueprint
from meshgrasp.viz.scene import log_grasp_scene as log_grasp_scene
from meshgrasp.viz.scene import log_scores as log_scores
from meshgrasp.viz.scene import scene_frame as scene_frame
from meshgrasp.viz.scene import summary_markdown as summary_markdown
from meshgrasp.viz.scene_view import log_scene as log_scene
from meshgrasp.viz.scene_view import log_scene_file as log_scene_file
from meshgrasp.viz.sheet import contact_sheet as contact_sheet
from meshgrasp.viz.writers import log_contacts as log_contacts
from meshgrasp.viz.writers import log_fork_markers as log_fork_markers
from meshgrasp.viz.writers import log_legend as log_legend
from meshgrasp.viz.writers import log_object as log_object
from meshgrasp.viz.writers import log_world as log_world

def __getattr__(name: str) -> Any: ...  # a submodule, imported on first access
def __dir__() -> list[str]: ...
