"""The sealed learner's side of a stage: import its code, run it on the handed tables."""

from __future__ import annotations

import pickle
from importlib import import_module
from typing import Any

from knoxel._gc import older_objects_frozen, paused_for_imports
from knoxel.blindfold import BlindContext, blind_loader
from knoxel.config_view import HandedConfig
from knoxel.learn.sealed.guard import drop_env


class SealedStageError(RuntimeError):
    """An error of a stage's code in the sealed learner whose own type cannot cross back to the
    pipeline's process (its arguments do not rebuild it); its type and message are kept."""


def _travels(error: BaseException) -> bool:
    try:
        pickle.loads(pickle.dumps(error))
        return True
    except Exception:  # noqa: BLE001 - any failure to round-trip means: send a plain copy
        return False


def run_stage(target: str, stage: str, params: dict[str, Any], handed: dict[str, Any],
              tables: dict[str, Any], env_names: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run ``target`` (``module:function``, a stage's code) on ``tables`` and return its outputs.

    Its context is a ``BlindContext`` whose loader holds the handed tables only; ``env_names``:
    variables to drop first (those the parent saw naming this run's paths)."""
    drop_env(env_names)
    module, _, function = target.partition(":")
    try:
        with paused_for_imports():
            code = getattr(import_module(module), function)
        ctx = BlindContext(stage, params, HandedConfig(stage, handed), blind_loader(stage, tables, set(), _same))
        with older_objects_frozen():
            return code(ctx)
    except BaseException as error:  # noqa: BLE001 - re-raised as itself whenever it can travel
        if _travels(error):
            raise
        raise SealedStageError(f"{type(error).__name__}: {error}") from None


def _same(table: Any) -> Any:
    return table
