"""Parameters of the learning robot's executor: the single place for their defaults."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

LOOK_FRAMES = {"rendered": 3, "eq2": 10}  # frames per look of each camera (VisionParams.model) when n_frames is none


class ExecParams(BaseModel):
    """How the learning robot executes a plan, checks it by perception, and recovers.

    ``fault_step`` / ``fault_fraction`` inject a real fault (for tests and demos): at that plan
    step of the *first* plan (a ``place-*`` step; if the step is another action, the first
    ``place-*`` step after it) the grasp is released at ``fault_fraction`` of the carry, and
    the object falls through the physics (``Robot.place_*(drop_at_fraction=...)``).
    ``fault_camera_offset`` injects a perception error that the physics acts on: every look of
    the learning robot sees every object shifted by that offset, as a camera whose extrinsic
    calibration is off would. Relations between objects look right; a place of the desk (an
    ``at`` goal) is reached in the shifted frame, so the robot sees the goal holding where, by
    the simulator's truth, the object stands the offset away (a run the truth must fail).
    ``fault_aim_offset`` injects a real miss: the *first* plan's first pick is aimed that far
    along world +y beside where the camera perceived the object (the robot still believes it
    aimed there). At a desk side facing +-y the fingers close along x, so 5 cm puts the object
    beside the pads: the gripper closes on nothing, holds nothing, and the robot must see that
    and recover. (Along the fingers' axis the same offset lands a finger on the object and
    knocks it over: a real outcome too, but one no replan can undo.)
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    max_replans: int = Field(3, ge=0, description="how many times the robot may replan after an effect it did not see")
    repick_turn: float = Field(
        45.0, ge=0, le=90,
        description="after a pick of a cube closed on nothing, the next pick of it turns the hand this much (deg; "
        "back again after another miss): the camera gives no yaw, and a cube lying turned 45 degrees is 7.8 cm "
        "across a square grip, wider than the open fingers leave room for",
    )
    n_frames: int | None = Field(
        None, ge=1, description="camera frames averaged per look at the scene (one look after every step); none: the "
        "camera's own, 3 for the measured camera (frames of a still scene differ by depth noise only: 3 and 10 frames "
        "both gave 1.1 mm median error on experiment 2's new scene) and 10 for eq2's true centres plus noise")
    fault_step: int | None = Field(
        None, ge=0,
        description="index of the first plan's step at which the carried object is dropped mid-carry (None: no fault)",
    )
    fault_aim_offset: float | None = Field(
        None, description="for tests and demos: the first plan's first pick aims this far (m, along world +y) beside "
        "the perceived object (None: no fault)",
    )
    fault_fraction: float = Field(0.5, ge=0.0, le=1.0, description="fraction of the carry above the desk at which it is dropped")
    fault_camera_offset: tuple[float, float, float] | None = Field(
        None,
        description="injected perception fault: a miscalibrated camera, this [dx, dy, dz] (m) added to every position "
        "the learning robot perceives while it executes (None: no fault)",
    )
    settle_time: float = Field(
        3.0, ge=0, description="longest wait for everything to come to rest before looking again after a failure (s)",
    )
    contact_tolerance: float = Field(
        0.012, gt=0,
        description="largest perceived gap between an object's bottom and the desk top for 'stands on the desk' (m); "
        "the 'on' prototype's semi-axis in gap_z",
    )
    lift_min: float = Field(0.03, gt=0, description="a picked object must be seen this much higher than before the pick (m)")
    floor_margin: float = Field(
        0.05, gt=0,
        description="an object perceived with its bottom this far below the desk top is on the floor: out of reach (m)",
    )
    free_clearance: float = Field(
        0.04, ge=0, description="gap kept between footprints when choosing a free spot on a desk (place-on-desk) (m)",
    )
    free_margin: float = Field(0.08, ge=0, description="distance of a chosen free spot from the desk's edges (m)")


def frames_per_look(n_frames: int | None, camera: str) -> int:
    """``ExecParams.n_frames``, or the default of ``camera`` (``VisionParams.model``) when it is none."""
    return n_frames if n_frames is not None else LOOK_FRAMES[camera]
