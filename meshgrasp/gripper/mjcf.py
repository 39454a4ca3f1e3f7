"""A gripper's MuJoCo model (MJCF): written from its boxes, or read from its own file.

The hand model is a small MJCF file whose ``worldbody`` holds one body, the hand, in the
gripper's BASE frame (:mod:`meshgrasp.frames`), fully open:

- the hand body: its ``inertial``, and the geoms fixed to it (palm, proximal links);
- two child bodies, the fingers at ``-x`` then ``+x``, each with one slide joint along
  its closing direction (``axis="1 0 0"`` for the ``-x`` finger, ``"-1 0 0"`` for the
  other: positive closes), its ``inertial``, its pad geom and the geoms that move with it.

The description (:class:`~meshgrasp.gripper.MujocoModel`) names the two joints and the two
pad geoms. The file may also hold an ``asset`` section (meshes: ``file`` paths relative to
the MJCF's folder); nothing else (no ``default``, ``equality``, ``actuator``, ``tendon``:
the physics scene adds the free joint, the weld to the protocol's target, the joints'
range, damping and armature, the symmetric coupling of the fingers and their
force-limited actuators: :mod:`meshgrasp.physics.scene`).

:func:`hand_mjcf` writes this model for any box gripper (the bundled presets' files are
its output); :func:`read_hand` reads a gripper's model for the scene.
"""

from __future__ import annotations

import dataclasses
import pathlib
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

__all__ = ["FINGER_MASS", "HAND_MASS", "HandModel", "hand_mjcf", "read_hand"]

#: Mass of the hand body (kg) in a model written by :func:`hand_mjcf`.
HAND_MASS = 0.7
#: Mass of each finger body (kg) in a model written by :func:`hand_mjcf`.
FINGER_MASS = 0.02
#: The scene's names of the finger joints and pad geoms (``-x`` finger, ``+x`` finger).
SCENE_JOINTS = ("slide_left", "slide_right")
SCENE_PADS = ("finger_left", "finger_right")

_ALLOWED_SECTIONS = ("compiler", "asset", "worldbody")


def _fmt(values: Any) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _quat(rotation: np.ndarray) -> str | None:
    """MuJoCo's ``quat`` (w x y z) of a rotation matrix, None for the identity."""
    if np.allclose(rotation, np.eye(3)):
        return None
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return _fmt([w, x, y, z])


def _box(parent: ET.Element, name: str, extents: np.ndarray, transform: np.ndarray,
         origin: np.ndarray | None = None) -> None:
    """A box geom of full ``extents`` at base-frame ``transform``, in a body at ``origin``."""
    pos = transform[:3, 3] - (0.0 if origin is None else origin)
    geom = ET.SubElement(parent, "geom", name=name, type="box", size=_fmt(extents / 2))
    if np.any(pos != 0.0):
        geom.set("pos", _fmt(pos))
    q = _quat(transform[:3, :3])
    if q is not None:
        geom.set("quat", q)


def hand_mjcf(gripper: ParallelJawGripper, *, hand_mass: float = HAND_MASS,
              finger_mass: float = FINGER_MASS) -> str:
    """The MJCF text of a box gripper's hand, fully open (see the module docstring).

    Parameters
    ----------
    gripper : ParallelJawGripper
        A box gripper (a mesh gripper is modelled by its meshes' bounding boxes).
    hand_mass, finger_mass : float, kg
        Masses of the hand and of each finger body.

    Returns
    -------
    str
        The ``<mujoco>`` document: joints ``slide_left``/``slide_right``, pads
        ``finger_left``/``finger_right``.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.mjcf import hand_mjcf
    >>> print(hand_mjcf(ParallelJawGripper()).splitlines()[4].strip())
    <geom name="palm" type="box" size="0.10225 0.03165 0.04595" pos="0 0 0.02005" />
    """
    extents, transforms = gripper.boxes(gripper.max_width)
    root = ET.Element("mujoco", model=f"meshgrasp-hand-{gripper.name or 'custom'}")
    hand = ET.SubElement(ET.SubElement(root, "worldbody"), "body", name="hand")
    ET.SubElement(hand, "inertial", pos="0 0 0", mass=f"{hand_mass:.9g}",
                  diaginertia="0.003 0.003 0.003")
    _box(hand, "palm", extents[2], transforms[2])
    links = gripper.links
    for i, link in enumerate(links):
        if not link.moves:
            for k, side in enumerate(("left", "right")):
                j = 3 + 2 * i + k
                _box(hand, f"{link.name}_{side}", extents[j], transforms[j])
    for k, (side, axis) in enumerate((("left", "1 0 0"), ("right", "-1 0 0"))):
        origin = transforms[k][:3, 3]
        finger = ET.SubElement(hand, "body", name=f"finger_{side}", pos=_fmt(origin))
        ET.SubElement(finger, "joint", name=SCENE_JOINTS[k], type="slide", axis=axis)
        ET.SubElement(finger, "inertial", pos="0 0 0", mass=f"{finger_mass:.9g}",
                      diaginertia="1e-5 1e-5 1e-5")
        _box(finger, SCENE_PADS[k], extents[k], transforms[k], origin)
        for i, link in enumerate(links):
            if link.moves:
                j = 3 + 2 * i + k
                _box(finger, f"{link.name}_{side}", extents[j], transforms[j], origin)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


@dataclasses.dataclass(frozen=True, eq=False)
class HandModel:
    """A gripper's hand model, read for the physics scene.

    Attributes
    ----------
    hand : xml.etree.ElementTree.Element
        The hand ``body``, renamed ``hand``; its finger joints renamed ``slide_left`` and
        ``slide_right``, its pads ``finger_left`` and ``finger_right``.
    assets : list of Element
        The model's ``asset`` children, ``file`` paths made absolute.
    geoms : list of Element
        Every geom of the hand (the scene sets their contact attributes).
    joints : (Element, Element)
        The finger slide joints (the scene sets their range, damping and armature).
    """

    hand: ET.Element
    assets: list[ET.Element]
    geoms: list[ET.Element]
    joints: tuple[ET.Element, ET.Element]


def read_hand(gripper: ParallelJawGripper, *, hand_mass: float = HAND_MASS,
              finger_mass: float = FINGER_MASS) -> HandModel:
    """The hand model of ``gripper``: its own MJCF (``gripper.mujoco``), else
    :func:`hand_mjcf` of its boxes.

    Raises
    ------
    ValueError
        The MJCF cannot be read, holds a section other than ``compiler``, ``asset`` and
        ``worldbody``, has not exactly one top body, or lacks a joint or pad the
        description names (the message names the file and the element).
    """
    model = gripper.mujoco
    if model is None:
        root = ET.fromstring(hand_mjcf(gripper, hand_mass=hand_mass,
                                       finger_mass=finger_mass))
        where, folder = "the generated hand model", None
        joint_names, pad_names = SCENE_JOINTS, SCENE_PADS
    else:
        path = model.path()
        where, folder = f"gripper MJCF {path}", path.parent
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            raise ValueError(f"{where} cannot be read ({exc})") from None
        joint_names, pad_names = model.joints, model.pads
    extra = sorted({child.tag for child in root} - set(_ALLOWED_SECTIONS))
    if root.tag != "mujoco" or extra:
        raise ValueError(f"{where}: a hand model holds only compiler, asset and worldbody "
                         f"(the scene adds joints' drives and actuators), got "
                         f"{', '.join(extra) or root.tag}")
    compiler = root.find("compiler")
    if compiler is not None and compiler.get("angle", "radian") != "radian":
        raise ValueError(f"{where}: compiler angle must be 'radian'")
    world = root.find("worldbody")
    bodies = [] if world is None else world.findall("body")
    if len(bodies) != 1 or (world is not None and len(world) != 1):
        raise ValueError(f"{where}: worldbody must hold exactly one body (the hand), got "
                         f"{0 if world is None else len(world)} elements")
    hand = bodies[0]
    hand.set("name", "hand")
    for element in root.iter():  # the file's indentation is not part of the model
        element.text = element.text if element.text and element.text.strip() else None
        element.tail = None
    joints = []
    for want, scene_name in zip(joint_names, SCENE_JOINTS, strict=True):
        found = [j for j in hand.iter("joint") if j.get("name") == want]
        if len(found) != 1 or found[0].get("type") != "slide":
            raise ValueError(f"{where}: needs one slide joint named {want!r} (mujoco.joints "
                             "of the description)")
        found[0].set("name", scene_name)
        joints.append(found[0])
    for want, scene_name in zip(pad_names, SCENE_PADS, strict=True):
        found = [g for g in hand.iter("geom") if g.get("name") == want]
        if len(found) != 1:
            raise ValueError(f"{where}: needs one geom named {want!r} (mujoco.pads of the "
                             "description)")
        found[0].set("name", scene_name)
    assets = [] if root.find("asset") is None else list(root.find("asset") or [])
    for asset in assets:
        file = asset.get("file")
        if file is not None and folder is not None and not pathlib.Path(file).is_absolute():
            asset.set("file", str((folder / file).resolve()))
    return HandModel(hand=hand, assets=assets, geoms=list(hand.iter("geom")),
                     joints=(joints[0], joints[1]))
