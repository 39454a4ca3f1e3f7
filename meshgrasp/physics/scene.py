"""The MuJoCo scene of a grasp trial: an object's convex parts and a parallel-jaw gripper.

The scene is written as MJCF (MuJoCo's XML) here, from the object's convex parts and the
gripper's hand model (its description's own MJCF, else one written from its boxes:
:func:`meshgrasp.gripper.mjcf.read_hand`), and compiled once per object; every grasp of
the object then reuses the compiled model (:mod:`meshgrasp.physics.simulate` resets it per grasp).

Bodies (world frame = the object's frame at the start of a trial)
-----------------------------------------------------------------
- ``object``: a free body, its frame at the object's centre of mass (axes those of the
  object's frame), whose geoms are the object's convex parts
  (:attr:`meshgrasp.GraspObject.parts` of :func:`meshgrasp.physics.simulate.simulation_object`'s
  object: CoACD parts of a non-convex mesh, the mesh itself when convex); its mass is the
  given ``mass`` and its inertia the mesh's (of the watertight surface, else of the union of
  the parts) at the density that gives that mass.
- ``target``: a mocap body (kinematic, no geoms) that the protocol moves along its path.
- ``hand``: a free body (the palm box and the hand's fixed links) welded to ``target``;
  being dynamic, it has real velocities, so friction at the finger pads sees the hand's
  motion.
- ``finger_left`` / ``finger_right``: children of ``hand`` (the pads, and the links that
  move with them) on slide joints along the closing axis, their range the stroke,
  coupled by an equality constraint (they move symmetrically, as the Franka hand's do)
  and each driven by a position actuator whose force is clamped to ``force_limit``: the
  target is fully closed, so a finger on the object pushes with exactly ``force_limit``
  newtons.

The scene has no gravity: the protocols apply the object's weight (or other loads) as an
external force at its centre of mass, in whatever direction they need, and the gripper
floats, as in the gravity-free pose protocols of GraspGen and DexGraspBench. Only object-
gripper pairs collide (the gripper's own boxes never touch each other).
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_positive
from meshgrasp.gripper.mjcf import read_hand

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["CLOSING_SPEED", "Scene", "SimOptions", "build_scene", "import_mujoco",
           "mass_properties", "quat_wxyz", "scene_xml"]

INSTALL_HINT = "the physics check needs MuJoCo: pip install 'meshgrasp[physics]'"

#: Mass of the hand body (kg): only the weld sees it (the scene has no gravity).
HAND_MASS = 0.7
#: Mass of each finger body (kg).
FINGER_MASS = 0.02
#: Closing speed (m/s) a finger reaches under ``force_limit`` before it touches the object
#: (joint damping = force_limit / speed); the Franka hand closes at up to 0.1 m/s per finger.
CLOSING_SPEED = 0.15
#: Position error (m) at which the actuator force reaches ``force_limit`` (kp = limit / this).
SATURATION_ERROR = 0.005
#: Reflected inertia of each finger's drive (kg, MuJoCo's joint ``armature``): the motor
#: and gearbox behind a real finger. MuJoCo's soft contacts are stiff in proportion to the
#: effective mass at the contact; with a bare 20 g finger a 70 N push sinks centimetres
#: into the object, with 0.5 kg about 0.3 mm.
FINGER_ARMATURE = 0.5
#: Contact softness (MuJoCo ``solref`` time constant, s, and ``solimp``): 0.008 s is twice
#: the default time step (MuJoCo's stability floor), ``solimp`` near 1 keeps penetration
#: under a millimetre at the force limit.
CONTACT_SOLREF = (0.008, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001)


def import_mujoco() -> Any:
    """``import mujoco`` with an install hint when it is missing."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - CI installs the extra
        raise ImportError(INSTALL_HINT) from exc
    return mujoco


def quat_wxyz(r: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z), shape (..., 4), of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(r).as_quat()
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


@dataclasses.dataclass(frozen=True)
class SimOptions:
    """Solver settings of a trial (MuJoCo's ``<option>``) and the contact model.

    Attributes
    ----------
    timestep : float, seconds
        Integration step (default 0.004, DexGraspBench's; checked against 0.001 in
        ``benchmarks/physics.py``).
    solver : {"Newton", "CG", "PGS"}
        Constraint solver.
    cone : {"pyramidal", "elliptic"}
        Friction cone approximation.
    iterations : int
        Solver iterations per step.
    impratio : float
        Ratio of frictional to normal constraint impedance; 10 (MuJoCo recommends > 1 with
        elliptic cones): with 1, soft friction lets a held object creep (a bar held 12 cm
        from its centre of mass turned 10 deg in 2 s at 70 N).
    torsional_friction : float, metres
        MuJoCo's torsional friction coefficient (condim 4: soft-finger contacts, like the
        analytic model's). Default 0.002 m.
    multiccd : bool
        Several contact points per convex pair (a flat pad on a flat face gets a patch,
        which resists rotation about the contact normal); otherwise one point.
    start : {"contact", "open"}
        ``"contact"`` (default): the fingers start 2 mm before the first of them touches
        the object (the pose's closure on the convex parts), close until the grasp is at
        rest, and a trial at rest one check into the protocol's last stillness ends
        there; ``"open"``: fully open, closing for the whole stroke plus 0.1 s, every
        step run (the trials before issue 23, bit for bit: ``benchmarks/physics.py``
        compares the two, 100 % of labels kept).
    """

    timestep: float = 0.004
    solver: str = "Newton"
    cone: str = "elliptic"
    iterations: int = 50
    impratio: float = 10.0
    torsional_friction: float = 0.002
    multiccd: bool = True
    start: str = "contact"

    def __post_init__(self) -> None:
        if self.start not in ("contact", "open"):
            raise ValueError(f"start must be 'contact' or 'open', got {self.start!r}")
        check_positive("timestep", self.timestep, unit="seconds")
        check_positive("impratio", self.impratio)
        check_positive("torsional_friction", self.torsional_friction, allow_zero=True,
                       unit="metres")
        if self.solver not in ("Newton", "CG", "PGS"):
            raise ValueError(f"solver must be 'Newton', 'CG' or 'PGS', got {self.solver!r}")
        if self.cone not in ("pyramidal", "elliptic"):
            raise ValueError(f"cone must be 'pyramidal' or 'elliptic', got {self.cone!r}")
        if not isinstance(self.iterations, int) or self.iterations < 1:
            raise ValueError(f"iterations must be an int >= 1, got {self.iterations!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """A compiled trial scene and the indices the protocols need.

    Attributes
    ----------
    model : mujoco.MjModel
    object_body, hand_body : int
        Body ids.
    object_geoms : (k,) int
        Geom ids of the object's parts.
    finger_geoms : (2,) int
        Geom ids of the left (-x) and right (+x) fingers.
    object_qpos : int
        Address of the object's free joint in ``qpos`` (position, then quaternion w x y z).
    hand_qpos : int
        Address of the hand's free joint in ``qpos``.
    finger_qpos : (2,) int
        Addresses of the finger slide joints in ``qpos``.
    mass : float, kg
        The object's mass.
    center_of_mass : (3,) float64, metres
        The object's centre of mass in its own frame.
    open_width : float, metres
        Finger opening at the start of a trial (the gripper's ``max_width``).
    """

    model: Any
    object_body: int
    hand_body: int
    object_geoms: np.ndarray
    finger_geoms: np.ndarray
    object_qpos: int
    hand_qpos: int
    finger_qpos: np.ndarray
    mass: float
    center_of_mass: np.ndarray
    open_width: float


def mass_properties(obj: GraspObject, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass and inertia tensor of ``obj`` at total ``mass``.

    An object read from a description file that states a possible inertia
    (:attr:`meshgrasp.GraspObject.inertia`) has that inertia, scaled to ``mass``, about its
    stated centre of mass. Otherwise the watertight surface gives them when it encloses a
    volume, else the union of the convex parts does (their overlaps counted twice: CoACD
    parts barely overlap).

    Returns
    -------
    center_of_mass : (3,) float64, metres, object frame
    inertia : (3, 3) float64, kg m^2, about the centre of mass, object-frame axes

    Examples
    --------
    A solid 4 x 6 x 10 cm box of 0.24 kg: centre of mass at its centre, inertia
    ``m (b^2 + c^2) / 12`` about each axis.

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.physics.scene import mass_properties
    >>> box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> com, inertia = mass_properties(box, 0.24)
    >>> com.round(6) + 0.0, inertia.diagonal().round(7)
    (array([0., 0., 0.]), array([0.000272, 0.000232, 0.000104]))
    """
    if obj.inertia is not None and obj.mass:  # the description file's (URDF, MJCF)
        return (np.array(obj.center_of_mass, dtype=np.float64),
                np.asarray(obj.inertia, dtype=np.float64) * (mass / obj.mass))
    mesh = obj.mesh
    if obj.watertight and mesh.volume > 0:
        density = mass / mesh.volume
        return (np.asarray(mesh.center_mass, dtype=np.float64),
                np.asarray(mesh.moment_inertia, dtype=np.float64) * density)
    parts = [p for p in obj.parts if p.volume > 0]
    volumes = np.array([p.volume for p in parts])
    density = mass / volumes.sum()
    coms = np.array([p.center_mass for p in parts])
    com = (coms * volumes[:, None]).sum(axis=0) / volumes.sum()
    inertia = np.zeros((3, 3))
    for part, vol, c in zip(parts, volumes, coms, strict=True):
        d = c - com  # parallel-axis theorem
        inertia += density * np.asarray(part.moment_inertia) + (
            density * vol * (d @ d * np.eye(3) - np.outer(d, d)))
    return com, inertia


def _fmt(values: Any) -> str:
    """Numbers as MJCF text, 9 significant digits each (``tolist`` gives Python floats:
    the same text as formatting each ``float(v)``, without a NumPy scalar per value)."""
    return " ".join(map("{:.9g}".format, np.ravel(values).astype(np.float64).tolist()))


def _convex_parts(obj: GraspObject) -> list[trimesh.Trimesh]:
    parts = [p for p in obj.parts if len(p.faces) >= 4 and p.volume > 0]
    if not parts:
        raise ValueError(f"obj {obj.name!r} has no convex parts with a volume (a flat mesh "
                         "cannot be simulated)")
    return parts


def scene_xml(obj: GraspObject, gripper: ParallelJawGripper, *, friction: float,
              mass: float, force_limit: float, options: SimOptions) -> str:
    """The MJCF text of the trial scene (see the module docstring)."""
    parts = _convex_parts(obj)
    com, inertia = mass_properties(obj, mass)
    root = ET.Element("mujoco", model=f"meshgrasp-{obj.name}")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false")
    opt = ET.SubElement(root, "option", timestep=f"{options.timestep:.9g}",
                        gravity="0 0 0", solver=options.solver, cone=options.cone,
                        iterations=str(options.iterations),
                        impratio=f"{options.impratio:.9g}", integrator="implicitfast")
    ET.SubElement(opt, "flag", multiccd="enable" if options.multiccd else "disable",
                  gravity="disable")
    default = ET.SubElement(ET.SubElement(root, "default"), "geom")
    default.set("solref", _fmt(CONTACT_SOLREF))
    default.set("solimp", _fmt(CONTACT_SOLIMP))
    asset = ET.SubElement(root, "asset")
    # The object's body frame sits at its centre of mass (the parts shifted by -com): a
    # free body whose frame lies far from its mass (a mesh modelled metres from its
    # origin, as ACRONYM's table is, 3 m) turns about that far origin numerically, and the
    # first contact threw such an object away (issue 23: 857 of the table's 2,000 grasps).
    for i, part in enumerate(parts):
        ET.SubElement(asset, "mesh", name=f"part{i}", vertex=_fmt(part.vertices - com),
                      face=" ".join(map(str, np.ravel(part.faces).astype(np.int64).tolist())))
    fr = f"{friction:.9g} {options.torsional_friction:.9g} 0"
    world = ET.SubElement(root, "worldbody")
    # contype/conaffinity: object 1/2, gripper 2/1 -> only object-gripper pairs collide.
    body = ET.SubElement(world, "body", name="object", pos=_fmt(com))
    ET.SubElement(body, "freejoint", name="object_free")
    ixx, iyy, izz = np.diag(inertia)
    ET.SubElement(body, "inertial", pos="0 0 0", mass=f"{mass:.9g}",
                  fullinertia=_fmt([ixx, iyy, izz, inertia[0, 1], inertia[0, 2],
                                    inertia[1, 2]]))
    for i in range(len(parts)):
        ET.SubElement(body, "geom", name=f"object_part{i}", type="mesh", mesh=f"part{i}",
                      contype="1", conaffinity="2", condim="4", friction=fr)
    ET.SubElement(world, "body", name="target", mocap="true")
    # The hand: the gripper's own MJCF, else one written from its boxes (the same for a
    # box gripper: meshgrasp.gripper.mjcf), with the scene's free joint, finger drives and
    # contact attributes.
    model = read_hand(gripper, hand_mass=HAND_MASS, finger_mass=FINGER_MASS)
    asset.extend(model.assets)
    world.append(model.hand)
    model.hand.insert(0, ET.Element("freejoint", name="hand_free"))
    for geom in model.geoms:
        for key, value in (("contype", "2"), ("conaffinity", "1"), ("condim", "4"),
                           ("friction", fr)):
            geom.set(key, value)
    stroke = (gripper.max_width - gripper.min_width) / 2
    damping = force_limit / CLOSING_SPEED
    for joint in model.joints:
        for key, value in (("range", f"0 {stroke:.9g}"), ("limited", "true"),
                           ("damping", f"{damping:.9g}"),
                           ("armature", f"{FINGER_ARMATURE:.9g}")):
            joint.set(key, value)
    equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "weld", body1="target", body2="hand", solref="0.01 1")
    ET.SubElement(equality, "joint", joint1="slide_left", joint2="slide_right",
                  polycoef="0 1 0 0 0")
    actuator = ET.SubElement(root, "actuator")
    kp = force_limit / SATURATION_ERROR
    for name in ("left", "right"):
        ET.SubElement(actuator, "position", name=f"close_{name}", joint=f"slide_{name}",
                      kp=f"{kp:.9g}", ctrlrange=f"0 {stroke:.9g}", ctrllimited="true",
                      forcerange=f"{-force_limit:.9g} {force_limit:.9g}",
                      forcelimited="true")
    return ET.tostring(root, encoding="unicode")


def build_scene(obj: GraspObject, gripper: ParallelJawGripper, *, friction: float,
                mass: float, force_limit: float, options: SimOptions) -> Scene:
    """Compile the trial scene of ``obj`` and ``gripper`` (arguments as
    :func:`meshgrasp.physics.simulate.simulate_grasps`; validated there)."""
    mujoco = import_mujoco()
    xml = scene_xml(obj, gripper, friction=friction, mass=mass, force_limit=force_limit,
                    options=options)
    model = mujoco.MjModel.from_xml_string(xml)

    def body(name: str) -> int:
        return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name))

    def joint_qpos(name: str) -> int:
        return int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT,
                                                        name)])

    object_body = body("object")
    geoms = np.flatnonzero(model.geom_bodyid == object_body)
    fingers = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"finger_{n}")
                        for n in ("left", "right")])
    com, _ = mass_properties(obj, mass)
    return Scene(model=model, object_body=object_body, hand_body=body("hand"),
                 object_geoms=geoms, finger_geoms=fingers,
                 object_qpos=joint_qpos("object_free"), hand_qpos=joint_qpos("hand_free"),
                 finger_qpos=np.array([joint_qpos("slide_left"), joint_qpos("slide_right")]),
                 mass=float(mass), center_of_mass=com, open_width=gripper.max_width)
