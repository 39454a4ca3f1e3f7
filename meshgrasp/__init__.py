"""meshgrasp: analytic grasp sampling and evaluation on triangle meshes.

Start with :func:`load_object` (a mesh file or a trimesh mesh, in metres),
:class:`ParallelJawGripper` and :func:`sample_antipodal_grasps` (a :class:`Grasps`:
poses, widths, contacts, force closure and epsilon per grasp; README, "From Python");
:func:`evaluate_poses` scores poses made elsewhere (:func:`read_poses` reads their files),
:func:`generate` writes a dataset folder, and the statics (:func:`wrench_matrix`,
:func:`is_force_closure`, :func:`epsilon_quality`) work on plain arrays. Units are SI.

The public API is listed once, in ``__init__.pyi`` beside this file: what type checkers
and IDEs read, and what the lazy loader reads (:func:`meshgrasp._lazy.stub_exports`);
``__all__`` derives from it. Names are imported on first use, so ``import meshgrasp``
stays cheap and has no side effects (no trimesh, fcl, rerun or coacd import until needed).
Submodules are reached the same way: ``meshgrasp.dataset.load`` and
``meshgrasp.formats.graspfile.read_qualities`` work after a plain ``import meshgrasp``.
"""

from __future__ import annotations

from meshgrasp._lazy import attach, stub_exports

__version__ = "0.1.0"

#: public name -> module that defines it, as listed in __init__.pyi
_EXPORTS: dict[str, str] = stub_exports(__file__)

__all__ = sorted(["__version__", *_EXPORTS])

__getattr__, __dir__ = attach(globals(), _EXPORTS)
