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

from meshgrasp._lazy import attach, stub_exports

#: public name -> module that defines it, as listed in __init__.pyi: imported on first
#: use, so `from meshgrasp import viz` imports no rerun or matplotlib; a submodule
#: (viz.sheet, viz.colors, ...) is imported on first access too
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(globals(), _EXPORTS)
