"""Type aliases for meshgrasp's arrays, in one place (the annotations, not the shapes).

Shapes and units stay in the numpydoc docstrings (``points : (n, 3) float64, metres``);
these aliases say the dtype, so that a signature reads ``-> FloatArray`` and mypy checks
what goes in and out of the public functions.

Examples
--------
>>> import numpy as np
>>> from meshgrasp.typed import FloatArray
>>> def norms(v: FloatArray) -> FloatArray:
...     return np.linalg.norm(v, axis=-1)
>>> norms(np.array([[3.0, 4.0]]))
array([5.])
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ArrayLike",
    "BoolArray",
    "BoolOrArray",
    "FloatArray",
    "FloatOrArray",
    "IntArray",
    "NDArray",
    "Seed",
]

#: float64 array of any shape
FloatArray: TypeAlias = NDArray[np.float64]
#: bool array of any shape
BoolArray: TypeAlias = NDArray[np.bool_]
#: int64 array of any shape (indices, counts)
IntArray: TypeAlias = NDArray[np.int64]
#: what a function that takes one grasp or a batch returns: a scalar for one, an array for many
FloatOrArray: TypeAlias = float | FloatArray
BoolOrArray: TypeAlias = bool | BoolArray
#: a random seed or generator, as ``numpy.random.default_rng`` accepts it
Seed: TypeAlias = int | np.random.Generator | None
