"""Parameters of the simulated world: the single place for their defaults."""

from __future__ import annotations

import hashlib

from pydantic import BaseModel, ConfigDict, Field


class SimParams(BaseModel):
    """Physics, robot motion and rendering parameters (SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # physics
    # Towers of five mixed shapes need both: at 120 Hz with 30 iterations, a third of five-level
    # towers set down exactly by hand (no robot) fell or kept creeping; at 120 Hz, 60 and 80
    # iterations still left one in 30 creeping (cylinder contacts rock); 240 Hz with 40
    # iterations left none in 32, at less cost than 120 Hz with 100 iterations.
    physics_hz: float = Field(240.0, gt=0, description="physics steps per simulated second")
    solver_iterations: int = Field(40, ge=1, description="constraint solver iterations per physics step")
    fast_rest: bool = Field(
        True, description="skip the contact solving of objects at rest and clear of the robot and of anything "
        "moving (knoxel.sim.rest); False: the reference, every step at full physics")
    rest_speed: float = Field(0.001, gt=0, description="below this speed (and rim spin speed) an object may rest unsimulated (m/s)")
    rest_after: float = Field(0.25, gt=0, description="an object rests unsimulated only after this long below rest_speed (s)")
    rest_margin: float = Field(0.05, gt=0, description="a resting object whose box comes this close to the robot's "
                               "(hand and load, links, base) or to a simulated object's box is simulated (m)")
    # Carries of experiment 2 measured 0.7 N median, 1.4 N at most, against grasp_force 60 N.
    ride_load: float = Field(0.25, gt=0, le=1, description="a load carried clear of everything moves with the hand "
                             "unsimulated once the grasp has held it below this fraction of grasp_force for rest_after "
                             "seconds (knoxel.sim.rest, RIDE)")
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
    # arm and gripper (the names the robot's code uses for what were bare numbers)
    reach_min: float = Field(0.28, gt=0, description="nearest horizontal reach of the hand from the arm base for top-down grasps (m)")
    reach_max: float = Field(0.76, gt=0, description="farthest horizontal reach of the hand from the arm base (m)")
    reach_angle: float = Field(75.0, gt=0, le=180, description="largest angle of a reached point off the base's heading (deg)")
    stand_spacing: float = Field(0.05, gt=0, description="spacing of the candidate working poses along a desk side (m)")
    turn_cost: float = Field(0.3, ge=0, description="base turning cost in choosing a working pose, per radian (m/rad)")
    path_margin: float = Field(0.02, ge=0, description="gap kept between the base footprint and a desk on base paths (m)")
    joint_speed: float = Field(1.2, gt=0, description="peak joint speed of joint-space arm moves (rad/s)")
    min_motion_time: float = Field(0.25, gt=0, description="shortest duration of a hand motion (s)")
    min_joint_time: float = Field(0.2, gt=0, description="shortest duration of a joint-space move or base drive (s)")
    grasp_below_top: float = Field(0.02, ge=0, description="how far below an object's top the fingers close (m)")
    grasp_descent_factor: float = Field(0.5, gt=0, le=1, description="hand speed of the final grasp descent over approach_speed")
    hand_margin: float = Field(0.01, ge=0, description="least gap kept between the hand and a neighbour taller than its underside at a grasp; closer, a cube or cylinder is gripped turned a quarter when that leaves more room (m)")
    finger_play: float = Field(0.015, ge=0, description="extra opening of each finger over the object's half width on approach (m)")
    finger_play_min: float = Field(0.006, ge=0, description="the least such extra opening, used where at finger_play neither hand yaw keeps the fingers clear of a neighbour taller than their tips (m)")
    finger_margin: float = Field(0.004, ge=0, description="least gap kept between the open fingers and a neighbour taller than their tips at a grasp (m)")
    # 5 mm: a held object lags the kinematically moved hand through the constraint's error
    # correction, 1.6 mm at 0.2 m/s (measured; more where the base turns the hand faster); an
    # object slipping out moves centimetres. A closing finger stops at real contact (distance 0).
    pad_touch: float = Field(0.005, gt=0, description="a held object's pad still touches it within this distance: "
                             "the grasp holds only while both pads do (m)")
    grasp_force: float = Field(60.0, gt=0, description="strongest force the grasp holds before it slips, its pads lose "
                               "touch and it breaks (N)")
    lift_min: float = Field(0.08, gt=0, description="least height a picked object is lifted by (m)")
    pause_before_release: float = Field(0.1, ge=0, description="the hand holds still this long before it opens (s)")
    grip_loosen: float = Field(0.003, ge=0, description="how far each finger opens on release (m)")
    retreat_rise: float = Field(0.08, ge=0, description="least rise of the hand after a release (m)")
    retreat_above_carry: float = Field(0.05, ge=0, description="the hand rises at least this far above the carry height after a release (m)")
    rest_confirm: float = Field(0.1, gt=0, description="a released object must stay still this long to count as at rest (s)")
    blind_settle: float = Field(
        1.5, ge=0, description="the learning robot's wait after a put-down, a fixed time: it reads no speed from the "
        "simulator (the demonstrator waits until the object's true speed is low) (s)")
    # timing of demonstrations
    start_rest: float = Field(1.5, ge=1.0, description="rest before the first demonstration step (s)")
    rest_time: float = Field(1.5, ge=1.0, description="rest of everything after each step once the object is still (s)")
    settle_speed: float = Field(0.005, gt=0, description="an object whose speed is below this is at rest (m/s)")
    max_settle: float = Field(3.0, gt=0, description="longest wait for an object to come to rest after release (s)")
    demo_attempts: int = Field(3, ge=1, description="performances of a demonstration before a failed one stops the run")
    demo_fault_attempts: int = Field(
        0, ge=0, description="for tests and demos: in this many first attempts of every demonstration, the first "
        "step's object is dropped halfway through its carry (a real fault, through the physics)")
    end_rest_margin: float = Field(0.1, ge=0, description="extra recorded time after the final rest of a demonstration (s)")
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
