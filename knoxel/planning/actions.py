"""The PDDL actions of the world model, one entry each: what the domain builder writes and the executor runs.

An entry holds the action's numeric-form parameters (its arity), its cost kind, the robot
skill that performs it, the effect the robot checks by perception afterwards, and its
preconditions and effects as literals ``"fluent arg ..."`` (``"not ..."`` negates, ``"!= a b"``
is inequality). A pick also takes the object into the hand and a place puts it down
(``TAKE`` / ``PUT``, written first); ``capacity`` names the target whose amount the action
raises (+1, forming a relation) or lowers (-1, breaking one). See docs/design/planners.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Kind = Literal["move", "pick", "place"]
# The robot skill (a ``knoxel.sim.Body`` method) an action runs.
Skill = Literal["drive_to", "pick", "place_on", "place_in", "place_at"]
# What the robot checks by perception after the step: where its base is, what its gripper
# holds, a relation seen between two objects, the object on a desk top (at a place).
Effect = Literal["robot-at", "holding", "on", "in", "on-desk", "at"]


@dataclass(frozen=True)
class Action:
    name: str
    params: tuple[tuple[str, str], ...]  # (parameter, type) of the numeric form
    kind: Kind
    skill: Skill
    effect: Effect
    pre: tuple[str, ...] = ()
    eff: tuple[str, ...] = ()
    capacity: tuple[str, int] | None = None  # (target parameter, +1 forms / -1 breaks)
    relation: str | None = None  # the relation this action forms (place) or breaks (pick)

    @property
    def arity(self) -> int:
        """Parameters of the numeric form; the counting form adds ``?n ?m`` when ``capacity``."""
        return len(self.params)

    @property
    def counted(self) -> bool:
        return self.capacity is not None


# What every pick and every place does besides its own literals (the object is ``o``, the desk ``d``).
TAKE = dict(pre=("robot-at d", "at-desk o d", "hand-empty"), eff=("not hand-empty", "holding o", "not at-desk o d"))
PUT = dict(pre=("robot-at d", "holding o"), eff=("not holding o", "hand-empty", "at-desk o d"))

_OBD = (("o", "block"), ("b", "block"), ("d", "desk"))
_OPD = (("o", "block"), ("p", "pallet"), ("d", "desk"))
_OPLD = (("o", "block"), ("pl", "place"), ("d", "desk"))
_OD = (("o", "block"), ("d", "desk"))

ACTIONS: tuple[Action, ...] = (
    Action("move", (("from", "desk"), ("to", "desk")), "move", "drive_to", "robot-at",
           pre=("robot-at from", "!= from to"), eff=("not robot-at from", "robot-at to")),
    Action("pick", _OD, "pick", "pick", "holding",
           pre=("on-desk o", "clear o"), eff=("not on-desk o",)),
    Action("unstack", _OBD, "pick", "pick", "holding",
           pre=("on o b", "clear o"), eff=("not on o b", "clear b"), capacity=("b", -1), relation="on"),
    Action("pick-from-pallet", _OPD, "pick", "pick", "holding",
           pre=("in o p",), eff=("not in o p", "clear o"), capacity=("p", -1), relation="in"),
    Action("pick-from-place", _OPLD, "pick", "pick", "holding",
           pre=("at o pl", "clear o"), eff=("not at o pl",), capacity=("pl", -1), relation="at"),
    Action("place-on", _OBD, "place", "place_on", "on",
           pre=("at-desk b d", "clear b"), eff=("not clear b", "on o b"), capacity=("b", +1), relation="on"),
    Action("place-in", _OPD, "place", "place_in", "in",
           pre=("at-desk p d",), eff=("in o p", "not clear o"), capacity=("p", +1), relation="in"),
    Action("place-on-desk", _OD, "place", "place_at", "on-desk",
           eff=("on-desk o",)),
    Action("place-at", _OPLD, "place", "place_at", "at",
           pre=("at-desk pl d",), eff=("at o pl",), capacity=("pl", +1), relation="at"),
)
BY_NAME: dict[str, Action] = {a.name: a for a in ACTIONS}

# The actions that form and break each relation.
FORMING_ACTION = {a.relation: a.name for a in ACTIONS if a.relation and a.kind == "place"}
BREAKING_ACTION = {a.relation: a.name for a in ACTIONS if a.relation and a.kind == "pick"}
