"""Colours of the viewer: viridis, the epsilon bins, the failure red, and the line styles.

Pure numpy, no rerun: :func:`epsilon_colors` is what a test compares a recording's colours
against.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "VIRIDIS", "NUM_BINS", "FAILURE_COLOR", "SELECTED_ALPHA", "SELECTED_PALM_ALPHA",
    "CROWD_FINGER_ALPHA", "CROWD_FEW", "CROWD_PALM_ALPHA", "OUTLINE_WIDTH", "PALM_WIDTH",
    "AXIS_WIDTH", "SELECTED_OUTLINE_WIDTH", "OBJECT_COLOR", "CONTACT_COLOR", "CONE_COLOR",
    "EDGE_COLOR", "PART_PALETTE", "colormap", "epsilon_bins", "bin_colors", "epsilon_colors",
    "color_table", "crowd_finger_alpha",
]


#: t = 0, 1/16, ..., 1; values read from matplotlib's ``_cm_listed.py``.
VIRIDIS = np.array([
    [0.267004, 0.004874, 0.329415],
    [0.282327, 0.094955, 0.417331],
    [0.278826, 0.175490, 0.483397],
    [0.258965, 0.251537, 0.524736],
    [0.229739, 0.322361, 0.545706],
    [0.199430, 0.387607, 0.554642],
    [0.172719, 0.448791, 0.557885],
    [0.149039, 0.508051, 0.557250],
    [0.127568, 0.566949, 0.550556],
    [0.120638, 0.625828, 0.533488],
    [0.157851, 0.683765, 0.501686],
    [0.246070, 0.738910, 0.452024],
    [0.369214, 0.788888, 0.382914],
    [0.515992, 0.831158, 0.294279],
    [0.678489, 0.863742, 0.189503],
    [0.845561, 0.887322, 0.099702],
    [0.993248, 0.906157, 0.143936],
])

#: Camera distance from the look target, in radii of the framed sphere.

#: Number of epsilon colour bins (one gripper mesh entity per bin).
NUM_BINS = 16

#: RGBA colour of grasps that are not force closure.
FAILURE_COLOR = (214, 39, 40, 255)

#: Opacity of the step-through gripper when it is a mesh (``from_mesh`` grippers).
SELECTED_ALPHA = 90

#: Opacity of the step-through gripper's palm outline (its fingers are opaque).
SELECTED_PALM_ALPHA = 110

#: Opacity of the crowd's finger outlines when at most :data:`CROWD_FEW` grasps are drawn
#: (fainter for more, see :func:`crowd_finger_alpha`), and of its palm outlines: the
#: contact axes, opaque, stand out in front of them.
CROWD_FINGER_ALPHA = 120
CROWD_FEW = 20
CROWD_PALM_ALPHA = 60

#: Line widths in UI points (screen space, so thin at any zoom): crowd finger outlines
#: (and the step-through palm's), crowd palm outlines, contact axes, the step-through
#: fingers' outlines.
OUTLINE_WIDTH = 0.6
PALM_WIDTH = 0.5
AXIS_WIDTH = 3.0
SELECTED_OUTLINE_WIDTH = 1.0

OBJECT_COLOR = (190, 190, 200, 255)
CONTACT_COLOR = (255, 140, 0, 255)
CONE_COLOR = (255, 165, 0, 90)
EDGE_COLOR = (255, 210, 120, 255)
PART_PALETTE = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [148, 103, 189],
                          [140, 86, 75], [227, 119, 194], [188, 189, 34], [23, 190, 207]])


def colormap(t: Any) -> np.ndarray:
    """Viridis colours for values in [0, 1] (clipped).

    Parameters
    ----------
    t : (n,) float

    Returns
    -------
    (n, 4) uint8 RGBA
    """
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    x = np.linspace(0.0, 1.0, len(VIRIDIS))
    rgb = np.stack([np.interp(t, x, VIRIDIS[:, c]) for c in range(3)], axis=-1)
    rgba = np.concatenate([np.round(rgb * 255), np.full(t.shape + (1,), 255.0)], axis=-1)
    return rgba.astype(np.uint8)


def epsilon_bins(epsilon: Any, force_closure: Any, *,
                 epsilon_max: float | None = None) -> np.ndarray:
    """The colour bin of each grasp: 0..NUM_BINS-1, or -1 for a failure.

    Parameters
    ----------
    epsilon : (n,) float
    force_closure : (n,) bool
    epsilon_max : float, optional
        Epsilon that maps to the top of the colormap; default the largest epsilon among the
        force-closure grasps (1 when there is none).
    """
    eps = np.asarray(epsilon, dtype=np.float64)
    fc = np.asarray(force_closure, dtype=bool)
    if epsilon_max is None:
        top = float(eps[fc].max()) if fc.any() else 0.0
        epsilon_max = top if top > 0 else 1.0
    t = np.clip(eps / epsilon_max, 0.0, 1.0)
    bins = np.minimum((t * NUM_BINS).astype(np.int64), NUM_BINS - 1)
    return np.where(fc, bins, -1)


def bin_colors() -> np.ndarray:
    """(NUM_BINS, 4) uint8: the colour of each epsilon bin (the colormap at its centre)."""
    return colormap((np.arange(NUM_BINS) + 0.5) / NUM_BINS)


def epsilon_colors(epsilon: Any, force_closure: Any, *,
                   epsilon_max: float | None = None) -> np.ndarray:
    """(n, 4) uint8 RGBA colour of each grasp, as drawn (binned viridis, failures red).

    Parameters
    ----------
    epsilon : (n,) float
    force_closure : (n,) bool
    epsilon_max : float, optional
        As for :func:`epsilon_bins`.
    """
    bins = epsilon_bins(epsilon, force_closure, epsilon_max=epsilon_max)
    return color_table()[bins]


def color_table() -> np.ndarray:
    """(NUM_BINS + 1, 4) uint8: the bins' colours, then the failure colour, so that bin -1
    picks the last row."""
    return np.vstack([bin_colors(), np.asarray(FAILURE_COLOR, dtype=np.uint8)])



def crowd_finger_alpha(drawn: int) -> int:
    """Opacity of the crowd's finger outlines for ``drawn`` grasps drawn together:
    :data:`CROWD_FINGER_ALPHA` up to :data:`CROWD_FEW` grasps, then falling as
    ``1 / sqrt(drawn)`` (a crowd twice as dense is about as bright), never below 30."""
    scale = np.sqrt(CROWD_FEW / max(int(drawn), CROWD_FEW))
    return int(max(30, round(CROWD_FINGER_ALPHA * scale)))

