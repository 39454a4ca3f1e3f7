"""meshgrasp.gripper, one concept of the package.

The gripper: ParallelJawGripper, its description files and presets, its MuJoCo model,
its geometry and closing the jaws onto a surface (pads, contact patches).

The public names are listed once, in ``__init__.pyi`` beside this file, and imported on
first use (no heavy import at ``import meshgrasp.gripper``).
"""

from __future__ import annotations

from meshgrasp._lazy import attach, stub_exports

#: public name -> module that defines it, as listed in __init__.pyi
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(globals(), _EXPORTS)
