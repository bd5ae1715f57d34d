"""The parameters a stage's code gets: exactly those its ``Stage.config`` declares.

``ConfigView`` is what a stage sees in the pipeline's process; ``ConfigView.handed`` is what is
handed to the sealed learner (``knoxel.learn.sealed``), whose ``HandedConfig`` refuses the same
undeclared reads. This module imports no section's package, so the sealed learner can use it
without importing the simulator, planning or execution (whose params modules the config holds).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from pydantic import BaseModel


class UndeclaredParameter(PermissionError):
    """A stage read a parameter it did not declare: its cache key would not hold it. Always a
    bug in the stage, never the user's fault, so it is not a ``KnoxelError``."""


def _declared_sections(declared: tuple[str, ...]) -> dict[str, set[str] | None]:
    """``("learn.linkage", "sim")`` -> ``{"learn": {"linkage"}, "sim": None}`` (None: the whole section)."""
    sections: dict[str, set[str] | None] = {}
    for name in declared:
        section, _, field_name = name.partition(".")
        if not field_name:
            sections[section] = None
        elif sections.get(section, set()) is not None:
            sections.setdefault(section, set()).add(field_name)
    return sections


class SectionView:
    """One parameter section as a stage sees it: the fields it declared, nothing else."""

    __slots__ = ("_stage", "_section", "_model", "_fields")

    def __init__(self, stage: str, section: str, model: BaseModel, fields: set[str]):
        for key, value in (("_stage", stage), ("_section", section), ("_model", model), ("_fields", frozenset(fields))):
            object.__setattr__(self, key, value)

    def __getattr__(self, name: str) -> Any:  # only reached for names that are not slots
        if name.startswith("__"):
            raise AttributeError(name)
        if name not in self._fields:
            raise UndeclaredParameter(f"stage {self._stage} reads parameter {self._section}.{name} but does not "
                                      f"declare it (it declares {', '.join(sorted(self._fields))} of {self._section})")
        return getattr(self._model, name)

    def __setattr__(self, name: str, value: Any) -> None:
        raise UndeclaredParameter(f"stage {self._stage}: its parameters are read-only")


class ConfigView:
    """The config as a stage's code gets it: only the parameters its ``Stage.config`` declares
    (a section declared whole is its pydantic model; a field-wise one a ``SectionView``)."""

    __slots__ = ("_stage", "_config", "_sections")

    def __init__(self, stage: str, config: BaseModel, declared: tuple[str, ...]):  # a knoxel.config.Config
        sections = _declared_sections(declared)
        for section, fields in sections.items():
            model = config.sections.get(section)
            unknown = sorted((fields or set()) - set(type(model).model_fields)) if model is not None else [section]
            if unknown:
                raise UndeclaredParameter(f"stage {stage} declares parameters the config does not have: "
                                          f"{', '.join(f'{section}.{u}' for u in unknown)}")
        for key, value in (("_stage", stage), ("_config", config), ("_sections", sections)):
            object.__setattr__(self, key, value)

    def __getattr__(self, section: str) -> Any:
        if section.startswith("__"):
            raise AttributeError(section)
        if section not in self._sections:
            raise UndeclaredParameter(f"stage {self._stage} reads parameter section {section!r} but declares "
                                      f"none of it (it declares {', '.join(sorted(self._sections)) or 'no parameters'})")
        fields = self._sections[section]
        model = self._config.sections[section]
        return model if fields is None else SectionView(self._stage, section, model, fields)

    def __setattr__(self, name: str, value: Any) -> None:
        raise UndeclaredParameter(f"stage {self._stage}: its parameters are read-only")

    def values(self) -> dict[str, Any]:
        """The declared parameters' values by declared name (what the cache key holds)."""
        out: dict[str, Any] = {}
        for section, fields in sorted(self._sections.items()):
            dumped = self._config.section_dict(section)
            if fields is None:
                out[section] = dumped
            else:
                out.update({f"{section}.{f}": dumped[f] for f in sorted(fields)})
        return out

    def handed(self) -> dict[str, Any]:
        """The declared parameters as the sealed learner gets them: a section declared whole is
        its pydantic model, a field-wise one a dict of the declared fields' values only."""
        out: dict[str, Any] = {}
        for section, fields in self._sections.items():
            model = self._config.sections[section]
            out[section] = model if fields is None else {f: getattr(model, f) for f in sorted(fields)}
        return out


class HandedConfig:
    """``ConfigView`` over what the sealed learner was handed (``ConfigView.handed``): the same
    sections, the same refusals of an undeclared section or field."""

    __slots__ = ("_stage", "_handed")

    def __init__(self, stage: str, handed: dict[str, Any]):
        object.__setattr__(self, "_stage", stage)
        object.__setattr__(self, "_handed", dict(handed))

    def __getattr__(self, section: str) -> Any:
        if section.startswith("__"):
            raise AttributeError(section)
        if section not in self._handed:
            raise UndeclaredParameter(f"stage {self._stage} reads parameter section {section!r} but declares "
                                      f"none of it (it declares {', '.join(sorted(self._handed)) or 'no parameters'})")
        value = self._handed[section]
        if isinstance(value, BaseModel):
            return value
        return SectionView(self._stage, section, SimpleNamespace(**value), set(value))

    def __setattr__(self, name: str, value: Any) -> None:
        raise UndeclaredParameter(f"stage {self._stage}: its parameters are read-only")
