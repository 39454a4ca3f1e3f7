"""Colours and line styles of the viewer: viridis, the colour bins, red, green and grey.

Pure numpy, no rerun: :func:`epsilon_colors` and :class:`meshgrasp.viz.scales.ColorScale`
are what a test compares a recording's colours against.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "VIRIDIS", "NUM_BINS", "FAILURE_COLOR", "SUCCESS_COLOR", "MISSING_COLOR",
    "SELECTED_ALPHA", "SELECTED_PALM_ALPHA", "CROWD_ALPHA", "CROWD_FEW", "CROWD_MIN_ALPHA",
    "FORK_WIDTH", "STEM_WIDTH", "SELECTED_FORK_WIDTH", "OUTLINE_WIDTH", "PALM_WIDTH", "AXIS_WIDTH",
    "SELECTED_OUTLINE_WIDTH", "LINK_WIDTH", "OBJECT_COLOR", "FADED_OBJECT_COLOR",
    "CONTACT_COLOR", "CONE_COLOR", "EDGE_COLOR", "PART_PALETTE", "colormap", "epsilon_bins",
    "bin_colors", "epsilon_colors", "color_table", "crowd_alpha",
]

#: viridis (matplotlib's default colormap, by van der Walt and Smith, CC0) at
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

#: Number of colour bins of a continuous metric: a grasp gets its bin centre's colour, so
#: that colours can be compared exactly and the legend is a short table.
NUM_BINS = 16

#: RGBA: grasps that fail (not force closure, or a false label), grasps that succeed on a
#: yes/no metric, and grasps with no value of the metric (NaN).
FAILURE_COLOR = (214, 39, 40, 255)
SUCCESS_COLOR = (44, 160, 44, 255)
MISSING_COLOR = (150, 150, 150, 255)

#: Opacity of the step-through gripper when it is a mesh (``from_mesh`` grippers).
SELECTED_ALPHA = 90

#: Opacity of the step-through gripper's palm outline: faint, so that a palm bigger than
#: the object does not dominate the view (its fingers are opaque).
SELECTED_PALM_ALPHA = 30

#: Opacity of the crowd's fork markers: :data:`CROWD_ALPHA` up to :data:`CROWD_FEW`
#: forks, then fainter as more are drawn (:func:`crowd_alpha`), never below
#: :data:`CROWD_MIN_ALPHA`.
CROWD_ALPHA = 255
CROWD_FEW = 30
CROWD_MIN_ALPHA = 70

#: Line widths in UI points (screen space, so thin at any zoom): the crowd's forks (their
#: fingers and crossbar; the stems thinner, so that the crowd reads by its fingers), the
#: selected grasp's fork, the selected fingers' outlines and palm outline, contact axes,
#: the links between the contacts of a contact set.
FORK_WIDTH = 1.4
STEM_WIDTH = 0.7
SELECTED_FORK_WIDTH = 2.5
OUTLINE_WIDTH = 0.6
PALM_WIDTH = 0.5
AXIS_WIDTH = 3.0
SELECTED_OUTLINE_WIDTH = 1.0
LINK_WIDTH = 1.0

OBJECT_COLOR = (190, 190, 200, 255)
#: The object when contact sets are shown: see-through, so that contacts behind it show.
FADED_OBJECT_COLOR = (190, 190, 200, 110)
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

    Examples
    --------
    >>> from meshgrasp.viz.colors import colormap
    >>> colormap([0.0, 1.0])  # viridis' purple and yellow ends
    array([[ 68,   1,  84, 255],
           [253, 231,  37, 255]], dtype=uint8)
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

    Returns
    -------
    (n,) int64

    Examples
    --------
    >>> from meshgrasp.viz.colors import epsilon_bins
    >>> epsilon_bins([0.0, 0.05, 0.1], [False, True, True])  # -1: not force closure
    array([-1,  8, 15])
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
    """(NUM_BINS, 4) uint8: the colour of each epsilon bin (the colormap at its centre).

    Examples
    --------
    >>> from meshgrasp.viz.colors import NUM_BINS, bin_colors
    >>> bin_colors().shape == (NUM_BINS, 4)
    True
    """
    return colormap((np.arange(NUM_BINS) + 0.5) / NUM_BINS)


def epsilon_colors(epsilon: Any, force_closure: Any, *,
                   epsilon_max: float | None = None) -> np.ndarray:
    """(n, 4) uint8 RGBA colour of each grasp, as drawn (binned viridis, failures red).

    Parameters
    ----------
    epsilon, force_closure, epsilon_max
        As for :func:`epsilon_bins`.

    Examples
    --------
    >>> from meshgrasp.viz.colors import epsilon_colors
    >>> epsilon_colors([0.0, 0.1], [False, True])  # red failure, the top bin's yellow
    array([[214,  39,  40, 255],
           [234, 229,  31, 255]], dtype=uint8)
    """
    bins = epsilon_bins(epsilon, force_closure, epsilon_max=epsilon_max)
    return color_table()[bins]


def color_table() -> np.ndarray:
    """(NUM_BINS + 3, 4) uint8: the bins' colours, then success green, missing grey and
    failure red, so that bin -3, -2 and -1 pick the last three rows.

    Examples
    --------
    >>> from meshgrasp.viz.colors import FAILURE_COLOR, NUM_BINS, color_table
    >>> table = color_table()
    >>> table.shape == (NUM_BINS + 3, 4), tuple(table[-1].tolist()) == FAILURE_COLOR
    (True, True)
    """
    return np.vstack([bin_colors(), np.asarray([SUCCESS_COLOR, MISSING_COLOR, FAILURE_COLOR],
                                               dtype=np.uint8)])


def crowd_alpha(drawn: int) -> int:
    """Opacity of the crowd's forks for ``drawn`` grasps drawn together:
    :data:`CROWD_ALPHA` up to :data:`CROWD_FEW` grasps, then falling as
    ``1 / sqrt(drawn)`` (a crowd twice as dense is about as bright), never below
    :data:`CROWD_MIN_ALPHA`.

    Examples
    --------
    >>> from meshgrasp.viz.colors import crowd_alpha
    >>> crowd_alpha(10), crowd_alpha(120), crowd_alpha(10_000)
    (255, 128, 70)
    """
    scale = np.sqrt(CROWD_FEW / max(int(drawn), CROWD_FEW))
    return int(max(CROWD_MIN_ALPHA, round(CROWD_ALPHA * scale)))
