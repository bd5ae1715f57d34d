"""What a stage that learns may know, and the only context it gets.

A stage that neither drives the simulator (``reads_scenario``) nor evaluates
(``reads_truth``) is *blind*: its parameters are computed from ``Known`` (the scenario's
name, the desks' ids and places, where the learning robot stands, the parameter config) and
its ``run`` gets a ``BlindContext`` (``knoxel.blindfold``: its parameters, the config, and a loader for the inputs
it declared). Neither holds the ``RunSpec``, the scenario or the store, so the ``expect``
block, the demonstration steps and the true poses cannot be reached through them: every
other attribute, and every evaluation-only or undeclared input, raises ``BlindfoldError``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from knoxel.blindfold import FORBIDDEN, BlindContext, blind_loader  # noqa: F401  (re-exported)
from knoxel.config import Config
from knoxel.errors import BlindfoldError


@dataclass(frozen=True)
class Known:
    """The facts a blind stage's parameters may be computed from."""

    name: str                                        # the scenario's name (names the PDDL problem)
    desks: tuple[tuple[str, tuple[float, float]], ...]  # (desk id, its (x, y) in the world, m)
    robot_desk: str | None                           # where the learning robot stands (None: a recording)
    config: Config                                   # every parameter (knoxel/config.py)

    @classmethod
    def of(cls, scenario, config: Config) -> "Known":
        reproduction = getattr(scenario, "reproduction", None)
        return cls(name=scenario.name, desks=tuple((d.id, (float(d.xy[0]), float(d.xy[1]))) for d in scenario.desks),
                   robot_desk=reproduction.robot.desk if reproduction is not None else None, config=config)

    def __getattr__(self, name: str) -> Any:  # only reached for names that are not fields
        if name.startswith("__"):  # copy, pickle and friends probe for optional dunders
            raise AttributeError(name)
        raise BlindfoldError(f"a blind stage's parameters may use only {', '.join(self.__dataclass_fields__)}; "
                             f"{name!r} is not among them ({FORBIDDEN} are for the simulator and evaluation)")
