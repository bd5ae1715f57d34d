"""Object positions over time: what the camera reports, and the simulator's truth."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class Frames(Table):
    """What the simulated camera delivers: one row per frame and object (eq. 2 noise included)."""

    demo: Series[int] = col("demonstration index, 0-based, in scenario order", ge=0)
    frame: Series[int] = col("camera frame index within the demonstration, 0-based", ge=0)
    time: Series[float] = col("time since the demonstration started (s)", ge=0)
    object_id: Series[str] = col("the recognised object's id")
    x: Series[float] = col("perceived position, world frame (m)")
    y: Series[float] = col("perceived position, world frame (m)")
    z: Series[float] = col("perceived position of the object's centre, world frame (m)")


class TruePoses(Frames):
    """EVALUATION ONLY: the simulator's exact object centres at each camera frame.

    Same columns as ``Frames`` without noise; the camera stage samples from it. No learning
    stage may read it.
    """

    yaw: Series[float] = col("rotation about world z (rad)")
