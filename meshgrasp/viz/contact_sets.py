"""n-finger contact sets in rerun: each set's contacts linked, and a step-through."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp.grasps import ContactSets
from meshgrasp.viz.colors import CONTACT_COLOR, LINK_WIDTH, SELECTED_FORK_WIDTH, crowd_alpha
from meshgrasp.viz.geometry import drawn_indices, links_per_set, set_links
from meshgrasp.viz.recording import GRASP_TIMELINE, rerun_sdk, stream
from meshgrasp.viz.scales import ColorScale, best_first_order, color_scale
from meshgrasp.viz.writers import log_selected_contacts

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

__all__ = ["log_contact_sets"]


def log_contact_sets(sets: ContactSets, *, scale: ColorScale | None = None,
                     friction: float | None = None, length: float = 0.02,
                     max_grasps: int | None = None, best: bool = False,
                     recording: rr.RecordingStream | None = None,
                     entity: str = "world") -> None:
    """Log n-finger contact sets: each set's contacts, linked, and a step-through.

    The crowd (static; ``max_grasps`` sets picked as :func:`log_grasps` picks grasps):
    ``world/contact_sets/points`` their contacts and ``world/contact_sets/links`` the
    lines that link the contacts of one set (:func:`~meshgrasp.viz.geometry.set_links`:
    a segment, a triangle, or a star from the centroid), in the set's colour. The
    step-through (every set on the ``grasp`` timeline, best first):
    ``world/selected_contacts`` holds set i's contacts, links (bold, orange), inward
    normals and cones. :func:`~meshgrasp.viz.scene.log_grasp_scene` fades the object so
    that contacts behind it show.

    Parameters
    ----------
    sets : ContactSets
    scale, friction, length, max_grasps, best, recording, entity
        As for :func:`~meshgrasp.viz.jaw_grasps.log_grasps`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import load_object, sample_contact_sets
    >>> from meshgrasp.viz import entity_paths, log_contact_sets, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> sets = sample_contact_sets(box, 3, 4, friction=0.5, rng=0)  # 4 sets of 3 contacts
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "sets.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_contact_sets(sets, recording=rec)
    ...     found = entity_paths(path, "/world/contact_sets")
    >>> found
    ['/world/contact_sets/links', '/world/contact_sets/points']
    """
    if not isinstance(sets, ContactSets):
        raise ValueError(f"sets must be a meshgrasp.ContactSets, got {type(sets).__name__}")
    length = check_positive("length", length)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    if scale is None:
        scale = color_scale("epsilon", epsilon=sets.epsilon, force_closure=sets.force_closure)
    elif len(scale) != len(sets):
        raise ValueError(f"scale must hold one value per set ({len(sets)}), got {len(scale)}")
    rerun = rerun_sdk()
    rec = stream(recording)
    order = best_first_order(sets.epsilon)
    g = sets[order]
    if len(g) == 0:
        return
    colors = scale.take(order).colors()
    k = g.contacts.shape[1]
    per_set = links_per_set(k)
    pick = drawn_indices(len(g), max_grasps, best=best)
    if len(pick):
        rec.log(f"{entity}/contact_sets/points",
                rerun.Points3D(g.contacts[pick].reshape(-1, 3),
                               colors=np.repeat(colors[pick], k, axis=0),
                               radii=0.05 * length), static=True)
        faded = colors[pick].copy()
        faded[:, 3] = crowd_alpha(len(pick))
        rec.log(f"{entity}/contact_sets/links",
                rerun.LineStrips3D(set_links(g.contacts[pick]),
                                   colors=np.repeat(faded, per_set, axis=0),
                                   radii=rerun.Radius.ui_points(LINK_WIDTH)), static=True)
    index = [rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(len(g)))]
    _log_selected_links(rerun, rec, f"{entity}/selected_contacts/links", index, g.contacts)
    log_selected_contacts(rerun, rec, f"{entity}/selected_contacts", index, g.contacts,
                          g.normals, friction=friction, length=length)


def _log_selected_links(rerun: Any, rec: Any, path: str, index: list[Any],
                        contacts: np.ndarray) -> None:
    count, k = contacts.shape[:2]
    rec.send_columns(path, indexes=index, columns=rerun.LineStrips3D.columns(
        strips=set_links(contacts)).partition(np.full(count, links_per_set(k))))
    rec.log(path, rerun.LineStrips3D.from_fields(
        colors=CONTACT_COLOR, radii=rerun.Radius.ui_points(SELECTED_FORK_WIDTH)), static=True)
