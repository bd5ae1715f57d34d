"""One module per stage; each declares a ``Stage`` (see ``tasks._stage``).

``STAGES`` lists them in pipeline order; ``TASKS`` holds their Prefect tasks.
"""

from importlib import import_module

from tasks._stage import RunSpec, Stage, StageResult, prefect_task

ORDER = [
    "simulate", "camera", "keyframes", "knoxels",      # demonstrations -> key events
    "projections", "clusters", "concepts",             # key events -> concepts
    "scene", "domain", "problem", "plan",              # concepts + new scene -> plan
    "execute", "outcome",                              # plan -> outcome
]

STAGES: dict[str, Stage] = {}
for _name in ORDER:
    try:
        STAGES[_name] = import_module(f"tasks.{_name}").STAGE
    except ModuleNotFoundError as _e:  # a stage whose module is not written yet
        if _e.name != f"tasks.{_name}":
            raise

TASKS = {name: prefect_task(stage) for name, stage in STAGES.items()}

__all__ = ["ORDER", "STAGES", "TASKS", "RunSpec", "Stage", "StageResult"]
