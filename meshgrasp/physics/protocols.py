"""Trial protocols of the physics check: what happens after the fingers close.

Every protocol starts the same way: the gripper is placed at the grasp pose, its fingers
2 mm outside the first touch (``SimOptions.start``; fully open with ``"open"``), with
the object floating (no gravity, no table), and its fingers close with the force limit
(:mod:`meshgrasp.physics.scene`) until the grasp is at rest. The object's pose in the
hand frame right after closing is the reference; a protocol then moves the hand (a mocap
path) and loads the object (an external force at its centre of mass, in multiples of its
weight ``m g``), in one or several *segments* (each segment restarts from the closed
state).

A grasp is **held** when, at the end of every segment, both fingers touch the object and
the object's centre of mass moved less than ``max_drift`` and it turned less than
``max_rotation`` relative to the hand since the reference. The time of loss is the first
moment either limit was passed (or closing ended, when the fingers closed on nothing).

Protocols
---------
``shake``
    After ACRONYM (Eppner, Mousavian, Fox, ICRA 2021, Sec. III-B): gravity acts on the
    object once the gripper has closed; the gripper lifts it and performs a shaking
    motion; success means the object is still in the gripper. Our schedule: weight along
    the object frame's ``-z``; lift 5 cm up (``+z``) in 0.25 s; then six shakes of 0.25 s
    each (two smooth cycles at 8 Hz): translations of 5 mm amplitude along x, y, z and
    rotations of 0.1 rad about the hand's x, y, z axes through the grasp centre (peak
    accelerations about 12.6 m/s^2 = 1.3 g); then 0.1 s still. Thresholds 2 cm, 15 deg.
``tug``
    After GraspDataGen (NVIDIA, 2025: the gripper closes, then tugs the object in several
    directions): no gravity; the hand jerks out and back by 2 cm along its own +-x, +-y,
    +-z in turn (0.15 s each, peak acceleration 17.5 m/s^2 = 1.8 g), then 0.1 s still.
    Thresholds 2 cm, 15 deg.
``six-directions``
    DexGraspBench (Chen et al., BODex, ICRA 2025; ``fc_mocap`` evaluation): with the hand
    fixed and no gravity, a force of ``k m g`` (k = 1; DexGraspBench uses 10 m, in N) is
    applied to the object along each of +-x, +-y, +-z of the object frame in turn, each
    trial starting again from the closed grasp; 0.5 s each (DexGraspBench waits 2 s: a
    held object settles within 0.2 s). Thresholds DexGraspBench's: 5 cm, 15 deg.
``acronym``
    ACRONYM's FleX evaluation as its paper describes it (Eppner, Mousavian, Fox, ICRA
    2021, Sec. III-B), each choice from there except the numbers it does not give: the
    gripper floats free of any arm and is moved as a position-controlled body; the
    fingers close at a limited speed until they press with the force limit or close fully
    (the scene's closing, :mod:`meshgrasp.physics.scene`); no gravity and no lift (a
    free-floating object is shaken instead); the shake is a motion up and down along the
    approach direction, then a rotation about an axis parallel to the fingers' prismatic
    joints (the hand's ``x``, through the grasp centre); success is the object still in
    contact with both fingers at the end, with no drift or rotation threshold. Its mass
    and friction are the object's own where the caller has them (ACRONYM's files store
    ``object/mass`` at ``object/density`` 150 kg/m^3 and ``object/friction`` 1.0:
    ``benchmarks/physics_flex.py`` and ``meshgrasp simulate`` on those files pass them).
    Our numbers (ACRONYM publishes none): amplitudes of 1 cm along the approach and 0.25
    rad about the closing axis, each two smooth cycles in 0.5 s (4 Hz under a ``sin^2``
    envelope: peaks 8.7 mm and 0.22 rad, 6.6 m/s^2 and 166 rad/s^2), then 0.1 s still;
    1.1 s after closing.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["MAX_TRIALS", "PROTOCOLS", "Protocol", "Segment", "acronym", "make_protocol",
           "shake", "six_directions", "tug"]

PROTOCOLS = ("shake", "tug", "six-directions", "acronym")
#: Most trials per grasp (``simulate --trials``, ``generate --physics-trials``): each is a
#: full simulation of every grasp.
MAX_TRIALS = 100


@dataclasses.dataclass(frozen=True)
class Segment:
    """One stretch of a protocol, sampled at the time step.

    Attributes
    ----------
    translation : (s, 3) float64, metres
        Hand displacement at each step, added to its closed-grasp position: in the world
        frame, or in the hand's closed-grasp frame when ``hand_frame``.
    rotation : (s, 3) float64, radians
        Hand rotation at each step (rotation vector, hand frame at the closed grasp) about
        the grasp centre.
    load : (s, 3) float64, multiples of the object's weight m g
        External force on the object's centre of mass, world frame.
    hand_frame : bool
        Whether ``translation`` is given in the hand frame.
    """

    translation: np.ndarray
    rotation: np.ndarray
    load: np.ndarray
    hand_frame: bool = False

    def __len__(self) -> int:
        return len(self.translation)


@dataclasses.dataclass(frozen=True)
class Protocol:
    """A protocol's segments and its success thresholds.

    Attributes
    ----------
    name : str
    segments : tuple of Segment
    max_drift : float, metres
    max_rotation : float, radians
    """

    name: str
    segments: tuple[Segment, ...]
    max_drift: float
    max_rotation: float


def _steps(duration: float, dt: float) -> np.ndarray:
    """Times (s,) of the steps of a stretch of ``duration`` seconds (at least one step)."""
    n = max(1, int(round(duration / dt)))
    return (np.arange(n) + 1) * dt


def _shake_wave(t: np.ndarray, period: float, cycles: int) -> np.ndarray:
    """``sin(2 pi f t) sin^2(pi t / T)``: zero displacement and velocity at both ends."""
    return np.sin(2 * np.pi * cycles * t / period) * np.sin(np.pi * t / period) ** 2


def _stack(parts: list[tuple[np.ndarray, ...]], hand_frame: bool = False) -> Segment:
    translation, rotation, load = (np.concatenate([p[i] for p in parts]) for i in range(3))
    return Segment(translation, rotation, load, hand_frame=hand_frame)


def _still(n: int, start: np.ndarray, load: np.ndarray) -> tuple[np.ndarray, ...]:
    return np.tile(start, (n, 1)), np.zeros((n, 3)), np.tile(load, (n, 1))


def shake(dt: float) -> Protocol:
    """ACRONYM-style close, lift and shake (see the module docstring)."""
    down = np.array([0.0, 0.0, -1.0])
    parts: list[tuple[np.ndarray, ...]] = []
    t = _steps(0.25, dt)
    s = t / 0.25
    lift = 0.05 * (s - np.sin(2 * np.pi * s) / (2 * np.pi))  # zero velocity at both ends
    parts.append((np.outer(lift, [0, 0, 1.0]), np.zeros((len(t), 3)), np.tile(down, (len(t), 1))))
    top = np.array([0.0, 0.0, 0.05])
    t = _steps(0.25, dt)
    wave = _shake_wave(t, 0.25, 2)
    for axis in np.eye(3):
        parts.append((top + np.outer(0.005 * wave, axis), np.zeros((len(t), 3)),
                      np.tile(down, (len(t), 1))))
    for axis in np.eye(3):
        parts.append((np.tile(top, (len(t), 1)), np.outer(0.1 * wave, axis),
                      np.tile(down, (len(t), 1))))
    parts.append(_still(len(_steps(0.1, dt)), top, down))
    return Protocol("shake", (_stack(parts),), max_drift=0.02, max_rotation=np.radians(15))


def tug(dt: float) -> Protocol:
    """GraspDataGen-style tugs along the hand's axes (see the module docstring)."""
    t = _steps(0.15, dt)
    bump = 0.02 * np.sin(np.pi * t / 0.15) ** 2
    zero = np.zeros(3)
    parts: list[tuple[np.ndarray, ...]] = []
    for axis in np.eye(3):
        for sign in (1.0, -1.0):
            parts.append((np.outer(sign * bump, axis), np.zeros((len(t), 3)),
                          np.zeros((len(t), 3))))
    parts.append(_still(len(_steps(0.1, dt)), zero, zero))
    return Protocol("tug", (_stack(parts, hand_frame=True),), max_drift=0.02,
                    max_rotation=np.radians(15))


def six_directions(dt: float, k: float = 1.0) -> Protocol:
    """DexGraspBench's six disturbance trials (see the module docstring)."""
    n = len(_steps(0.5, dt))
    segments = []
    for axis in np.eye(3):
        for sign in (-1.0, 1.0):
            segments.append(Segment(np.zeros((n, 3)), np.zeros((n, 3)),
                                    np.tile(sign * k * axis, (n, 1))))
    return Protocol("six-directions", tuple(segments), max_drift=0.05,
                    max_rotation=np.radians(15))


def acronym(dt: float) -> Protocol:
    """ACRONYM's shake of a floating object, held if both fingers touch it at the end
    (see the module docstring)."""
    t = _steps(0.5, dt)
    wave = _shake_wave(t, 0.5, 2)
    n = len(t)
    zero = np.zeros((n, 3))
    parts: list[tuple[np.ndarray, ...]] = [
        (np.outer(0.01 * wave, [0.0, 0.0, 1.0]), zero, zero),  # along the approach
        (zero, np.outer(0.25 * wave, [1.0, 0.0, 0.0]), zero)]  # about the closing axis
    parts.append(_still(len(_steps(0.1, dt)), np.zeros(3), np.zeros(3)))
    return Protocol("acronym", (_stack(parts, hand_frame=True),), max_drift=np.inf,
                    max_rotation=np.inf)


def make_protocol(name: str, dt: float) -> Protocol:
    """The protocol called ``name`` sampled at time step ``dt`` (seconds).

    Examples
    --------
    >>> from meshgrasp.physics.protocols import make_protocol
    >>> shake = make_protocol("shake", 0.002)
    >>> shake.name, len(shake.segments), shake.segments[0].translation.shape
    ('shake', 1, (925, 3))
    >>> len(make_protocol("six-directions", 0.002).segments)
    6
    """
    if name == "shake":
        return shake(dt)
    if name == "tug":
        return tug(dt)
    if name == "six-directions":
        return six_directions(dt)
    if name == "acronym":
        return acronym(dt)
    raise ValueError(f"protocol must be one of {PROTOCOLS}, got {name!r}")
