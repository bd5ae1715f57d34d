"""One module per stage; each declares a ``Stage`` (see ``tasks._stage``).

``STAGES`` lists them in pipeline order; ``TASKS`` holds their Prefect tasks.
"""

from importlib import import_module

from knoxel.tasks._stage import RunSpec, Stage, StageResult, prefect_task

ORDER = [
    "simulate", "camera", "keyframes", "knoxels",      # demonstrations -> key events
    "projections", "clusters", "concepts",             # key events -> concepts
    "scene", "domain", "problem", "plan",              # concepts + new scene -> plan
    "execute", "outcome",                              # plan -> outcome
]

# A missing or broken stage module is an error here: a pipeline that silently ran fewer
# stages could report success.
STAGES: dict[str, Stage] = {name: import_module(f"knoxel.tasks.{name}").STAGE for name in ORDER}

TASKS = {name: prefect_task(stage) for name, stage in STAGES.items()}

__all__ = ["ORDER", "STAGES", "TASKS", "RunSpec", "Stage", "StageResult"]
