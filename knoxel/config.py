"""All tunable parameters of a run, composed from each module's own parameter model.

Each default is written once, beside the algorithm that uses it (``SimParams`` in
``knoxel.sim.params``, ``KeyframeParams`` in ``knoxel.perception.keyframe_params``, ...), in a module that
imports nothing heavy: loading the config (every command does) imports neither the simulator,
the planners nor the learner (``tests/guarantees/test_cheap_imports.py``). This module only
puts them together and applies overrides given as ``section.key=value`` (the CLI's
``--set``). A stage's cache key holds exactly the sections it depends on.
"""

from __future__ import annotations

import json
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from knoxel.errors import InputError


def _sections() -> dict[str, type[BaseModel]]:
    # Imported here so that importing this module imports no section's package; the packages
    # themselves are lazy (knoxel._lazy), so a params module does not import its siblings.
    from knoxel.execution.params import ExecParams
    from knoxel.perception.keyframe_params import KeyframeParams
    from knoxel.learn.params import LearnParams
    from knoxel.planning.params import PlanningParams
    from knoxel.sim.params import SimParams
    from knoxel.sim.vision_params import VisionParams

    return {
        "sim": SimParams,
        "vision": VisionParams,
        "keyframes": KeyframeParams,
        "learn": LearnParams,
        "planning": PlanningParams,
        "execution": ExecParams,
    }


class Config(BaseModel):
    """A run's parameters, one attribute per section."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)
    sections: dict[str, Any]

    def __getattr__(self, name: str) -> Any:
        sections = self.__dict__.get("sections", {})
        if name in sections:
            return sections[name]
        raise AttributeError(name)

    def section_dict(self, name: str) -> dict[str, Any]:
        return self.sections[name].model_dump(mode="json")


def parse_value(text: str) -> Any:
    """A --set value: JSON if it parses (numbers, true/false, lists), else the plain string."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def load_config(overrides: dict[str, Any] | None = None) -> Config:
    """Defaults with ``overrides`` (``{"keyframes.speed_threshold": 0.05}``) applied."""
    models = _sections()
    values: dict[str, dict[str, Any]] = {name: {} for name in models}
    for key, value in (overrides or {}).items():
        section, _, field = key.partition(".")
        if section not in models or not field:
            raise InputError(f"--set {key}: unknown parameter section; sections are {', '.join(models)}")
        if field not in models[section].model_fields:
            raise InputError(f"--set {key}: {section} has no parameter {field!r}; it has "
                             f"{', '.join(models[section].model_fields)}")
        values[section][field] = value
    built = {}
    for name, model in models.items():
        try:
            built[name] = model(**values[name])
        except ValidationError as e:
            err = e.errors()[0]
            raise InputError(f"--set {name}.{'.'.join(map(str, err['loc']))}: {err['msg']}") from None
    return Config(sections=built)


def describe() -> list[tuple[str, str, Any, str]]:
    """(section, name, default, description) of every parameter, for ``knoxel params``."""
    rows = []
    for section, model in _sections().items():
        for name, field in model.model_fields.items():
            rows.append((section, name, field.default, field.description or ""))
    return rows
