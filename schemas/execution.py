"""What the learning robot did and saw while executing the plan."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class ExecutionLog(Table):
    """One row per executed plan step (replans add rows; ``attempt`` tells them apart)."""

    attempt: Series[int] = col("0 for the first plan, +1 for each replan", ge=0)
    step: Series[int] = col("step index within the attempt's plan", ge=0)
    action: Series[str] = col("PDDL action name")
    arguments: Series[object] = col("list of PDDL object names")
    t_start: Series[float] = col("simulated time the step started (s since execution start)", ge=0)
    t_end: Series[float] = col("simulated time the step ended (s)", ge=0)
    robot_desk: Series[str] = col("the desk the robot is at after the step")
    observed: Series[bool] = col("the step's effect was seen by the robot's own camera")
    poses: Series[str] = col("JSON: object id -> perceived [x, y, z] after the step (m)")
    note: Series[str] = col("what went wrong and what was done about it; '' when nothing")
