"""What a skill did, as an enum (no pybullet import: the executor reads it)."""

from __future__ import annotations

from enum import Enum


class SkillOutcome(Enum):
    """How a skill ended.

    ``DONE``: it ran to its end (whether its effect holds is for the camera to see).
    ``NOT_STARTED``: it could not apply (not holding, unknown target, pallet full, ...); nothing moved.
    ``MISSED``: a pick's fingers closed without both pads touching an object: nothing is held.
    ``DROPPED``: the grasp let go while carrying (a pad lost touch, or an injected fault).
    ``EFFECT_NOT_HELD``: it ran to its end but its effect does not hold by the simulator's truth;
    only the simulator's side (the demonstrator, evaluation) knows this: the learning robot's
    ``Body`` reports it as ``DONE``.
    """

    DONE = "done"
    NOT_STARTED = "not started"
    MISSED = "missed"
    DROPPED = "dropped"
    EFFECT_NOT_HELD = "effect not held"
