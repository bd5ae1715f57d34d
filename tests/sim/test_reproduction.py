"""The reproduction scene: perception, exact scene, and the skills an executor reuses."""

from __future__ import annotations

import numpy as np
import pytest

from knoxel import schemas
from knoxel.sim import build_reproduction, perceive_scene, true_scene


@pytest.fixture(scope="module")
def world1(exp1):
    with build_reproduction(exp1) as w:
        yield w


@pytest.fixture(scope="module")
def world2(exp2):
    with build_reproduction(exp2) as w:
        yield w


@pytest.mark.parametrize("which", ["world1", "world2"])
def test_perceived_scene_puts_objects_at_their_desks(which, request, exp1, exp2):
    world = request.getfixturevalue(which)
    scenario = exp1 if which == "world1" else exp2
    seen = perceive_scene(world, scenario.vision.sigma, seed=3, n_frames=10)
    schemas.Scene.validate(seen)
    truth = true_scene(world)
    schemas.Scene.validate(truth)
    seen, truth = seen.set_index("object_id"), truth.set_index("object_id")
    for o in scenario.reproduction.objects:
        assert seen.loc[o.id].desk == o.desk
        d = scenario.desk(o.desk)
        exact = truth.loc[o.id]
        assert abs(exact.x - d.xy[0] - o.xy[0]) < 0.002 and abs(exact.y - d.xy[1] - o.xy[1]) < 0.002
        err = seen.loc[o.id, ["x", "y", "z"]].to_numpy(float) - exact[["x", "y", "z"]].to_numpy(float)
        assert np.all(np.abs(err) < 0.005), (o.id, err)
        assert seen.loc[o.id, "shape"] == o.shape and seen.loc[o.id].instance_of == o.instance_of


def test_perception_is_reproducible(world1, exp1):
    # the world is at rest (to a few hundredths of a mm), so the same seed gives the same measurements
    a = perceive_scene(world1, exp1.vision.sigma, seed=9, n_frames=5)
    b = perceive_scene(world1, exp1.vision.sigma, seed=9, n_frames=5)
    assert np.allclose(a[["x", "y", "z"]].to_numpy(float), b[["x", "y", "z"]].to_numpy(float), atol=1e-4)


def test_injected_fault_really_drops_the_object(world1):
    robot = world1.robot
    assert robot.desk == "desk2"
    picked = robot.pick("yellow_prism_r", then="red_prism_r")
    assert picked and robot.holding == "yellow_prism_r"
    placed = robot.place_on("yellow_prism_r", "red_prism_r", drop_at_fraction=0.5)
    assert not placed and placed.dropped and robot.holding is None
    assert not world1.is_on("yellow_prism_r", "red_prism_r", still=False)
    # it fell for real: it ends well below where it was carried, on the desk or the floor
    assert world1.bottom_of("yellow_prism_r") < world1.desk_top + 0.03


def test_executor_skills_between_desks(world2):
    """pick at one desk, drive, put into a pallet at another; then a move on the desk."""
    w, robot = world2, world2.robot
    assert robot.desk == "desk1"
    r = robot.drive_to("desk2")
    assert r and robot.desk == "desk2"
    assert robot.pick("cube_red_r")
    placed = robot.place_in("cube_red_r", "bright_pallet_a")
    assert placed and robot.desk == "desk1"
    assert w.is_in("cube_red_r", "bright_pallet_a")
    assert "cube_red_r" in w.contents("bright_pallet_a")
    assert robot.pick("cube_yellow_r")
    moved = robot.place_at("cube_yellow_r", "desk1", [0.0, -0.1])
    assert moved and w.is_at("cube_yellow_r", "desk1", [0.0, -0.1])
    # a skill that cannot apply says so without moving anything
    assert not robot.place_on("cube_blue_r", "cube_red_r")
