"""One pandera schema per table artifact; a column's name, unit and meaning are written here once.

``SCHEMAS`` maps the schema name used in ``catalog.yaml`` to its model. Every table is checked
against its schema when a stage writes it and again when any stage reads it.
"""

from knoxel.schemas.frames import BodyStates, Frames, ReproductionStates, TruePoses
from knoxel.schemas.objects import Objects, Scene
from knoxel.schemas.demo_steps import DemoSteps
from knoxel.schemas.keyframes import Keyframes, Omus
from knoxel.schemas.knoxels import Knoxels, PROPERTIES, RELATION_DIMENSIONS
from knoxel.schemas.learning import Projections, Memberships, Clusters, Concepts
from knoxel.schemas.planning import Goals, Plan
from knoxel.schemas.execution import ExecutionLog
from knoxel.schemas.sweep import Sweep

SCHEMAS = {
    "frames": Frames,
    "true_poses": TruePoses,
    "body_states": BodyStates,
    "reproduction_states": ReproductionStates,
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
