"""The only context a stage that learns gets: its parameters, its config and its declared inputs.

``BlindContext`` holds neither the run's spec, the scenario nor the store (``tasks._blind``
says which stages are blind and what their parameters may be computed from); the sealed
learner (``knoxel.learn.sealed``) gives its stages the same context over the tables it was
handed. Every other attribute, and every evaluation-only or undeclared input, raises
``BlindfoldError``.
"""

from __future__ import annotations

from typing import Any, Callable

from knoxel.errors import BlindfoldError

FORBIDDEN = "the scenario, its expect block, the demonstration steps and the true poses"


class BlindContext:
    """What a blind stage's ``run`` sees: ``params``, ``config`` and ``load(input)``."""

    __slots__ = ("stage_name", "params", "config", "_load")

    def __init__(self, stage_name: str, params: dict[str, Any], config: Config, load: Callable[[str], Any]):
        for key, value in (("stage_name", stage_name), ("params", params), ("config", config), ("_load", load)):
            object.__setattr__(self, key, value)

    def load(self, name: str) -> Any:
        return self._load(name)

    def __getattr__(self, name: str) -> Any:  # only reached for names that are not slots
        if name.startswith("__"):
            raise AttributeError(name)
        raise BlindfoldError(f"stage {self.stage_name} learns: it may not reach {name!r} ({FORBIDDEN} are for "
                             f"the simulator and evaluation); it has params, config and load(<declared input>)")

    def __setattr__(self, name: str, value: Any) -> None:
        raise BlindfoldError(f"stage {self.stage_name}: its context is read-only")


def blind_loader(stage_name: str, inputs: dict[str, Any], evaluation_only: set[str],
                 load: Callable[[Any], Any]) -> Callable[[str], Any]:
    """``load(name)`` for a blind stage: only its declared inputs, never an evaluation-only one."""
    refs = dict(inputs)

    def load_input(name: str) -> Any:
        if name in evaluation_only:
            raise BlindfoldError(f"stage {stage_name} learns: it may not load evaluation-only {name!r}")
        if name not in refs:
            raise BlindfoldError(f"stage {stage_name} did not declare input {name!r}")
        return load(refs[name])

    return load_input
