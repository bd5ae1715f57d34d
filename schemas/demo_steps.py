"""EVALUATION ONLY: what the demonstrating robot did, as the simulator recorded it."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class DemoSteps(Table):
    """One row per executed demonstration step; tests compare the learner's OMUs against it."""

    demo: Series[int] = col("demonstration index, 0-based", ge=0)
    step: Series[int] = col("step index within the demonstration, 0-based", ge=0)
    action: Series[str] = col("stack | put | move", isin=["stack", "put", "move"])
    source_id: Series[str] = col("the object the robot carried")
    target_id: Series[str] = col("the object it was stacked on or put in; null for move", nullable=True)
    t_grasp: Series[float] = col("time the object was grasped (s since demo start)", ge=0)
    t_release: Series[float] = col("time the object was released (s)", ge=0)
    t_rest: Series[float] = col("time the object came to rest after release (s)", ge=0)
    succeeded: Series[bool] = col("the simulator's verdict that the step's relation holds at rest")
