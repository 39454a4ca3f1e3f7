"""Visual inspection in rerun: objects, contacts, friction cones and scored grasps.

The package holds five modules: :mod:`~meshgrasp.viz.colors` (colormap, bins, styles),
:mod:`~meshgrasp.viz.recording` (where a recording goes, and whether a viewer can be
reached), :mod:`~meshgrasp.viz.geometry` (rerun-free geometry of what is drawn),
:mod:`~meshgrasp.viz.writers` (the ``log_*`` writers) and :mod:`~meshgrasp.viz.scene`
(scores, summary, blueprint, and one object's whole scene).

Every ``log_*`` function takes ``recording=`` (a ``rerun.RecordingStream``; rerun's global
one when omitted) and none starts a viewer: :func:`open_recording` is the one place that chooses
where the data goes (a file, a spawned viewer, a running viewer).

Entity layout (object frame = rerun's ``world``; right-handed, metres, ``+z`` up, declared
once on ``world`` by :func:`log_world`)::

    world                        ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/object                 TransformAxes3D: the object frame's axes
    world/object/mesh            the surface (static)
    world/object/parts/part_NNN  convex parts (static; hidden by the default blueprint)
    world/object/center_of_mass  one point
    world/contacts/...           log_contacts: points, normals, cones, cone_edges
    world/grasps/fingers         box gripper: finger-box outlines of each drawn grasp,
                                 closed to its width (one Boxes3D batch)
    world/grasps/palms           box gripper: palm-box outlines (faint; hidden by default)
    world/grasps/eps_NN          mesh gripper: its mesh at each drawn grasp of epsilon bin NN
    world/grasps/failures        mesh gripper: its mesh at each drawn non-closure grasp
    world/grasps/axes            each drawn grasp's contact axis, in its grasp colour
    world/grasps/contacts        both contacts of each drawn grasp, in its grasp colour
    world/contact_sets/points    (contact sets instead of jaw grasps) their contacts
    world/selected               Transform3D over the ``grasp`` timeline: grasp i
    world/selected/fingers       box gripper: grasp i's fingers (see-through, solid edges)
    world/selected/palm          box gripper: its palm outline (faint)
    world/selected/gripper       mesh gripper: its mesh (colour over ``grasp``)
    world/selected_contacts/...  grasp i's contact axis, contacts, normals, friction cones
    scores/epsilon               Scalars over the ``grasp`` timeline
    summary                      TextDocument (markdown)

The ``grasp`` timeline is a sequence: index ``i`` is the i-th best grasp (epsilon largest
first, a stable sort; failures, epsilon 0, come last). It covers every grasp; the "drawn"
crowd may be limited to the best few (``max_grasps`` of :func:`log_grasp_scene`).

Colormap
--------
Grasps are coloured by epsilon on viridis (dark purple = low, yellow = high), sampled at
the 17 control points listed in :data:`VIRIDIS` and interpolated linearly. Epsilon is
normalised by ``epsilon_max`` (the largest epsilon shown unless given) and binned into
:data:`NUM_BINS` equal bins; every grasp of a bin gets the colour of the bin centre (one
gripper mesh per bin is what lets rerun draw thousands of mesh grippers as instances of
one mesh). Grasps that are not force closure get :data:`FAILURE_COLOR` (red).

Legibility
----------
A Panda-like palm (20 x 6 x 6 cm) is bigger than many objects, so the crowd is drawn as
outlines, not filled meshes: the fingers' boxes closed on the contacts and a contact axis
per grasp, the palms faint and hidden by default. The default camera frames the object's
bounding sphere, not the grippers.
"""

from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    CONE_COLOR,
    CONTACT_COLOR,
    CROWD_FEW,
    CROWD_FINGER_ALPHA,
    CROWD_PALM_ALPHA,
    EDGE_COLOR,
    FAILURE_COLOR,
    NUM_BINS,
    OBJECT_COLOR,
    SELECTED_ALPHA,
    SELECTED_PALM_ALPHA,
    VIRIDIS,
    bin_colors,
    colormap,
    crowd_finger_alpha,
    epsilon_bins,
    epsilon_colors,
)
from meshgrasp.viz.geometry import cone_edge_segments, cone_meshes, contact_axes, gripper_boxes
from meshgrasp.viz.recording import (
    GRASP_TIMELINE,
    OpenRecording,
    ViewerUnavailableError,
    check_can_spawn,
    check_connect_url,
    has_display,
    open_recording,
)
from meshgrasp.viz.scene import default_blueprint, log_grasp_scene, log_scores, summary_markdown
from meshgrasp.viz.writers import (
    log_contact_sets,
    log_contacts,
    log_fork_markers,
    log_grasps,
    log_object,
    log_world,
)

__all__ = [
    "AXIS_WIDTH", "CONE_COLOR", "CONTACT_COLOR", "CROWD_FEW", "CROWD_FINGER_ALPHA",
    "CROWD_PALM_ALPHA", "EDGE_COLOR", "FAILURE_COLOR", "GRASP_TIMELINE", "NUM_BINS",
    "OBJECT_COLOR", "OpenRecording", "SELECTED_ALPHA", "SELECTED_PALM_ALPHA", "VIRIDIS",
    "ViewerUnavailableError", "bin_colors", "check_can_spawn", "check_connect_url",
    "colormap", "cone_edge_segments", "cone_meshes",
    "contact_axes", "crowd_finger_alpha", "default_blueprint", "epsilon_bins",
    "epsilon_colors", "gripper_boxes", "has_display", "log_contact_sets", "log_contacts",
    "log_fork_markers", "log_grasp_scene", "log_grasps", "log_object", "log_scores",
    "log_world", "open_recording", "summary_markdown",
]
