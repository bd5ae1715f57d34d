"""Flow `learn`: from the scenario's demonstrations to grounded concepts."""

from prefect import flow

from flows._trace import Trace


def learn_steps(trace: Trace) -> Trace:
    trace.step("simulate")     # the demonstrating robot acts (pybullet)
    trace.step("camera")       # the camera sees noisy positions
    trace.step("keyframes")    # motion -> OMUs -> key frames
    trace.step("knoxels")      # key events as points of the conceptual space
    trace.step("projections")  # search projections from concrete to general for clusters
    trace.step("clusters")     # cluster knoxels, checked against relation prototypes
    trace.step("concepts")     # grounded concepts, in words
    return trace


@flow(name="learn", log_prints=False)
def learn(trace: Trace) -> Trace:
    return learn_steps(trace)
