"""One pandera schema per table artifact; a column's name, unit and meaning are written here once.

``SCHEMAS`` maps the schema name used in ``catalog.yaml`` to its model. Every table is checked
against its schema when a stage writes it and again when any stage reads it.
"""

from schemas.frames import Frames, TruePoses
from schemas.objects import Objects, Scene
from schemas.demo_steps import DemoSteps
from schemas.keyframes import Keyframes, Omus
from schemas.knoxels import Knoxels, PROPERTIES, RELATION_DIMENSIONS
from schemas.learning import Projections, Memberships, Clusters, Concepts
from schemas.planning import Goals, Plan
from schemas.execution import ExecutionLog
from schemas.sweep import Sweep

SCHEMAS = {
    "frames": Frames,
    "true_poses": TruePoses,
    "objects": Objects,
    "scene": Scene,
    "demo_steps": DemoSteps,
    "keyframes": Keyframes,
    "omus": Omus,
    "knoxels": Knoxels,
    "projections": Projections,
    "memberships": Memberships,
    "clusters": Clusters,
    "concepts": Concepts,
    "goals": Goals,
    "plan": Plan,
    "execution_log": ExecutionLog,
    "sweep": Sweep,
}

__all__ = ["SCHEMAS", "PROPERTIES", "RELATION_DIMENSIONS", *[m.__name__ for m in SCHEMAS.values()]]
