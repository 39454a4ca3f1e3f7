"""Many grasp trials per call: the batched path of :func:`~meshgrasp.physics.simulate_grasps`.

One compiled scene per object serves all its grasps; a grasp is only a state (the hand's
free-joint and mocap pose, the object at the origin, the fingers at their start:
:meth:`meshgrasp.physics.simulate._Trial.closing`). The trials of a
batch are rolled out together by ``mujoco.rollout`` (MuJoCo's C loop: no Python work per
time step), in *chunks* of simulated time; after each chunk the object's pose relative to
the hand is read from the returned states, and a trial whose outcome is settled (the
fingers closed on nothing, or the object passed a threshold, or it is at rest after the
protocol's last motion) is not rolled out further; the closing and the last stillness are
rolled out a check at a time, so that a trial at rest stops there.

It reproduces the plain loop of :class:`meshgrasp.physics.simulate._Trial` step for step: the same
controls before every step, the same checks every ``CHECK_INTERVAL`` seconds and at the
end of each segment, read from the state before the step as the loop reads MuJoCo's
positions after ``mj_step``. The one difference is the solver's warm start, which
``mujoco.rollout`` does not return: each chunk starts from a cold one, so the contact
forces of its first step are solved afresh (``benchmarks/physics.py`` measures the share of
labels this leaves unchanged).

Needs ``mujoco.rollout`` taking ``control_spec`` (newer than the ``mujoco>=3.0`` floor);
:func:`available` says whether the installed MuJoCo has it, and
:mod:`meshgrasp.physics.simulate` falls back to the plain loop when it does not.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp.physics.scene import import_mujoco, quat_wxyz

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.physics.simulate import _Trial

__all__ = ["BATCH", "CHUNK", "available", "run_batched"]

#: Trials rolled out per call (memory: about 40 float64 per trial per step of a chunk).
BATCH = 64
#: Seconds of simulated time per rollout chunk, after which settled trials stop.
CHUNK = 0.25


def available() -> bool:
    """Whether the installed MuJoCo has ``mujoco.rollout`` with ``control_spec``."""
    try:
        mujoco = import_mujoco()
        from mujoco import rollout
    except ImportError:
        return False
    try:
        params = inspect.signature(rollout.rollout).parameters
    except (TypeError, ValueError):  # pragma: no cover - a compiled signature
        return False
    return "control_spec" in params and hasattr(mujoco, "mjtState")


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of quaternions (..., 4), w x y z."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4), w x y z (normalised
    first, as MuJoCo does before using a free joint's quaternion)."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                     2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                     2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
                    axis=-1).reshape(*q.shape[:-1], 3, 3)


class _Layout:
    """Offsets of the fields in MuJoCo's state and control vectors of one model."""

    def __init__(self, trial: _Trial) -> None:
        mj = trial.mj
        m, s = trial.model, trial.scene
        st = mj.mjtState
        self.state_spec = int(st.mjSTATE_FULLPHYSICS)
        self.nstate = int(mj.mj_stateSize(m, self.state_spec))
        qpos = int(mj.mj_stateSize(m, int(st.mjSTATE_TIME)))  # time, then qpos
        self.hand = qpos + s.hand_qpos
        self.object = qpos + s.object_qpos
        self.fingers = qpos + np.asarray(s.finger_qpos)
        self.qvel = qpos + m.nq
        self.control_spec = int(st.mjSTATE_CTRL | st.mjSTATE_XFRC_APPLIED
                                | st.mjSTATE_MOCAP_POS | st.mjSTATE_MOCAP_QUAT)
        self.ncontrol = int(mj.mj_stateSize(m, self.control_spec))
        ctrl = int(mj.mj_stateSize(m, int(st.mjSTATE_CTRL)))
        self.xfrc = ctrl + 6 * s.object_body
        self.mocap_pos = int(mj.mj_stateSize(m, int(st.mjSTATE_CTRL
                                                    | st.mjSTATE_XFRC_APPLIED)))
        self.mocap_quat = self.mocap_pos + 3
        self.ctrl = np.asarray(m.actuator_ctrlrange[:, 1], dtype=np.float64)
        self.ipos = np.asarray(m.body_ipos[s.object_body], dtype=np.float64)


class _Batch:
    """The trials of one batch: their states, the reference after closing, the outcome."""

    def __init__(self, n: int) -> None:
        self.held = np.zeros(n, dtype=bool)
        self.drift = np.full(n, np.nan)
        self.rotation = np.full(n, np.nan)
        self.loss = np.full(n, np.nan)
        self.contacts = np.zeros((n, 2), dtype=np.int64)


def _relative(layout: _Layout, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The object's centre of mass (..., 3) and rotation (..., 3, 3) in the hand frame,
    from states (..., nstate)."""
    h, o = layout.hand, layout.object
    rh = _quat_matrix(states[..., h + 3:h + 7])
    ro = _quat_matrix(states[..., o + 3:o + 7])
    com = states[..., o:o + 3] + np.einsum("...ij,j->...i", ro, layout.ipos)
    p = np.einsum("...ji,...j->...i", rh, com - states[..., h:h + 3])
    return p, np.einsum("...ji,...jk->...ik", rh, ro)


def _angles(r: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip((np.trace(r, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0))


def _contacts_at(trial: _Trial, layout: _Layout, state: np.ndarray) -> np.ndarray:
    """Finger contacts (2,) of the scene at ``state`` (MuJoCo's collision pass: the
    contacts depend only on the geoms' poses, so kinematics, then collision)."""
    mj, m, d = trial.mj, trial.model, trial.data
    mj.mj_setState(m, d, state, layout.state_spec)
    mj.mj_kinematics(m, d)
    mj.mj_collision(m, d)
    return trial._contacts()


class _Roller:
    """``mujoco.rollout`` on the trial's model with reused MjData: one, or one per thread
    (``mujoco.rollout`` then runs the trials of a call on that many threads; each trial
    is rolled out on one thread from its own initial state, so the states do not depend
    on the threads)."""

    def __init__(self, trial: _Trial, layout: _Layout, threads: int = 1) -> None:
        from mujoco import rollout

        self.rollout = rollout.rollout
        self.model = trial.model
        self.data: Any = (trial.mj.MjData(trial.model) if threads == 1 else
                          [trial.mj.MjData(trial.model) for _ in range(threads)])
        self.layout = layout

    def __call__(self, initial: np.ndarray, control: np.ndarray) -> np.ndarray:
        """States (b, 1 + s, nstate): ``initial`` (b, nstate) then after each of the
        ``s`` steps of ``control`` (b, s, ncontrol)."""
        b, s = control.shape[:2]
        out = np.empty((b, s, self.layout.nstate))
        self.rollout(self.model, self.data, initial, control,
                     control_spec=self.layout.control_spec, nstep=s, state=out)
        return np.concatenate([initial[:, None], out], axis=1)


def _place_states(trial: _Trial, layout: _Layout, hands: np.ndarray,
                  travel: np.ndarray | None = None) -> np.ndarray:
    """Initial states (b, nstate) of the grasps at world-from-hand poses ``hands``, each
    finger ``travel`` (b,) metres closed (default fully open): those
    :meth:`meshgrasp.physics.simulate._Trial._place` gives, written into the reset state
    for the whole batch at once (placing sets only positions in the state, and
    ``mj_forward`` changes none of the state's fields)."""
    mj, m, s = trial.mj, trial.model, trial.scene
    mj.mj_resetData(m, trial.data)
    reset = np.empty(layout.nstate)
    mj.mj_getState(m, trial.data, reset, layout.state_spec)
    out = np.tile(reset, (len(hands), 1))
    o, h = layout.object, layout.hand
    out[:, o:o + 3] = s.center_of_mass
    out[:, o + 3:o + 7] = (1.0, 0.0, 0.0, 0.0)
    out[:, h:h + 3] = hands[:, :3, 3]
    out[:, h + 3:h + 7] = quat_wxyz(hands[:, :3, :3])
    if travel is not None:
        out[:, layout.fingers] = np.asarray(travel, dtype=np.float64)[:, None]
    return out


def _controls(trial: _Trial, layout: _Layout, hands: np.ndarray, seg: Any,
              start: int, stop: int) -> np.ndarray:
    """Controls (b, stop - start, ncontrol) of steps ``start:stop`` of segment ``seg``
    (the mocap path about each grasp centre and the load, as ``_Trial.run`` sets them:
    the hand turned by the step's rotation about the grasp centre, then shifted)."""
    b, s = len(hands), stop - start
    control = np.zeros((b, s, layout.ncontrol))
    control[:, :, :len(layout.ctrl)] = layout.ctrl
    control[:, :, layout.xfrc:layout.xfrc + 3] = seg.load[start:stop] * trial.weight
    rot = hands[:, :3, :3]  # (b, 3, 3) world-from-hand at the closed grasp
    tcp = rot @ trial.tcp  # (b, 3) base to grasp centre, world frame
    turn = _rotvec_quats(seg.rotation[start:stop])  # (s, 4), hand frame
    # rot R_s rot^T (rot tcp) = rot R_s tcp: the centre's offset after the turn.
    turned = np.einsum("bij,sj->bsi", rot, _rotate(turn, trial.tcp))
    shift = seg.translation[start:stop]
    shift = np.einsum("bij,sj->bsi", rot, shift) if seg.hand_frame else shift[None]
    control[:, :, layout.mocap_pos:layout.mocap_pos + 3] = (
        (hands[:, :3, 3] + tcp)[:, None] + shift - turned)
    control[:, :, layout.mocap_quat:layout.mocap_quat + 4] = _quat_mul(
        quat_wxyz(rot)[:, None], turn[None])  # rot R_s rot^T rot = rot R_s
    return control


def _rotvec_quats(v: np.ndarray) -> np.ndarray:
    """Unit quaternions (s, 4), w x y z, of rotation vectors (s, 3)."""
    angle = np.linalg.norm(v, axis=-1)
    half = angle / 2
    scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half)[:, None], v * scale[:, None]], axis=-1)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vector ``v`` (3,) rotated by each quaternion (s, 4): (s, 3)."""
    return np.einsum("sij,j->si", _quat_matrix(q), v)


def _still(layout: _Layout, hands: np.ndarray, steps: int) -> np.ndarray:
    """Controls (b, steps, ncontrol) holding each hand at its pose, fingers closing."""
    control = np.zeros((len(hands), steps, layout.ncontrol))
    control[:, :, :len(layout.ctrl)] = layout.ctrl
    control[:, :, layout.mocap_pos:layout.mocap_pos + 3] = hands[:, None, :3, 3]
    control[:, :, layout.mocap_quat:layout.mocap_quat + 4] = quat_wxyz(
        hands[:, :3, :3])[:, None]
    return control


def _run_one_batch(trial: _Trial, layout: _Layout, roller: _Roller,
                   hands: np.ndarray) -> _Batch:
    """The outcomes of the grasps at world-from-hand poses ``hands`` (b, 4, 4)."""
    out = _Batch(len(hands))
    check, dt, pr = trial.check, trial.dt, trial.protocol
    # Closing: each grasp from its own start (``trial.closing``), ``check`` steps at a
    # time as the loop steps them, until it is at rest or has closed for its limit; a
    # trial's history is the same whatever other grasps share its batch.
    begin, limit = (np.array(v) for v in zip(*(trial.closing(hand) for hand in hands),
                                             strict=True))
    closed = _place_states(trial, layout, hands, begin)
    before = closed.copy()  # the state before the last closing step
    n_close = np.zeros(len(hands), dtype=np.int64)
    # A gripper that starts inside the object is lost at once (as the loop's
    # ``_Trial.start_overlap``): its contacts are those at the start, nothing is run.
    inside = np.zeros(len(hands), dtype=bool)
    for i in range(len(hands)):
        out.contacts[i] = _contacts_at(trial, layout, closed[i])
        inside[i] = trial.start_overlap()
    active = np.flatnonzero(~inside)
    while len(active):  # ``check`` steps at a time (all at once from fully open)
        n = int(limit[0]) if trial.start == "open" else check
        traj = roller(closed[active], _still(layout, hands[active], n))
        n_close[active] += n
        closed[active], before[active] = traj[:, -1], traj[:, -2]
        done = (n_close[active] >= limit[active]) | trial.at_rest(
            traj[:, -1, layout.qvel:layout.qvel + trial.model.nv])
        active = active[~done]
    elapsed = n_close * dt
    ref_p, ref_r = _relative(layout, before)  # the loop reads the pre-step pose
    live = []
    for i in range(len(hands)):
        if inside[i]:
            out.loss[i] = 0.0
            continue
        out.contacts[i] = _contacts_at(trial, layout, before[i])
        if (out.contacts[i] == 0).any():  # a finger closed on nothing
            out.loss[i] = elapsed[i]
        else:
            live.append(i)
    worst_d = np.zeros(len(hands))
    worst_r = np.zeros(len(hands))
    alive = np.array(live, dtype=np.int64)  # not lost yet
    last_state: dict[Any, np.ndarray] = {}  # grasp -> where its final contacts are counted
    chunk = max(check, int(round(CHUNK / dt)) // check * check)
    nv = trial.model.nv
    for index, (seg, tail) in enumerate(zip(pr.segments, trial.tails, strict=True)):
        if not len(alive):
            break
        active = alive
        state = closed[active]  # every segment starts from the closed grasp
        start = 0
        while start < len(seg) and len(active):
            stop = min(len(seg), start + chunk)
            if tail is not None and trial.start != "open" and stop > tail + check:
                # the last stillness is rolled out a check at a time, so that a trial
                # at rest stops there
                stop = min(len(seg), max(tail + check, start + check))
            traj = roller(state, _controls(trial, layout, hands[active], seg, start, stop))
            # Checked after steps k (1-based, global in the segment) that are multiples of
            # ``check`` or the segment's last, at the state before that step.
            ks = np.arange(start + 1, stop + 1)
            ks = ks[(ks % check == 0) | (ks == len(seg))]
            p, r = _relative(layout, traj[:, ks - start - 1])
            drift = np.linalg.norm(p - ref_p[active, None], axis=-1)
            angle = _angles(np.einsum("bji,bkjl->bkil", ref_r[active], r))
            bad = (drift > pr.max_drift) | (angle > pr.max_rotation)
            # At rest after the last motion, one check into it: the segment ends there
            # (the state after the check's step, as the loop reads MuJoCo's velocities).
            may_rest = np.array([trial.rests_from(int(k), tail) for k in ks])
            rest = np.zeros_like(bad)
            if may_rest.any():
                rest[:, may_rest] = trial.at_rest(
                    traj[:, ks[may_rest] - start, layout.qvel:layout.qvel + nv], hand=True)
            keep, lost = [], []
            for j, g in enumerate(active):
                first_bad = int(np.argmax(bad[j])) if bad[j].any() else len(ks)
                first_rest = int(np.argmax(rest[j])) if rest[j].any() else len(ks)
                if first_bad < len(ks) and first_bad <= first_rest:
                    k = first_bad
                    worst_d[g] = max(worst_d[g], drift[j, k])
                    worst_r[g] = max(worst_r[g], angle[j, k])
                    out.loss[g] = elapsed[g] + ks[k] * dt
                    last_state[g] = traj[j, ks[k] - start - 1]
                    lost.append(g)
                elif first_rest < len(ks):  # the segment ends at rest
                    k = first_rest
                    worst_d[g] = max(worst_d[g], drift[j, k])
                    worst_r[g] = max(worst_r[g], angle[j, k])
                    last_state[g] = traj[j, ks[k] - start - 1]
                else:
                    keep.append(j)
                    if stop == len(seg):  # the segment's end: its last check
                        worst_d[g] = max(worst_d[g], drift[j, -1])
                        worst_r[g] = max(worst_r[g], angle[j, -1])
                        last_state[g] = traj[j, -2]
            keep_idx = np.array(keep, dtype=np.int64)
            active, state = active[keep_idx], traj[keep_idx, -1]
            alive = alive[~np.isin(alive, lost)]
            start = stop
        if index < len(pr.segments) - 1:  # a finger off the object at a segment's end
            off = [g for g in alive if (_contacts_at(trial, layout, last_state[g]) == 0).any()]
            out.loss[off] = elapsed[off] + len(seg) * dt
            alive = alive[~np.isin(alive, off)]
        elapsed = elapsed + len(seg) * dt
    for i in live:
        out.contacts[i] = _contacts_at(trial, layout, last_state[i])
        out.drift[i], out.rotation[i] = worst_d[i], worst_r[i]
        out.held[i] = bool(np.isnan(out.loss[i]) and (out.contacts[i] > 0).all())
        if not out.held[i] and np.isnan(out.loss[i]):
            out.loss[i] = elapsed[i]
    return out


def run_batched(trial: _Trial, hands: np.ndarray,
                progress: Callable[[int], None] | None = None, threads: int = 1
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Outcomes of the grasps at world-from-hand poses ``hands`` (n, 4, 4), ``BATCH`` at a
    time: held (n,), drift (n,), rotation (n,), time of loss (n,), contacts (n, 2), as
    :meth:`meshgrasp.physics.simulate._Trial.run` gives them one by one; ``threads``
    (validated by the caller) is how many threads ``mujoco.rollout`` spreads each batch
    over (the same outcomes on any number)."""
    n = len(hands)
    layout = _Layout(trial)
    roller = _Roller(trial, layout, threads)
    held = np.zeros(n, dtype=bool)
    drift = np.full(n, np.nan)
    rotation = np.full(n, np.nan)
    loss = np.full(n, np.nan)
    contacts = np.zeros((n, 2), dtype=np.int64)
    for lo in range(0, n, BATCH):
        hi = min(n, lo + BATCH)
        b = _run_one_batch(trial, layout, roller, hands[lo:hi])
        held[lo:hi], drift[lo:hi], rotation[lo:hi] = b.held, b.drift, b.rotation
        loss[lo:hi], contacts[lo:hi] = b.loss, b.contacts
        if progress is not None:
            progress(hi)
    return held, drift, rotation, loss, contacts
