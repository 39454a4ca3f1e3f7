"""meshgrasp.mesh, one concept of the package.

The object: loading and validating a mesh, repair, convex parts (CoACD, cached),
sizes, the ray engine over its surface, and fcl collision geometry.

The public names are listed once, in ``__init__.pyi`` beside this file, and imported on
first use (no heavy import at ``import meshgrasp.mesh``).
"""

from __future__ import annotations

from meshgrasp._lazy import attach, stub_exports

#: public name -> module that defines it, as listed in __init__.pyi
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(globals(), _EXPORTS)
