"""The drop-and-settle check: are placed objects at rest under gravity? (MuJoCo)

:func:`settle` puts objects at their placements on a horizontal support (the plane
``z = support_top``) in one MuJoCo model with gravity, lets them go and simulates
``duration`` seconds; it returns how far each object's centre of mass moved and how far
it turned. A placement is at rest when both stay under :data:`MAX_SETTLE_SHIFT` (2 mm) and
:data:`MAX_SETTLE_TURN` (2 degrees) over one second.

Each object collides as its convex hull: on a plane only the hull touches, so the rest is
decided as on the real shape; objects of one scene never touch each other
(:mod:`meshgrasp.scene.layout` keeps them apart), so hulls suffice there too. Its mass is
its volume at ``density`` (the mesh's inertia scaled to it, through
:func:`meshgrasp.physics.scene.mass_properties`). Needs the ``physics`` extra
(``pip install 'meshgrasp[physics]'``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_positive
from meshgrasp.physics.scene import import_mujoco, mass_properties, quat_wxyz

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["settle", "MAX_SETTLE_SHIFT", "MAX_SETTLE_TURN", "SETTLE_TIMESTEP"]

#: Largest shift of a resting object's centre of mass over one second, metres.
MAX_SETTLE_SHIFT = 0.002
#: Largest turn of a resting object over one second, degrees.
MAX_SETTLE_TURN = 2.0
#: Time step of the check, seconds (MuJoCo's default).
SETTLE_TIMESTEP = 0.002
#: Contact softness (MuJoCo ``solref``, ``solimp``): a time constant of twice the step (the
#: stability floor) and an impedance near 1 keep an object from sinking into the support
#: (MuJoCo's default, 0.02 s, lets a 2-degree facet sink by a millimetre and roll off).
CONTACT_SOLREF = (2 * SETTLE_TIMESTEP, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001)
#: Density of an object without a mass, kg/m^3 (wood, plastics).
DEFAULT_DENSITY = 500.0


def _fmt(values: Any) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _scene_xml(objects: Sequence[GraspObject], transforms: np.ndarray, support_top: float,
               friction: float, density: float) -> str:
    root = ET.Element("mujoco", model="meshgrasp-settle")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false")
    ET.SubElement(root, "option", timestep=f"{SETTLE_TIMESTEP:.9g}", gravity="0 0 -9.81",
                  cone="elliptic")
    default = ET.SubElement(ET.SubElement(root, "default"), "geom")
    default.set("solref", _fmt(CONTACT_SOLREF))
    default.set("solimp", _fmt(CONTACT_SOLIMP))
    asset = ET.SubElement(root, "asset")
    world = ET.SubElement(root, "worldbody")
    fr = f"{friction:.9g} 0.005 0.0001"
    ET.SubElement(world, "geom", name="support", type="plane", size="0 0 1",
                  pos=f"0 0 {support_top:.9g}", friction=fr, condim="4")
    for i, (obj, tf) in enumerate(zip(objects, transforms, strict=True)):
        hull = obj.mesh.convex_hull
        ET.SubElement(asset, "mesh", name=f"hull{i}", vertex=_fmt(hull.vertices),
                      face=" ".join(str(int(v)) for v in np.ravel(hull.faces)))
        volume = float(obj.mesh.volume) if obj.watertight else float(hull.volume)
        mass = max(volume, 1e-9) * density
        com, inertia = mass_properties(obj, mass)
        body = ET.SubElement(world, "body", name=f"object{i}", pos=_fmt(tf[:3, 3]),
                             quat=_fmt(quat_wxyz(tf[:3, :3])))
        ET.SubElement(body, "freejoint", name=f"free{i}")
        ET.SubElement(body, "inertial", pos=_fmt(com), mass=f"{mass:.9g}",
                      fullinertia=_fmt([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                        inertia[0, 1], inertia[0, 2], inertia[1, 2]]))
        ET.SubElement(body, "geom", type="mesh", mesh=f"hull{i}", friction=fr, condim="4")
    return ET.tostring(root, encoding="unicode")


def settle(objects: Sequence[GraspObject], transforms: Any, *, support_top: float = 0.0,
           duration: float = 1.0, friction: float = 0.5,
           density: float = DEFAULT_DENSITY) -> tuple[np.ndarray, np.ndarray]:
    """Let placed objects go on a support and measure how far they move (module docstring).

    Parameters
    ----------
    objects : sequence of GraspObject
        The objects.
    transforms : (n, 4, 4) float64
        World-from-object transforms of their placements (resting on ``z = support_top``).
    support_top : float, metres
        Height of the support plane.
    duration : float, seconds
        Simulated time (> 0).
    friction : float
        Coulomb friction between objects and support (> 0).
    density : float, kg/m^3
        Object density (> 0).

    Returns
    -------
    shifts : (n,) float64, metres
        How far each centre of mass moved.
    turns : (n,) float64, degrees
        How far each object turned (the angle of its relative rotation).

    Examples
    --------
    A box on its largest face stays where it is:

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.scene.placement import stable_placements
    >>> box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> shifts, turns = settle([box], stable_placements(box).transforms[:1])
    >>> bool(shifts[0] < MAX_SETTLE_SHIFT and turns[0] < MAX_SETTLE_TURN)
    True
    """
    from scipy.spatial.transform import Rotation

    mujoco = import_mujoco()
    objects = list(objects)
    tfs = as_float_array("transforms", transforms, ndim=(3,))
    if tfs.shape != (len(objects), 4, 4):
        raise ValueError(f"transforms must have shape ({len(objects)}, 4, 4), got {tfs.shape}")
    top = float(as_float_array("support_top", support_top, ndim=(0,)))
    seconds = check_positive("duration", duration, unit="seconds")
    mu = check_positive("friction", friction)
    rho = check_positive("density", density, unit="kg/m^3")
    if not objects:
        return np.zeros(0), np.zeros(0)
    model = mujoco.MjModel.from_xml_string(_scene_xml(objects, tfs, top, mu, rho))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    bodies = np.arange(1, len(objects) + 1)
    com0 = data.xipos[bodies].copy()
    quat0 = data.xquat[bodies].copy()
    for _ in range(int(round(seconds / SETTLE_TIMESTEP))):
        mujoco.mj_step(model, data)
    shifts = np.linalg.norm(data.xipos[bodies] - com0, axis=1)

    def rotation(q: np.ndarray) -> Any:
        return Rotation.from_quat(np.concatenate([q[:, 1:], q[:, :1]], axis=1))

    turns = np.degrees((rotation(data.xquat[bodies]) * rotation(quat0).inv()).magnitude())
    return shifts, np.asarray(turns, dtype=np.float64)
