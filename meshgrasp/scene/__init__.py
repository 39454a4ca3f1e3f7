"""meshgrasp.scene, one concept of the package.

Tabletop scenes and what a camera sees: stable placements of objects on a support
(:mod:`~meshgrasp.scene.placement`, the MuJoCo settle check in
:mod:`~meshgrasp.scene.settling`), scenes of objects that do not interpenetrate
(:mod:`~meshgrasp.scene.layout`), the grasps that stay valid in a scene
(:mod:`~meshgrasp.scene.grasps`), cameras, rendering and depth noise
(:mod:`~meshgrasp.scene.camera`, :mod:`~meshgrasp.scene.render`,
:mod:`~meshgrasp.scene.noise`), scene files (:mod:`~meshgrasp.scene.files`) and scene
folders made like datasets (:mod:`~meshgrasp.scene.generate`).

The public names are listed once, in ``__init__.pyi`` beside this file, and imported on
first use (no heavy import at ``import meshgrasp.scene``).
"""

from __future__ import annotations

from meshgrasp._lazy import attach, stub_exports

#: public name -> module that defines it, as listed in __init__.pyi
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(globals(), _EXPORTS)
