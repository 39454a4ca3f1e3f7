"""A depth camera's noise: Gaussian error on depth and lost pixels at depth edges.

Off by default: :func:`meshgrasp.scene.render.render_view` adds noise only when given a
:class:`DepthNoise`. The model, per pixel that sees something (depth > 0):

1. **Edge dropout.** A pixel is on a depth edge when one of its four neighbours sees
   nothing or differs from it in depth by more than ``edge_threshold``; each edge pixel
   is lost (depth 0) with probability ``edge_dropout``. Stereo and time-of-flight cameras
   lose pixels along silhouettes (occlusion shadows, mixed pixels) this way.
2. **Gaussian error.** The depth of every pixel left gets
   ``N(0, (sigma + sigma_quadratic * z**2)**2)`` added (stereo error grows with the square
   of the distance; ``sigma_quadratic = 0`` gives a constant error). A pixel the noise
   would push to ``z <= 0`` is lost instead.

The random draws are a fixed number per image (one normal and one uniform variate per
pixel, whatever the scene), so the same seed gives the same noise.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from meshgrasp._checks import check_positive, check_rng

__all__ = ["DepthNoise", "apply_depth_noise", "depth_edges"]


@dataclasses.dataclass(frozen=True)
class DepthNoise:
    """Parameters of the depth-noise model (module docstring).

    Attributes
    ----------
    sigma : float, metres
        Standard deviation of the depth error at any distance (default 1 mm).
    sigma_quadratic : float, 1/metres
        Growth of the standard deviation with the squared depth (default 0).
    edge_threshold : float, metres
        A depth step larger than this between 4-neighbours makes both edge pixels
        (default 1 cm).
    edge_dropout : float
        Probability, in [0, 1], that an edge pixel is lost (default 0.5).
    """

    sigma: float = 0.001
    sigma_quadratic: float = 0.0
    edge_threshold: float = 0.01
    edge_dropout: float = 0.5

    def __post_init__(self) -> None:
        check_positive("sigma", self.sigma, allow_zero=True, unit="metres")
        check_positive("sigma_quadratic", self.sigma_quadratic, allow_zero=True,
                       unit="1/metres")
        check_positive("edge_threshold", self.edge_threshold, unit="metres")
        p = check_positive("edge_dropout", self.edge_dropout, allow_zero=True)
        if p > 1.0:
            raise ValueError(f"edge_dropout must be a probability in [0, 1], got "
                             f"{self.edge_dropout!r}")

    def as_dict(self) -> dict[str, float]:
        """The parameters as plain floats, to record beside the images."""
        return {field.name: float(getattr(self, field.name))
                for field in dataclasses.fields(self)}


def depth_edges(depth: np.ndarray, threshold: float) -> np.ndarray:
    """``(h, w)`` bool: pixels with a depth (> 0) one of whose four neighbours has none or
    differs from it by more than ``threshold`` metres (module docstring)."""
    d = np.asarray(depth, dtype=np.float64)
    seen = d > 0
    edge = np.zeros(d.shape, dtype=bool)
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(1, None), slice(None, -1)
        ta, tb = tuple(a), tuple(b)
        step = (np.abs(d[ta] - d[tb]) > threshold) | (seen[ta] != seen[tb])
        edge[ta] |= step
        edge[tb] |= step
    return edge & seen


def apply_depth_noise(depth: np.ndarray, noise: DepthNoise,
                      rng: np.random.Generator | int | None = None) -> np.ndarray:
    """A noisy copy of ``depth (h, w)`` (z-depth, metres, 0 where nothing is seen), same
    dtype: edge pixels dropped, then Gaussian error added (module docstring).

    Parameters
    ----------
    depth : (h, w) float32 or float64
    noise : DepthNoise
    rng : numpy.random.Generator, int or None
        Same seed, same noise.
    """
    if not isinstance(noise, DepthNoise):
        raise ValueError(f"noise must be a DepthNoise, got {type(noise).__name__}")
    d = np.asarray(depth)
    if d.ndim != 2:
        raise ValueError(f"depth must be an (h, w) image, got shape {d.shape}")
    rng = check_rng("rng", rng)
    normal = rng.standard_normal(d.shape)
    uniform = rng.random(d.shape)
    z = d.astype(np.float64)
    seen = z > 0
    dropped = depth_edges(z, noise.edge_threshold) & (uniform < noise.edge_dropout)
    noisy = z + normal * (noise.sigma + noise.sigma_quadratic * z**2)
    keep = seen & ~dropped & (noisy > 0)
    out: Any = np.where(keep, noisy, 0.0).astype(d.dtype, copy=False)
    return out
