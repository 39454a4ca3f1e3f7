"""meshgrasp.sampling, one concept of the package.

Grasp candidates: antipodal parallel-jaw grasps, n-finger contact sets, negatives.

The public names are listed once, in ``__init__.pyi`` beside this file, and imported on
first use (no heavy import at ``import meshgrasp.sampling``).
"""

from __future__ import annotations

from meshgrasp._lazy import attach, stub_exports

#: public name -> module that defines it, as listed in __init__.pyi
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(globals(), _EXPORTS)
