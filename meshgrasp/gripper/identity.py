"""Telling hands apart: the same hand under two names, GraspGen's names, messages.

A grasp file records the gripper it was made for (``gripper/geometry``); these functions
compare such a record with the gripper asked for, name a hand in messages and say what
GraspGen calls it.
"""

from __future__ import annotations

from typing import Any

from meshgrasp.gripper.description import GRASPGEN_NAMES, PRESET_FILES
from meshgrasp.gripper.parallel_jaw import preset

__all__ = ["check_same_gripper", "graspgen_name", "gripper_label", "same_geometry"]


def same_geometry(a: Any, b: Any) -> bool:
    """Whether two grippers have the same hand: every size, link and the opening (their
    names, force limits and MuJoCo models aside)."""
    strip = ("name", "force_limit", "mujoco")
    da = {k: v for k, v in a.to_dict().items() if k not in strip}
    db = {k: v for k, v in b.to_dict().items() if k not in strip}
    return da == db


def _preset_of(gripper: Any) -> str | None:
    """The preset with the hand of ``gripper`` (its name first), None when none has it."""
    name = getattr(gripper, "name", None)
    if name in PRESET_FILES:
        return str(name)
    return next((key for key in PRESET_FILES if same_geometry(gripper, preset(key))), None)


def gripper_label(gripper: Any) -> str:
    """What messages call a gripper: its name, else the preset with its hand, else
    ``"a custom hand (max_width W m)"``.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.identity import gripper_label
    >>> gripper_label(ParallelJawGripper()), gripper_label(ParallelJawGripper(max_width=0.05))
    ('panda', 'a custom hand (max_width 0.05 m)')
    """
    name = getattr(gripper, "name", None)
    if name:
        return str(name)
    return _preset_of(gripper) or f"a custom hand (max_width {gripper.max_width:g} m)"


def graspgen_name(gripper: Any) -> str:
    """The name GraspGen gives ``gripper`` (``franka_panda``, ``robotiq_2f_85``,
    ``robotiq_2f_140``): a preset's, or the preset with the same hand; otherwise the
    gripper's own name, else ``"custom"``.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.identity import graspgen_name
    >>> from meshgrasp.gripper.parallel_jaw import preset
    >>> graspgen_name(ParallelJawGripper()), graspgen_name(preset("robotiq-2f85"))
    ('franka_panda', 'robotiq_2f_85')
    """
    key = _preset_of(gripper)
    if key is not None:
        return GRASPGEN_NAMES[key]
    return getattr(gripper, "name", None) or "custom"


def check_same_gripper(recorded: Any, given: Any, *, where: str,
                       allow: bool = False) -> None:
    """Refuse to evaluate grasps made for one hand with another.

    Parameters
    ----------
    recorded : ParallelJawGripper or None
        The gripper a file records (None: it records none, nothing to check).
    given : ParallelJawGripper
        The gripper asked for.
    where : str
        The file, for the message.
    allow : bool
        Accept a different hand (the command's ``--other-gripper``).

    Raises
    ------
    ValueError
        The two hands differ and ``allow`` is False.
    """
    if recorded is None or allow or same_geometry(recorded, given):
        return
    raise ValueError(f"gripper: {where} was made for {gripper_label(recorded)}, not for "
                     f"{gripper_label(given)}; its poses are the other hand's (TCP offset "
                     f"{recorded.tcp_offset:g} m vs {given.tcp_offset:g} m); pass "
                     "--other-gripper to evaluate them with this gripper anyway")
