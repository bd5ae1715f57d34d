"""Flow `learn-recording`: the learning stages on stored frames and objects, such as an
imported recording (``knoxel learn``)."""

from __future__ import annotations

from functools import cached_property
from typing import Any

from prefect import flow

from knoxel.flows._trace import Trace
from knoxel.learn.sealed.runner import learner
from knoxel.store import ArtifactRef
from knoxel.tasks import ORDER, WRITER, RunSpec, upstream

# The learning stages that run on stored frames and objects: what the concepts need, less
# what the frames and objects need (derived from the stages' declarations).
FROM_FRAMES = tuple(name for name in ORDER
                    if name in upstream("concepts") - upstream(WRITER["frames"]) - upstream(WRITER["objects"]))


def learn_from_frames(trace: Trace) -> Trace:
    with learner():  # one sealed child for the learning stages (knoxel.learn.sealed)
        for name in FROM_FRAMES:
            trace.step(name)
    return trace


class RecordingSpec(RunSpec):
    """A run over a recording: its "scenario" is only the desks the recording declares
    (all the learning stages may read of a scenario: the knoxels stage's desk origins)."""

    desks: list[dict[str, Any]]

    @cached_property
    def scenario(self):
        from knoxel.scenario import Desk, Scenario, Vision

        return Scenario.model_construct(name="recording", description=None, seed=0, vision=Vision(),
                                        desks=[Desk(**d) for d in self.desks], demonstrations=[], reproduction=None)


@flow(name="knoxel-learn-recording", log_prints=False, validate_parameters=False)
def learn_recording(spec: RecordingSpec, pins: dict[str, ArtifactRef], until: str | None = None) -> Trace:
    """The learning stages on stored frames and objects (an imported recording)."""
    trace = Trace(spec, pinned=pins, until=until)
    with spec.store.in_use():
        try:
            learn_from_frames(trace)
        finally:
            spec.store.record_run(trace.record())
    return trace
