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


class _States(Table):
    """Every movable body's state at each recorded frame: the objects and the robot's bodies, as
    the physics left them (the camera stage renders them again; ``knoxel view`` replays them)."""

    frame: Series[int] = col("recorded frame index, 0-based (as in true_poses)", ge=0)
    time: Series[float] = col("time since the recording started (s)", ge=0)
    body: Series[str] = col("the object's id, or robot<k>: the k-th other movable body (robot base, arm) in creation order")
    x: Series[float] = col("base position, world frame (m)")
    y: Series[float] = col("base position, world frame (m)")
    z: Series[float] = col("base position, world frame (m)")
    qx: Series[float] = col("base orientation quaternion, x")
    qy: Series[float] = col("base orientation quaternion, y")
    qz: Series[float] = col("base orientation quaternion, z")
    qw: Series[float] = col("base orientation quaternion, w")
    joints: Series[object] = col("list of the body's joint positions by joint index (rad or m); empty for an object")


class BodyStates(_States):
    """EVALUATION ONLY: every movable body's state at each recorded frame of every demonstration."""

    demo: Series[int] = col("demonstration index, 0-based, in scenario order", ge=0)


class ReproductionStates(_States):
    """EVALUATION ONLY: every movable body's state at each recorded frame while the learning robot executes."""
