"""Flows `learn` (the scenario's demonstrations -> concepts) and `learn-recording` (stored
frames and objects, such as an imported recording -> concepts)."""

from __future__ import annotations

from functools import cached_property
from typing import Any

from prefect import flow

from knoxel.flows._trace import Trace
from knoxel.store import ArtifactRef
from knoxel.tasks import RunSpec

FROM_FRAMES = ("keyframes", "knoxels", "projections", "clusters", "concepts")


def learn_steps(trace: Trace) -> Trace:
    trace.step("simulate")     # the demonstrating robot acts (pybullet)
    trace.step("camera")       # the camera sees noisy positions
    return learn_from_frames(trace)


def learn_from_frames(trace: Trace) -> Trace:
    trace.step("keyframes")    # motion -> OMUs -> key frames
    trace.step("knoxels")      # key events as points of the conceptual space
    trace.step("projections")  # search projections from concrete to general for clusters
    trace.step("clusters")     # cluster knoxels, checked against relation prototypes
    trace.step("concepts")     # grounded concepts, in words
    return trace


@flow(name="learn", log_prints=False)
def learn(trace: Trace) -> Trace:
    return learn_steps(trace)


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
