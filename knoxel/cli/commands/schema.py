"""`knoxel schema scenario`: the JSON Schema of a scenario file, made from the pydantic models
that validate scenarios (``knoxel.scenario``), so editors check and complete the same keys.

The repo ships it as ``docs/scenario.schema.json`` (a test keeps it equal to this output); the
shipped scenarios name it on their first line for the YAML language server.
"""

from __future__ import annotations

import json

import typer

from knoxel.cli.commands import flag

KINDS = ("scenario",)


def scenario_schema() -> dict:
    """The scenario models' JSON Schema, keys as a file writes them (``class``, ``in``)."""
    from knoxel.scenario import Scenario

    schema = Scenario.model_json_schema(by_alias=True, mode="validation")
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "knoxel scenario (docs/scenarios.md)", **{k: v for k, v in schema.items() if k != "title"}}


def schema_text() -> str:
    return json.dumps(scenario_schema(), indent=2, sort_keys=True) + "\n"


def register(app: typer.Typer) -> None:
    @app.command()
    def schema(kind: str = typer.Argument("scenario", help="what to print the JSON Schema of: scenario"),
               keys: bool = flag("--keys", "the key table of docs/scenarios.md instead")) -> None:
        """Print the JSON Schema of a scenario file (generated from the models that validate it)."""
        from knoxel.cli import reported
        from knoxel.errors import InputError

        with reported(False):
            if kind not in KINDS:
                raise InputError(f"schema {kind}: unknown; one of {', '.join(KINDS)}")
            print(key_table() if keys else schema_text(), end="")


def key_rows() -> list[tuple[str, str, str]]:
    """(key path, required or its default, meaning and unit) of every key a scenario may have,
    from the models; docs/scenarios.md's key table is this (``knoxel schema scenario --keys``)."""
    from knoxel.scenario import Scenario

    rows: list[tuple[str, str, str]] = []
    _walk(Scenario, "", rows)
    return rows


def _walk(model, prefix: str, rows: list) -> None:
    import typing

    from pydantic_core import PydanticUndefined

    from knoxel.scenario import _models

    for name, f in model.model_fields.items():
        key = f"{prefix}{f.alias or name}"
        inner, suffix = f.annotation, ""
        while typing.get_origin(inner) is typing.Annotated:
            inner = typing.get_args(inner)[0]
        if typing.get_origin(inner) is list and _models(typing.get_args(inner)[0]):
            inner, suffix = typing.get_args(inner)[0], "[]"
        default = "required" if f.is_required() else _default(f.default, PydanticUndefined)
        rows.append((key + suffix, default, f.description or ""))
        for sub in _models(inner):
            _walk(sub, f"{key}{suffix}.", rows)


def _default(value, undefined) -> str:
    from pydantic import BaseModel

    if value is None or value is undefined:
        return "none"
    if isinstance(value, BaseModel):
        return "see below"
    return json.dumps(value)


def key_table() -> str:
    """The markdown table of ``key_rows``."""
    lines = ["| key | default | meaning (unit) |", "|---|---|---|"]
    lines += [f"| `{k}` | {d} | {m.replace('|', '/')} |" for k, d, m in key_rows()]
    return "\n".join(lines) + "\n"
