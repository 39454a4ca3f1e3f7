"""Visual inspection in rerun: objects, contacts, friction cones and scored grasps.

Modules: :mod:`~meshgrasp.viz.colors` (colormap, bins, styles), :mod:`~meshgrasp.viz.scales`
(a metric's colour scale over all grasps, and its legend), :mod:`~meshgrasp.viz.recording`
(where a recording goes, whether a viewer can be reached), :mod:`~meshgrasp.viz.geometry`
(rerun-free geometry of what is drawn), the writers (:mod:`~meshgrasp.viz.writers`,
:mod:`~meshgrasp.viz.jaw_grasps`, :mod:`~meshgrasp.viz.contact_sets`),
:mod:`~meshgrasp.viz.scene` (one object: legend, scores, summary, blueprint),
:mod:`~meshgrasp.viz.datasets` (a whole dataset on an ``object`` timeline) and
:mod:`~meshgrasp.viz.sheet` (a contact sheet PNG, matplotlib).

Every ``log_*`` function takes ``recording=`` (a ``rerun.RecordingStream``; rerun's global
one when omitted) and none starts a viewer: :func:`open_recording` is the one place that
chooses where the data goes (a file, a spawned viewer, a running viewer); use it in a
``with`` block, which flushes and disconnects at the end.

Entity layout (object frame = rerun's ``world``; right-handed, metres, ``+z`` up, declared
once on ``world`` by :func:`log_world`)::

    world                        ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/object                 TransformAxes3D: the object frame's axes
    world/object/mesh            the surface (static; see-through for contact sets)
    world/object/parts/part_NNN  convex parts (static; hidden by the default blueprint)
    world/object/center_of_mass  one point
    world/contacts/...           log_contacts: points, normals, cones, cone_edges
    world/grasps/forks           the crowd: 2 strips per drawn grasp (stem; fingers and
                                 crossbar as one U), coloured by the metric
    world/grasps/contacts        both contacts of each drawn grasp, in its colour
    world/contact_sets/points    (contact sets) the drawn sets' contacts
    world/contact_sets/links     (contact sets) lines linking each set's contacts
    world/selected               Transform3D over the ``grasp`` timeline: grasp i
    world/selected/fork          its fork, bold
    world/selected/fingers       box gripper: its fingers (see-through, solid edges)
    world/selected/palm          box gripper: its palm outline (faint)
    world/selected/gripper       mesh gripper: its mesh (colour over ``grasp``)
    world/selected_contacts/...  grasp i's contact axis (or set links), contacts, normals,
                                 friction cones
    legend/bar, legend/labels    the colour bar (an image) and its range labels
    legend/text                  the legend as one line of text
    scores/epsilon               Scalars over the ``grasp`` timeline (scores/<metric> too)
    summary                      TextDocument (markdown)

The ``grasp`` timeline is a sequence: index ``i`` is the i-th best grasp (epsilon largest
first, a stable sort; failures, epsilon 0, come last). It covers every grasp; the crowd
drawn together may be fewer (``max_grasps`` of :func:`log_grasp_scene`: spread over the
whole ranking, failures included, unless ``best``).

Colours
-------
Grasps are coloured by one metric over ALL grasps of the object
(:func:`~meshgrasp.viz.scales.color_scale`): a continuous metric on viridis (dark purple
= low, yellow = high) binned into :data:`NUM_BINS` equal bins, each grasp getting its bin
centre's colour; a yes/no metric green and red. For epsilon red marks the grasps that are
not force closure. The legend panel (its name and labels) gives the metric, its range and
what red means.

Legibility
----------
ACRONYM and GraspGen draw each grasp as a line fork; so does the crowd here, in the
gripper's own dimensions with its fingers on the contacts: hundreds stay readable. Only
the selected grasp gets its finger boxes; its palm (20 cm wide on the Franka hand, bigger
than many objects) is a faint outline. The default camera frames the object and the drawn
forks.
"""

from meshgrasp._lazy import attach
from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    CONE_COLOR,
    CONTACT_COLOR,
    CROWD_ALPHA,
    CROWD_FEW,
    CROWD_MIN_ALPHA,
    EDGE_COLOR,
    FAILURE_COLOR,
    NUM_BINS,
    OBJECT_COLOR,
    SELECTED_ALPHA,
    SELECTED_PALM_ALPHA,
    VIRIDIS,
    bin_colors,
    colormap,
    crowd_alpha,
    epsilon_bins,
    epsilon_colors,
)
from meshgrasp.viz.contact_sets import log_contact_sets
from meshgrasp.viz.geometry import (
    cone_edge_segments,
    cone_meshes,
    contact_axes,
    drawn_indices,
    fork_points,
    gripper_boxes,
    set_links,
)
from meshgrasp.viz.jaw_grasps import log_grasps
from meshgrasp.viz.recording import (
    GRASP_TIMELINE,
    OpenRecording,
    ViewerUnavailableError,
    check_can_spawn,
    check_connect_url,
    has_display,
    open_recording,
)
from meshgrasp.viz.scales import ColorScale, color_scale
from meshgrasp.viz.scene import (
    default_blueprint,
    log_grasp_scene,
    log_scores,
    scene_frame,
    summary_markdown,
)
from meshgrasp.viz.writers import (
    log_contacts,
    log_fork_markers,
    log_legend,
    log_object,
    log_world,
)

__all__ = [
    "AXIS_WIDTH", "CONE_COLOR", "CONTACT_COLOR", "CROWD_ALPHA", "CROWD_FEW",
    "CROWD_MIN_ALPHA", "ColorScale", "EDGE_COLOR", "FAILURE_COLOR", "GRASP_TIMELINE",
    "NUM_BINS", "OBJECT_COLOR", "OpenRecording", "SELECTED_ALPHA", "SELECTED_PALM_ALPHA",
    "VIRIDIS", "ViewerUnavailableError", "bin_colors", "check_can_spawn",
    "check_connect_url", "color_scale", "colormap", "cone_edge_segments", "cone_meshes",
    "contact_axes", "crowd_alpha", "default_blueprint", "drawn_indices", "epsilon_bins",
    "epsilon_colors", "fork_points", "gripper_boxes", "has_display", "log_contact_sets",
    "log_contacts", "log_fork_markers", "log_grasp_scene", "log_grasps", "log_legend",
    "log_object", "log_scores", "log_world", "open_recording", "scene_frame", "set_links",
    "summary_markdown",
]

# the modules imported above are attributes already; the others (datasets, sheet: rerun
# datasets and matplotlib) are imported on first access, so viz.sheet.contact_sheet works
# after `from meshgrasp import viz`
__getattr__ = attach(globals(), {})[0]
