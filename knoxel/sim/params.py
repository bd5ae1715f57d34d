"""Parameters of the simulated world: the single place for their defaults."""

from __future__ import annotations

import hashlib

from pydantic import BaseModel, ConfigDict, Field


class SimParams(BaseModel):
    """Physics, robot motion and rendering parameters (SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # physics
    physics_hz: float = Field(120.0, gt=0, description="physics steps per simulated second")
    solver_iterations: int = Field(30, ge=1, description="constraint solver iterations per physics step")
    gravity: float = Field(9.81, gt=0, description="gravity magnitude (m/s^2), pointing down -z")
    friction: float = Field(0.7, ge=0, description="lateral friction of objects, desks and gripper")
    object_density: float = Field(600.0, gt=0, description="density of cubes, cylinders and prisms (kg/m^3)")
    pallet_mass: float = Field(0.6, gt=0, description="mass of a pallet (kg)")
    # world layout
    desk_height: float = Field(0.75, gt=0, description="height of the desk top surface above the floor (m)")
    desk_thickness: float = Field(0.04, gt=0, description="thickness of the desk top plate (m)")
    pallet_wall: float = Field(0.01, gt=0, description="pallet wall and floor thickness (m)")
    # robot
    arm_mount_height: float = Field(0.70, gt=0, description="height of the arm's base on the mobile platform (m)")
    base_size: float = Field(0.40, gt=0, description="edge of the square mobile base footprint (m)")
    stand_off: float = Field(0.25, gt=0, description="distance from a desk edge to the arm base when working (m)")
    park_off: float = Field(0.75, gt=0, description="distance from the desk edge to the base when parked, on the far side from the camera (m)")
    carry_speed: float = Field(0.25, gt=0, le=0.6, description="peak speed of the hand and of a carried object (m/s)")
    approach_speed: float = Field(0.35, gt=0, description="peak hand speed when not carrying (m/s)")
    drive_speed: float = Field(0.6, gt=0, description="peak base speed when not carrying (m/s)")
    clearance: float = Field(0.06, gt=0, description="how far a carried object's bottom clears the tallest object it passes (m)")
    release_gap: float = Field(0.004, ge=0, description="gap between a carried object's bottom and its support when released (m)")
    grip_time: float = Field(0.3, gt=0, description="time to close or open the gripper (s)")
    ik_hz: float = Field(30.0, gt=0, description="rate at which the arm trajectory is solved with IK; joints are interpolated between (Hz)")
    robot_hits_objects: bool = Field(True, description="robot links collide with objects it does not carry")
    # timing of demonstrations
    start_rest: float = Field(1.5, ge=1.0, description="rest before the first demonstration step (s)")
    rest_time: float = Field(1.5, ge=1.0, description="rest of everything after each step once the object is still (s)")
    settle_speed: float = Field(0.005, gt=0, description="an object whose speed is below this is at rest (m/s)")
    max_settle: float = Field(3.0, gt=0, description="longest wait for an object to come to rest after release (s)")
    placement_jitter: float = Field(0.002, ge=0, description="std dev of a random xy offset of the demonstrator's placements (m)")
    # effect checks
    on_xy_tolerance: float = Field(0.02, gt=0, description="largest xy offset of a source centre from its target's for 'on' (m)")
    z_tolerance: float = Field(0.006, gt=0, description="largest error of a resting contact height (m)")
    at_tolerance: float = Field(0.02, gt=0, description="largest xy error of a 'move to' placement (m)")
    # camera rendering
    render_width: int = Field(320, ge=32, description="rendered image width (px)")
    render_height: int = Field(240, ge=32, description="rendered image height (px)")
    render_fov: float = Field(60.0, gt=0, lt=180, description="vertical field of view of the camera (deg)")
    camera_back: float = Field(0.5, description="camera distance in front of the desk centre along -y (m)")
    camera_up: float = Field(0.85, gt=0, description="camera height above the desk top (m)")
    min_pixels: int = Field(20, ge=1, description="fewer visible pixels than this: mean instead of median colour")


def derive_seed(seed: int, *keys: object) -> int:
    """A 63-bit seed derived deterministically from a scenario seed and labels."""
    text = "/".join([str(seed), *map(str, keys)]).encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "big") >> 1
