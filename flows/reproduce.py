"""Flow `reproduce`: plan the learned concepts in the new scene, execute, check the outcome."""

from prefect import flow

from knoxel.flows._trace import Trace


def reproduce_steps(trace: Trace) -> Trace:
    trace.step("scene")    # the learning robot perceives the new scene
    trace.step("domain")   # the PDDL world model
    trace.step("problem")  # initial state from perception, goals from concepts (F3/F4)
    trace.step("plan")     # a real planner, the plan validated
    trace.step("execute")  # the learning robot carries it out, checking each effect
    trace.step("outcome")  # does the goal hold: perceived and true
    return trace


@flow(name="reproduce", log_prints=False)
def reproduce(trace: Trace) -> Trace:
    return reproduce_steps(trace)
