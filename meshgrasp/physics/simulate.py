"""Physics check of parallel-jaw grasps in MuJoCo: does the closing gripper hold the object?

:func:`simulate_grasps` runs one trial per grasp: the gripper is placed at the grasp
pose around the floating object, its fingers 2 mm outside the width at which the first
of them touches (``SimOptions.start``; fully open with ``"open"``); its coupled fingers
close with a force limit until the grasp is at rest; then a protocol
(:mod:`meshgrasp.physics.protocols`: ``shake``, ``tug``, ``six-directions``) moves the
hand and loads the object. The result says per grasp whether the object stayed in the
hand, how far it drifted and turned relative to the hand, when it was lost, and how many
contacts each finger had at the end. The scene is :mod:`meshgrasp.physics.scene`.

Needs the optional ``mujoco`` package: ``pip install 'meshgrasp[physics]'``. See
docs/physics.md for the protocols, the defaults and the label-stability study.

Defaults
--------
- ``force_limit = 70 N`` per finger: the Franka hand's continuous grasp force
  (Franka Emika datasheet: 70 N continuous, 140 N maximum).
- ``mass = 0.2 kg``: the object's mass (its density follows from the mesh volume), unless
  its description file (URDF, MJCF: :attr:`meshgrasp.GraspObject.mass`) states one.
- ``friction = 0.5``: Coulomb coefficient at the finger pads (the analytic default).
- ``pose_noise = (0.0005, 0.5 deg)``: each trial's grasp pose is perturbed by a random
  translation (standard deviation 0.5 mm per axis) and rotation (0.5 deg per axis) drawn
  from ``rng``, so a label that hinges on a sub-millimetre placement shows up as unstable
  across seeds instead of being hidden. Pass ``pose_noise=(0, 0)`` for exact poses.
- ``decompose = True``: a non-convex object collides as its convex parts (the object's
  own CoACD decomposition, else one made here through the disk cache of
  :mod:`meshgrasp.mesh.convex_parts`), never silently as its convex hull
  (:func:`simulation_object`). ``decompose=False`` simulates the hull and warns with the
  fraction of it the mesh fills.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from meshgrasp._checks import check_positive, check_rng
from meshgrasp.frames import check_poses, check_widths
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import GraspObject
from meshgrasp.physics import batch as physics_batch
from meshgrasp.physics.protocols import PROTOCOLS, Protocol, make_protocol
from meshgrasp.physics.scene import (
    CLOSING_SPEED,
    Scene,
    SimOptions,
    build_scene,
    import_mujoco,
    quat_wxyz,
)

__all__ = ["FORCE_LIMIT", "MASS", "POSE_NOISE", "PROTOCOLS", "START_CLEARANCE",
           "START_OVERLAP", "PhysicsResults", "SimOptions", "Trajectory", "hull_fill",
           "object_mass", "replay_grasp", "simulate_grasps", "simulation_object",
           "still_tail"]

logger = logging.getLogger(__name__)

#: Franka hand continuous grasp force, N per finger (datasheet: 70 N continuous).
FORCE_LIMIT = 70.0
#: Default object mass, kg.
MASS = 0.2
#: Default pose noise: translation std (m) and rotation std (rad) per axis.
POSE_NOISE = (0.0005, np.radians(0.5))
#: Seconds after the fingers could have travelled their full stroke before the grasp is
#: taken as closed (the contact forces settle).
CLOSE_SETTLE = 0.1
#: Seconds between the checks for a lost object (and frames of a recorded trial).
CHECK_INTERVAL = 0.02
#: Gap (m) left before the first finger touches when a trial starts at the contact width
#: (``SimOptions.start="contact"``): the finger reaches its closing speed within about a
#: millisecond (the drive's time constant, armature / damping), so it touches at the speed
#: it has when closing from fully open.
START_CLEARANCE = 0.002
#: Distance (m) at which a finger counts as touching while its travel is computed.
TOUCH_TOLERANCE = 1e-4
#: Depth (m) past which a gripper part (finger, palm, link) inside the object at the start
#: of a trial makes the grasp a collision at the start: not held, not simulated
#: (:meth:`_Trial.start_overlap`). Poses the sampler kept (collision-free on the mesh)
#: start at most 2.3 mm deep in the convex parts once the pose noise moves them (400
#: noisy grasps of each bundled asset), so their trials run as before.
START_OVERLAP = 0.005
#: Most conservative-advancement steps per finger and part (the travel then reached is
#: a lower bound).
TOUCH_ITERATIONS = 30
#: A closing grasp is at rest (closed: ``SimOptions.start="contact"``) when the fingers
#: and the object's centre of mass move slower than this (m/s: at most 1.5 mm in the
#: 0.3 s of settling the whole stroke's closing would still add, against the protocols'
#: 2 cm drift threshold) ...
REST_SPEED = 5e-3
#: ... and the object turns slower than this (rad/s: under 1 deg in those 0.3 s, against
#: the 15 deg threshold).
REST_SPIN = 5e-2
#: A closed mesh filling at least this fraction of its convex hull is convex (round-off
#: of the two volumes); any other mesh is simulated as its convex parts.
CONVEX_FILL = 1.0 - 1e-6


def _tcp_offset(gripper: ParallelJawGripper) -> float:
    """Distance (m) along the gripper's +z from its pose origin (the base) to the grasp
    centre, about which the shake protocol turns the hand. The one place that knows the
    pose frame: poses are object-from-gripper-BASE, the geometry is in the base frame."""
    return float(gripper.tcp_offset)


@dataclasses.dataclass(frozen=True, eq=False)
class PhysicsResults:
    """Per-grasp outcome of :func:`simulate_grasps` (all arrays have one row per grasp).

    Attributes
    ----------
    held : (n,) bool
        The object stayed in the hand (both fingers touch it, and its drift and rotation
        are under the protocol's thresholds, at the end of every segment).
    drift : (n,) float64, metres
        Largest displacement of the object's centre of mass relative to the hand, from the
        closed grasp to the end of a segment (NaN when the fingers closed on nothing or
        the gripper started inside the object).
    rotation : (n,) float64, radians
        Largest rotation angle of the object relative to the hand, likewise.
    time_of_loss : (n,) float64, seconds
        Simulated time (from the start of the trial, summed over segments) when a
        threshold was first passed; NaN when held; the end of closing when a finger
        closed on nothing; 0 when the gripper started inside the object (a finger, the
        palm or a link deeper than :data:`START_OVERLAP`: the trial is not run).
    contacts : (n, 2) int64
        Contact points between the object and the left (-x) and right (+x) finger at the
        end of the trial (of the last segment; at the start, for a gripper that started
        inside the object).
    protocol : str
        The protocol's name.
    held_fraction : (n,) float64 in [0, 1], optional
        The share of several trials of each grasp (other pose-noise draws) that held,
        where they were run (:func:`meshgrasp.dataset.physics_labels.simulate_trials`); None for
        one trial, whose fraction is ``held`` as 0 or 1 (:attr:`fraction`).
    """

    held: np.ndarray
    drift: np.ndarray
    rotation: np.ndarray
    time_of_loss: np.ndarray
    contacts: np.ndarray
    protocol: str
    held_fraction: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.held)

    @property
    def fraction(self) -> np.ndarray:
        """(n,) float64: ``held_fraction``, or ``held`` as 0.0 / 1.0 after one trial."""
        if self.held_fraction is None:
            return self.held.astype(np.float64)
        return np.asarray(self.held_fraction, dtype=np.float64)

    @property
    def source(self) -> str:
        """The label's source name, ``"mujoco:<protocol>"``."""
        return f"mujoco:{self.protocol}"


@dataclasses.dataclass
class Trajectory:
    """A recorded trial: poses over simulated time (see :func:`replay_grasp`).

    Attributes
    ----------
    times : (f,) float64, seconds
    object_poses : (f, 4, 4) float64
        World-from-object (the world is the object's frame at the start).
    hand_poses : (f, 4, 4) float64
        World-from-hand (the gripper's pose frame).
    opening : (f,) float64, metres
        Distance between the finger pads.
    """

    times: list[float] = dataclasses.field(default_factory=list)
    object_poses: list[np.ndarray] = dataclasses.field(default_factory=list)
    hand_poses: list[np.ndarray] = dataclasses.field(default_factory=list)
    opening: list[float] = dataclasses.field(default_factory=list)


def _rotvecs_to_matrices(v: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(v).as_matrix()


def _noisy_poses(poses: np.ndarray, noise: tuple[float, float],
                 rng: np.random.Generator) -> np.ndarray:
    """``poses @ delta`` with a random small motion ``delta`` in the gripper frame."""
    n = len(poses)
    draws = rng.standard_normal((n, 6))
    delta = np.tile(np.eye(4), (n, 1, 1))
    delta[:, :3, :3] = _rotvecs_to_matrices(draws[:, 3:] * noise[1])
    delta[:, :3, 3] = draws[:, :3] * noise[0]
    return poses @ delta


class _Trial:
    """Runs trials on one compiled scene (one MjData reused)."""

    def __init__(self, scene: Scene, protocol: Protocol, tcp_offset: float,
                 stroke: float, start: str = "contact") -> None:
        mujoco = import_mujoco()
        self.mj = mujoco
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.protocol = protocol
        self.tcp = np.array([0.0, 0.0, tcp_offset])
        self.dt = float(self.model.opt.timestep)
        self.stroke = float(stroke)
        self.start = start
        self.check = max(1, int(round(CHECK_INTERVAL / self.dt)))
        #: Steps of closing from fully open (``start="open"``): the whole stroke, settled.
        self.close_steps = self._round_up(stroke / CLOSING_SPEED + CLOSE_SETTLE)
        # The geoms that move with each finger (its body and the bodies below it).
        m = self.model
        self._finger_geoms = []
        for adr in scene.finger_qpos:
            joint = int(np.flatnonzero(m.jnt_qposadr == adr)[0])
            below = {int(m.jnt_bodyid[joint])}
            for b in range(m.nbody):  # parents come before their children
                if int(m.body_parentid[b]) in below:
                    below.add(b)
            self._finger_geoms.append(np.flatnonzero(np.isin(m.geom_bodyid, list(below))))
        self._finger_joints = [int(np.flatnonzero(m.jnt_qposadr == adr)[0])
                               for adr in scene.finger_qpos]
        self._finger_dofs = np.array([int(m.jnt_dofadr[j]) for j in self._finger_joints])
        self._object_dof = int(m.jnt_dofadr[m.body_jntadr[scene.object_body]])
        self._hand_dof = int(m.jnt_dofadr[m.body_jntadr[scene.hand_body]])
        #: Per segment, the step after which its controls no longer change (None: no
        #: motion before a stillness, or none).
        self.tails = [still_tail(seg) for seg in protocol.segments]
        self.weight = scene.mass * 9.81
        # Per geom id: 0 object, 1 left finger, 2 right finger, 3 anything else.
        self._geom_role = np.full(self.model.ngeom, 3, dtype=np.int64)
        self._geom_role[scene.object_geoms] = 0
        self._geom_role[scene.finger_geoms] = (1, 2)

    # -------------------------------------------------------------- state helpers
    def _round_up(self, seconds: float) -> int:
        """Steps covering ``seconds``, rounded up to a whole number of checks."""
        steps = max(1, int(round(seconds / self.dt)))
        return -(-steps // self.check) * self.check

    def _place(self, hand: np.ndarray, travel: float = 0.0) -> None:
        """The reset state at world-from-hand ``hand``, each finger ``travel`` metres
        closed from fully open."""
        m, d, s = self.model, self.data, self.scene
        self.mj.mj_resetData(m, d)
        d.qpos[s.object_qpos:s.object_qpos + 7] = (*s.center_of_mass, 1, 0, 0, 0)
        q = quat_wxyz(hand[:3, :3])
        d.qpos[s.hand_qpos:s.hand_qpos + 3] = hand[:3, 3]
        d.qpos[s.hand_qpos + 3:s.hand_qpos + 7] = q
        d.qpos[s.finger_qpos] = travel
        d.mocap_pos[0] = hand[:3, 3]
        d.mocap_quat[0] = q
        d.ctrl[:] = self.model.actuator_ctrlrange[:, 1]  # fully closed: push to the limit
        self.mj.mj_forward(m, d)

    def touch_travel(self, hand: np.ndarray) -> float:
        """How far (m) the fingers close from fully open before the first of them
        touches the object at rest, the gripper at world-from-hand ``hand``: the pose's
        closure on the convex parts the trial collides with (``stroke`` when neither
        touches anything); 0 when a finger overlaps the object fully open.

        Conservative advancement of each finger geom against each convex part along its
        closing axis ``u``: with ``d`` the distance between the two and ``n`` the unit
        vector between their nearest points, the finger cannot touch that part before it
        has moved ``d / (u . n)`` (the part lies beyond the plane through its nearest
        point normal to ``n``), so it moves by that until within ``TOUCH_TOLERANCE``;
        ``u . n <= 0``: the part is not in the finger's way. Pairs farther apart than the
        best travel so far are skipped (the distance bounds the travel from below).
        Always a lower bound of the true travel (after ``TOUCH_ITERATIONS`` steps of one
        pair, the travel reached).
        """
        mj, m, d, s = self.mj, self.model, self.data, self.scene
        # Only the geoms' poses matter: positions and kinematics (no mj_forward).
        d.qpos[:] = m.qpos0
        d.qpos[s.object_qpos:s.object_qpos + 7] = (*s.center_of_mass, 1, 0, 0, 0)
        d.qpos[s.hand_qpos:s.hand_qpos + 3] = hand[:3, 3]
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, np.ascontiguousarray(hand[:3, :3], dtype=np.float64).ravel())
        d.qpos[s.hand_qpos + 3:s.hand_qpos + 7] = quat
        mj.mj_kinematics(m, d)
        fromto = np.empty(6)
        pairs = []
        for adr, joint, geoms in zip(s.finger_qpos, self._finger_joints, self._finger_geoms,
                                     strict=True):
            u = d.xaxis[joint].copy()  # world closing direction (positive travel closes)
            pairs += [(mj.mj_geomDistance(m, d, int(g), int(p), self.stroke, None),
                       int(adr), u, int(g), int(p)) for g in geoms for p in s.object_geoms]
        best = self.stroke
        for dist, adr, u, g, p in sorted(pairs, key=lambda row: row[0]):
            if dist >= best:
                break
            at = 0.0
            for _ in range(TOUCH_ITERATIONS):
                d.qpos[adr] = at
                mj.mj_kinematics(m, d)
                dist = mj.mj_geomDistance(m, d, g, p, self.stroke, fromto)
                if dist <= TOUCH_TOLERANCE:
                    break
                approach = float(u @ (fromto[3:] - fromto[:3])) / dist
                if approach <= 1e-9:  # not in the finger's way
                    at = best
                    break
                at = min(at + dist / approach, best)
                if at >= best:
                    break
            best = min(best, at)
            d.qpos[adr] = 0.0
        return max(best, 0.0)

    def closing(self, hand: np.ndarray) -> tuple[float, int]:
        """Where the fingers start (travel from fully open, m) and the most steps they
        close for, for the grasp at world-from-hand ``hand``.

        ``start="contact"`` (the default): :data:`START_CLEARANCE` before the first
        finger touches (:meth:`touch_travel`); ``start="open"``: fully open. Either way
        at most what is left of the stroke at the closing speed plus
        :data:`CLOSE_SETTLE` (whole checks); with ``"contact"`` closing ends earlier,
        at the first check where the grasp is at rest (:meth:`at_rest`).
        """
        if self.start == "open":
            return 0.0, self.close_steps
        begin = max(0.0, self.touch_travel(hand) - START_CLEARANCE)
        return begin, self._round_up((self.stroke - begin) / CLOSING_SPEED + CLOSE_SETTLE)

    def at_rest(self, qvel: np.ndarray, hand: bool = False) -> np.ndarray:
        """Whether grasps with joint velocities ``qvel`` (..., nv) are at rest: both
        fingers slower than :data:`REST_SPEED` and the object's centre of mass too, and
        the object turning slower than :data:`REST_SPIN`; with ``hand``, the hand too
        (``start="open"``: never, the trials before issue 23 ran every step)."""
        qvel = np.asarray(qvel)
        if self.start == "open":
            return np.zeros(qvel.shape[:-1], dtype=bool)
        rest = (np.abs(qvel[..., self._finger_dofs]) < REST_SPEED).all(axis=-1)
        for o in (self._object_dof, self._hand_dof) if hand else (self._object_dof,):
            rest &= ((np.linalg.norm(qvel[..., o:o + 3], axis=-1) < REST_SPEED)
                     & (np.linalg.norm(qvel[..., o + 3:o + 6], axis=-1) < REST_SPIN))
        return rest

    def rests_from(self, k: int, tail: int | None) -> bool:
        """Whether step ``k`` (1-based) of a segment whose controls stop changing after
        step ``tail`` (:func:`still_tail`) is a check where a trial at rest may end the
        segment: one check interval into that last stillness."""
        return tail is not None and k >= tail + self.check

    def _relative(self) -> tuple[np.ndarray, np.ndarray]:
        """Object centre of mass (3,) and rotation (3, 3) in the hand frame."""
        d, s = self.data, self.scene
        rh = d.xmat[s.hand_body].reshape(3, 3)
        ro = d.xmat[s.object_body].reshape(3, 3)
        p = rh.T @ (d.xipos[s.object_body] - d.xpos[s.hand_body])
        return p, rh.T @ ro

    def start_overlap(self) -> bool:
        """Whether a gripper geom lies deeper than :data:`START_OVERLAP` inside the object
        in the data's current contacts (after ``mj_forward`` or ``mj_collision`` at a
        trial's start): the pose collides before the fingers close (the open fingers or
        the palm in the object), and MuJoCo would push the two apart, not grasp."""
        d = self.data
        n = d.ncon
        return bool(n and (d.contact.dist[:n] < -START_OVERLAP).any())

    def _contacts(self) -> np.ndarray:
        d = self.data
        n = d.ncon
        counts = np.zeros(2, dtype=np.int64)
        if n == 0:
            return counts
        r1 = self._geom_role[d.contact.geom1[:n]]
        r2 = self._geom_role[d.contact.geom2[:n]]
        finger = np.where(r1 == 0, r2, np.where(r2 == 0, r1, 3))  # the object's partner
        counts[:] = np.bincount(finger, minlength=4)[1:3]
        return counts

    def _pose(self, body: int) -> np.ndarray:
        t = np.eye(4)
        t[:3, :3] = self.data.xmat[body].reshape(3, 3)
        t[:3, 3] = self.data.xpos[body]
        return t

    def _record(self, trajectory: Trajectory | None) -> None:
        if trajectory is None:
            return
        d, s = self.data, self.scene
        trajectory.times.append(float(d.time))
        # The body's frame is at the centre of mass: back to the object's own frame.
        pose = self._pose(s.object_body)
        pose[:3, 3] -= pose[:3, :3] @ s.center_of_mass
        trajectory.object_poses.append(pose)
        trajectory.hand_poses.append(self._pose(s.hand_body))
        q = d.qpos[s.finger_qpos]
        trajectory.opening.append(float(s.open_width - q.sum()))

    # -------------------------------------------------------------- one trial
    def run(self, hand: np.ndarray,
            trajectory: Trajectory | None = None) -> tuple[bool, float, float, float,
                                                           np.ndarray]:
        """Simulate one grasp; ``hand`` (4, 4) world-from-hand. Returns held, drift,
        rotation, time of loss, contacts (2,)."""
        m, d, s = self.model, self.data, self.scene
        mj = self.mj
        begin, close_steps = self.closing(hand)
        self._place(hand, begin)
        self._record(trajectory)
        if self.start_overlap():  # the gripper starts inside the object: lost at once
            return False, np.nan, np.nan, float(d.time), self._contacts()
        for _ in range(0, close_steps, self.check):
            mj.mj_step(m, d, nstep=self.check)
            self._record(trajectory)
            if self.at_rest(d.qvel):
                break
        contacts = self._contacts()
        if (contacts == 0).any():  # a finger closed on nothing
            return False, np.nan, np.nan, float(d.time), contacts
        p_ref, r_ref = self._relative()
        closed = _snapshot(d)
        hand_pos = d.mocap_pos[0].copy()
        hand_rot = hand[:3, :3]
        centre = hand_pos + hand_rot @ self.tcp
        weight = self.weight
        elapsed = float(d.time)
        worst_drift, worst_rot, loss = 0.0, 0.0, np.nan
        pr = self.protocol
        for index, seg in enumerate(pr.segments):
            if index:
                _restore(d, closed)
                mj.mj_forward(m, d)
            # Mocap path of the segment: rotate about the grasp centre, then translate.
            rots = hand_rot @ _rotvecs_to_matrices(seg.rotation) @ hand_rot.T
            shift = seg.translation @ hand_rot.T if seg.hand_frame else seg.translation
            positions = centre + shift - np.einsum("sij,j->si", rots, hand_rot @ self.tcp)
            quats = quat_wxyz(rots @ hand_rot)
            loads = seg.load * weight
            xfrc = d.xfrc_applied[s.object_body]
            lost_here = False
            tail = self.tails[index]
            for step in range(len(seg)):
                d.mocap_pos[0] = positions[step]
                d.mocap_quat[0] = quats[step]
                xfrc[:3] = loads[step]
                mj.mj_step(m, d)
                if (step + 1) % self.check == 0 or step == len(seg) - 1:
                    self._record(trajectory)
                    p, r = self._relative()
                    drift = float(np.linalg.norm(p - p_ref))
                    angle = _angle(r_ref.T @ r)
                    if drift > pr.max_drift or angle > pr.max_rotation:
                        worst_drift = max(worst_drift, drift)
                        worst_rot = max(worst_rot, angle)
                        loss = elapsed + (step + 1) * self.dt if np.isnan(loss) else loss
                        lost_here = True
                        break
                    if self.rests_from(step + 1, tail) and self.at_rest(d.qvel, hand=True):
                        break  # at rest after the last motion: the rest changes nothing
            if not lost_here:
                p, r = self._relative()
                worst_drift = max(worst_drift, float(np.linalg.norm(p - p_ref)))
                worst_rot = max(worst_rot, _angle(r_ref.T @ r))
                if index < len(pr.segments) - 1 and (self._contacts() == 0).any():
                    # a finger off the object at a segment's end (a push along the closing
                    # axis that opened the jaws): lost there, as at the last segment's end
                    loss = elapsed + len(seg) * self.dt
                    lost_here = True
            elapsed += len(seg) * self.dt
            xfrc[:] = 0.0
            if lost_here:
                break
        contacts = self._contacts()
        held = bool(np.isnan(loss) and (contacts > 0).all())
        if not held and np.isnan(loss):
            loss = elapsed
        return held, worst_drift, worst_rot, loss, contacts


def still_tail(seg: Any) -> int | None:
    """The number of steps of segment ``seg`` before its controls (hand path and load)
    stop changing: every later step repeats its last; None when that is the whole
    segment (no motion before the stillness: six-directions' constant loads) or only
    its last step."""
    rows = np.concatenate([seg.translation, seg.rotation, seg.load], axis=1)
    same = (rows == rows[-1]).all(axis=1)
    changed = np.flatnonzero(~same)
    tail = int(changed[-1]) + 1 if len(changed) else 0
    return tail if 0 < tail < len(rows) - 1 else None


def _angle(r: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0)))


def _snapshot(d: Any) -> dict[str, np.ndarray | float]:
    return {"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "act": d.act.copy(),
            "ctrl": d.ctrl.copy(), "mocap_pos": d.mocap_pos.copy(),
            "mocap_quat": d.mocap_quat.copy(), "qacc_warmstart": d.qacc_warmstart.copy(),
            "time": float(d.time)}


def _restore(d: Any, snap: dict[str, Any]) -> None:
    for key in ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat", "qacc_warmstart"):
        getattr(d, key)[:] = snap[key]
    d.time = snap["time"]
    d.xfrc_applied[:] = 0.0


def _check_inputs(obj: Any, gripper: Any, grasps: Any, protocol: str, friction: float,
                  mass: float, force_limit: float, pose_noise: Any,
                  options: SimOptions | None) -> tuple[np.ndarray, tuple[float, float],
                                                       SimOptions]:
    if not isinstance(obj, GraspObject):
        raise ValueError(f"obj must be a GraspObject (meshgrasp.load_object), got "
                         f"{type(obj).__name__}")
    if not isinstance(gripper, ParallelJawGripper):
        raise ValueError(f"gripper must be a ParallelJawGripper, got {type(gripper).__name__}")
    if isinstance(grasps, Grasps):  # rigid poses and openings, named by pose index
        poses = check_poses(grasps.poses, "grasps.poses")
        check_widths(grasps.widths, len(poses), "grasps.widths", gripper.max_width)
    else:
        poses = check_poses(grasps, "grasps")
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    check_positive("friction", friction)
    check_positive("mass", mass, unit="kg")
    check_positive("force_limit", force_limit, unit="N")
    try:
        noise = (float(pose_noise[0]), float(pose_noise[1]))
    except (TypeError, IndexError, ValueError):
        raise ValueError("pose_noise must be (translation std in metres, rotation std in "
                         f"radians), got {pose_noise!r}") from None
    if not all(np.isfinite(noise)) or min(noise) < 0:
        raise ValueError(f"pose_noise must be finite and >= 0, got {pose_noise!r}")
    if options is None:
        options = SimOptions()
    elif not isinstance(options, SimOptions):
        raise ValueError(f"options must be a SimOptions, got {type(options).__name__}")
    return poses, noise, options


def simulate_grasps(obj: GraspObject, gripper: ParallelJawGripper,
                    grasps: Grasps | np.ndarray, *, protocol: str = "shake",
                    friction: float = 0.5, mass: float | None = None,
                    force_limit: float | None = None,
                    pose_noise: tuple[float, float] = POSE_NOISE,
                    rng: int | np.random.Generator | None = None,
                    options: SimOptions | None = None,
                    progress: Callable[[int], None] | None = None,
                    decompose: bool = True, decompose_options: dict[str, Any] | None = None,
                    cache_dir: Any = None, threads: int = 1) -> PhysicsResults:
    """Simulate each grasp in MuJoCo and report whether the object stays in the hand.

    Parameters
    ----------
    obj : GraspObject
        The object; its collision geometry is :func:`simulation_object`'s (convex parts
        of a non-convex mesh).
    gripper : ParallelJawGripper
        The gripper (its collision boxes at full opening; mesh grippers use their
        bounding boxes).
    grasps : Grasps or (n, 4, 4) float64
        Grasp poses, object-from-gripper (the frame of ``Grasps.poses``).
    protocol : {"shake", "tug", "six-directions", "acronym"}
        What happens after closing (:mod:`meshgrasp.physics.protocols`).
    friction : float
        Coulomb friction coefficient between the fingers (and palm) and the object, > 0.
    mass : float, kg, optional
        The object's mass (default :func:`object_mass`: the description file's, else
        :data:`MASS`); its inertia is the file's scaled to it, else the mesh's at the
        density that gives it (:func:`meshgrasp.physics.scene.mass_properties`).
    force_limit : float, N, optional
        Squeezing force of each finger; default the gripper's ``force_limit`` (its
        description's), else 70 N, the Franka hand's continuous force.
    pose_noise : (float, float)
        Standard deviations of the per-axis translation (metres) and rotation (radians)
        added to each pose, drawn from ``rng``.
    rng : int, numpy.random.Generator or None
        Seed or generator of the pose noise; the same seed gives the same results.
    options : SimOptions, optional
        Time step, solver and contact settings (defaults: :class:`SimOptions`).
    progress : callable, optional
        Called with the number of grasps finished after each grasp.
    decompose, decompose_options, cache_dir
        How a non-convex object gets its convex parts (:func:`simulation_object`):
        by default its own decomposition, else CoACD's (cached); ``decompose=False``
        simulates the convex hull, with a warning.
    threads : int
        Threads ``mujoco.rollout`` runs the trials on (default 1); the results are the
        same on any number, the wall time shorter where the cores are free (the CPU time
        is not).

    Returns
    -------
    PhysicsResults

    Notes
    -----
    One scene is compiled per call and every grasp is a state of it; the trials are rolled
    out ``physics_batch.BATCH`` at a time by ``mujoco.rollout`` and each stops once its
    outcome is settled (:mod:`meshgrasp.physics.batch`); a MuJoCo without
    ``mujoco.rollout`` steps them one by one from Python, with the same labels.

    Raises
    ------
    ValueError
        Bad parameters, an object without convex parts of positive volume, or one CoACD
        cannot decompose (:class:`meshgrasp.mesh.convex_parts.DecompositionError`).
    ImportError
        When ``mujoco`` is not installed (``pip install 'meshgrasp[physics]'``).

    Examples
    --------
    A 4 x 6 x 10 cm box gripped from above across its 4 cm sides, 3 cm below its top,
    survives the shake (needs ``meshgrasp[physics]``):

    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object
    >>> from meshgrasp.gripper.parallel_jaw import base_poses
    >>> from meshgrasp.physics.simulate import simulate_grasps
    >>> box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> gripper = ParallelJawGripper()
    >>> tcp = np.eye(4)
    >>> tcp[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach along -z, close along x
    >>> tcp[2, 3] = 0.02
    >>> result = simulate_grasps(box, gripper, base_poses(tcp, gripper.tcp_offset), rng=0)
    >>> result.held, result.protocol
    (array([ True]), 'shake')
    """
    force_limit = gripper_force(gripper, force_limit)
    return _simulate_grasps(obj, gripper, grasps, protocol=protocol, friction=friction,
                            mass=object_mass(obj, mass), force_limit=force_limit,
                            pose_noise=pose_noise, rng=rng, options=options, progress=progress,
                            decompose=decompose, decompose_options=decompose_options,
                            cache_dir=cache_dir, fast=True, threads=threads)


def _simulate_grasps(obj: GraspObject, gripper: ParallelJawGripper,
                     grasps: Grasps | np.ndarray, *, protocol: str, friction: float,
                     mass: float, force_limit: float, pose_noise: tuple[float, float],
                     rng: int | np.random.Generator | None, options: SimOptions | None,
                     progress: Callable[[int], None] | None, decompose: bool,
                     decompose_options: dict[str, Any] | None, cache_dir: Any,
                     fast: bool, threads: int = 1) -> PhysicsResults:
    """:func:`simulate_grasps` with a choice of path: ``fast`` rolls the trials out in
    batches (:mod:`meshgrasp.physics.batch`, when the installed MuJoCo has
    ``mujoco.rollout``), else each trial is stepped from Python (the plain loop, which
    ``benchmarks/physics.py`` keeps as the reference of the fast path's labels)."""
    poses, noise, options = _check_inputs(obj, gripper, grasps, protocol, friction, mass,
                                          force_limit, pose_noise, options)
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise ValueError(f"threads must be an int >= 1, got {threads!r}")
    generator = check_rng("rng", rng)
    obj = simulation_object(obj, decompose=decompose, decompose_options=decompose_options,
                            cache_dir=cache_dir)
    trial = make_trial(obj, gripper, protocol=protocol, friction=friction, mass=mass,
                       force_limit=force_limit, options=options)
    n = len(poses)
    noisy = _noisy_poses(poses, noise, generator) if n and max(noise) > 0 else poses
    if fast and n and physics_batch.available():
        held, drift, rotation, loss, contacts = physics_batch.run_batched(
            trial, noisy, progress, threads=int(threads))
        return PhysicsResults(held=held, drift=drift, rotation=rotation, time_of_loss=loss,
                              contacts=contacts, protocol=protocol)
    held = np.zeros(n, dtype=bool)
    drift = np.full(n, np.nan)
    rotation = np.full(n, np.nan)
    loss = np.full(n, np.nan)
    contacts = np.zeros((n, 2), dtype=np.int64)
    for i in range(n):
        held[i], drift[i], rotation[i], loss[i], contacts[i] = trial.run(noisy[i])
        if progress is not None:
            progress(i + 1)
    return PhysicsResults(held=held, drift=drift, rotation=rotation, time_of_loss=loss,
                          contacts=contacts, protocol=protocol)


def hull_fill(obj: GraspObject) -> float | None:
    """The fraction of its convex hull that the object fills: mesh volume / hull volume.

    Returns
    -------
    float or None
        In (0, 1] (1 for a convex mesh); None when the mesh encloses no volume (open) or
        its hull is flat.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.physics.simulate import hull_fill
    >>> round(hull_fill(load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))), 6)
    1.0
    >>> ring = trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.03, sections=16)
    >>> round(hull_fill(load_object(ring)), 3)  # (3^2 - 2^2) / 3^2
    0.556
    """
    if not (obj.watertight and obj.mesh.volume > 0):
        return None
    hull = _hull(obj)
    if hull is None:
        return None
    return float(min(obj.mesh.volume / hull.volume, 1.0))


def _hull(obj: GraspObject) -> Any:
    """The object's convex hull (None when it is flat)."""
    if obj.decomposition is None:
        return obj.parts[0] if obj.parts else None  # the parts are the hull
    from meshgrasp.mesh.objects import hull_parts

    parts = hull_parts(obj.mesh)
    return parts[0] if parts else None


def simulation_object(obj: GraspObject, *, decompose: bool = True,
                      decompose_options: dict[str, Any] | None = None,
                      cache_dir: Any = None) -> GraspObject:
    """The object as a trial collides with it: convex parts whenever the mesh is not convex.

    Every path that simulates (:func:`simulate_grasps`, :func:`replay_grasp`,
    ``meshgrasp simulate``, ``generate --physics``, ``view --replay``) goes through here,
    so one object gets the same collision geometry, and the same labels, whichever path.

    Parameters
    ----------
    obj : GraspObject
    decompose : bool
        True (default): an object decomposed at load (``load_object(decompose=True)``)
        keeps its parts; a convex one (closed, filling its hull: :data:`CONVEX_FILL`)
        collides as itself (its hull); a flat one is left as it is (it has no parts, and
        the scene refuses it); any other (concave, or open) is decomposed with
        CoACD (:func:`meshgrasp.mesh.convex_parts.decompose`, cached on disk, so the second path
        to ask for the same object reads the parts back). False: the convex hull, with a
        warning that names the fraction of the hull the mesh fills
        (:func:`hull_fill`) when it is not convex.
    decompose_options : dict, optional
        Keyword arguments of :func:`meshgrasp.mesh.convex_parts.decompose` for an object not
        decomposed yet (grasp files pass the options they were generated with).
    cache_dir : path-like, False or None
        The decomposition cache (:func:`meshgrasp.mesh.convex_parts.decompose`).

    Returns
    -------
    GraspObject
        ``obj`` itself, or a copy whose ``decomposition`` is set (or cleared, for the hull).

    Raises
    ------
    ValueError
        When CoACD cannot decompose the mesh (the message suggests the hull instead).

    Examples
    --------
    A box is convex: it collides as itself, and nothing is decomposed.

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.physics.simulate import simulation_object
    >>> box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> simulation_object(box) is box
    True
    """
    if not isinstance(decompose, bool | np.bool_):
        raise ValueError(f"decompose must be True or False, got {decompose!r}")
    if decompose_options is not None and not isinstance(decompose_options, dict):
        raise ValueError("decompose_options must be a dict of keyword arguments, got "
                         f"{type(decompose_options).__name__}")
    fill = hull_fill(obj)
    convex = fill is not None and fill >= CONVEX_FILL
    if not decompose:
        if not convex:
            filled = (f"fills {100 * fill:.0f}% of its convex hull" if fill is not None
                      else "is open, so how much of its convex hull it fills is unknown")
            logger.warning("object %s %s and is simulated as that hull (decompose=False, "
                           "--hull): grasps into its cavities start inside the hull and "
                           "fail; leave decomposition on to simulate its convex parts",
                           obj.name, filled)
        return obj if obj.decomposition is None else dataclasses.replace(
            obj, decomposition=None)
    if obj.decomposition is not None or convex or _hull(obj) is None:
        return obj  # a flat mesh has no parts to make: the scene refuses it by name
    from meshgrasp.mesh.convex_parts import decompose as run_decompose

    try:
        parts = run_decompose(obj.mesh, cache_dir=cache_dir, **(decompose_options or {}))
    except ValueError as exc:
        raise ValueError(f"object {obj.name}: {exc}; to simulate its convex hull instead, "
                         "pass decompose=False (--hull)") from exc
    logger.info("object %s: simulated as %d convex parts (CoACD)", obj.name, len(parts))
    return dataclasses.replace(obj, decomposition=tuple(parts))


def make_trial(obj: GraspObject, gripper: ParallelJawGripper, *, protocol: str,
               friction: float, mass: float, force_limit: float,
               options: SimOptions) -> _Trial:
    """The compiled scene and protocol of ``obj`` (inputs already validated)."""
    scene = build_scene(obj, gripper, friction=friction, mass=mass, force_limit=force_limit,
                        options=options)
    stroke = (gripper.max_width - gripper.min_width) / 2
    return _Trial(scene, make_protocol(protocol, options.timestep), _tcp_offset(gripper),
                  stroke, options.start)


def object_mass(obj: Any, mass: float | None = None) -> float:
    """The mass a trial gives ``obj``, kg: ``mass`` when given, else the mass its
    description file states (:attr:`meshgrasp.GraspObject.mass`), else :data:`MASS`.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.physics.simulate import object_mass
    >>> object_mass(load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1))))
    0.2
    """
    if mass is not None:
        return mass
    stated = getattr(obj, "mass", None)
    return MASS if stated is None else float(stated)


def gripper_force(gripper: Any, force_limit: float | None) -> float:
    """The squeezing force of a trial, N: ``force_limit`` when given, else the gripper's
    own (its description's ``force_limit``), else :data:`FORCE_LIMIT`."""
    if force_limit is not None:
        return force_limit
    own = getattr(gripper, "force_limit", None)
    return FORCE_LIMIT if own is None else float(own)


def replay_grasp(obj: GraspObject, gripper: ParallelJawGripper, pose: np.ndarray, *,
                 protocol: str = "shake", friction: float = 0.5,
                 mass: float | None = None, force_limit: float | None = None,
                 options: SimOptions | None = None, decompose: bool = True,
                 decompose_options: dict[str, Any] | None = None,
                 cache_dir: Any = None) -> tuple[PhysicsResults, Trajectory]:
    """Simulate one grasp at its exact pose (no noise) and record the trial.

    The parameters are :func:`simulate_grasps`'s (the same collision geometry:
    :func:`simulation_object`). Returns the one-row result and the :class:`Trajectory`
    (a frame every ``CHECK_INTERVAL`` seconds), e.g. for
    :func:`meshgrasp.viz.physics_replay.log_trial`.
    """
    mass = object_mass(obj, mass)
    force_limit = gripper_force(gripper, force_limit)
    poses, _, options = _check_inputs(obj, gripper, pose, protocol, friction, mass,
                                      force_limit, (0.0, 0.0), options)
    if len(poses) != 1:
        raise ValueError(f"pose must be one (4, 4) pose, got shape {poses.shape}")
    obj = simulation_object(obj, decompose=decompose, decompose_options=decompose_options,
                            cache_dir=cache_dir)
    trial = make_trial(obj, gripper, protocol=protocol, friction=friction, mass=mass,
                       force_limit=force_limit, options=options)
    trajectory = Trajectory()
    held, drift, rot, loss, contacts = trial.run(poses[0], trajectory)
    result = PhysicsResults(held=np.array([held]), drift=np.array([drift]),
                            rotation=np.array([rot]), time_of_loss=np.array([loss]),
                            contacts=contacts[None], protocol=protocol)
    return result, trajectory
