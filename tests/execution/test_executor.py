"""The learning robot's executor in the real simulator (pybullet; no mocks).

True poses (``World.is_on`` / ``is_in``, ``final_truth``) are used here only to judge the
outcome, as an evaluator would; the executor itself sees only its camera and its gripper.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from knoxel import schemas
from knoxel.execution import ExecParams, execute_plan, free_spot, not_upright, on_floor, parse_place, scene_png
from knoxel.planning.errors import PlanningError
from knoxel.planning.problem import place_constant
from knoxel.sim import Body, World, build_reproduction, true_scene
from knoxel.sim.vision_params import VisionParams
from tests.execution.plans import EXP1_CONCEPTS, EXP1_PLAN, EXP2_CONCEPTS, RealReplanner, exp2_plan, plan_table


def _no_replan(scene, desk, holding):  # pragma: no cover - called only when a test fails
    raise AssertionError("an unexpected replan")


def _check_log(log: pd.DataFrame, world: World) -> None:
    schemas.ExecutionLog.validate(log)
    assert (np.diff(log.t_start.to_numpy()) >= 0).all() and (log.t_end >= log.t_start).all()
    for poses in log.poses:
        assert set(json.loads(poses)) == set(world.objects)


def _in_pallets(world: World) -> dict[str, list[str]]:
    return {p: sorted(world.contents(p)) for p, o in world.objects.items() if o.spec.shape == "pallet"}


# ---------------------------------------------------------------------------------- pure helpers
def test_place_names_parse_back_to_desk_and_xy():
    for desk, xy in [("desk1", (0.1, -0.05)), ("my_desk-2", (-0.25, 0.0)), ("d", (0.0, 0.3))]:
        got_desk, got_xy = parse_place(f"{desk}_{place_constant(xy)}")
        assert got_desk == desk and np.allclose(got_xy, xy)
    for bad in ("desk1", "desk1_place_x10", "desk1_place_xm0_y5"):
        with pytest.raises(ValueError):
            parse_place(bad)


def test_free_spot_and_floor_rules(exp1):
    with World(exp1.desks) as world:
        rows = [dict(object_id=i, desk="desk2", size_x=0.05, size_y=0.05, size_z=0.05, x=2.5 + dx, y=dy, z=z)
                for i, dx, dy, z in [("a", 0.0, 0.0, 0.775), ("b", 0.2, -0.1, 0.775), ("c", 0.1, 0.1, 0.025),
                                     ("d", -0.1, 0.0, 0.76), ("e", 0.2, -0.1, 0.825)]]
        scene = pd.DataFrame(rows)
        assert on_floor(scene, world.desk_top, 0.05) == ["c"]
        assert not_upright(scene, world.desk_top, 0.012, 0.05) == ["d"]
        xy = free_spot(scene, world.desks, "desk2", "c", (2.5, 1.0), clearance=0.04, margin=0.08)
        assert xy is not None
        for r in rows:
            if r["object_id"] != "c":
                assert max(abs(2.5 + xy[0] - r["x"]), abs(xy[1] - r["y"])) >= 0.05 + 0.04 - 1e-9
        assert abs(xy[0]) <= 0.5 - 0.08 and abs(xy[1]) <= 0.35 - 0.08


# ---------------------------------------------------------------------------------- experiment 1
def test_experiment1_hand_plan_is_executed_and_seen(exp1):
    with build_reproduction(exp1) as world:
        robot = world.robot
        before = scene_png(world, ["desk1", "desk2"])
        result = execute_plan(Body(world, robot), plan_table(EXP1_PLAN), _no_replan, ExecParams(),
                              exp1.vision.sigma, exp1.seed, exp1.vision.fps)
        log = result.log
        _check_log(log, world)
        assert result.completed and result.failure == "" and result.replans == 0 and result.left_out == ()
        assert len(log) == len(EXP1_PLAN) and log.observed.all() and (log.attempt == 0).all()
        assert log.action.tolist() == [a for a, _ in EXP1_PLAN]
        assert log.robot_desk.tolist()[:3] == ["desk1", "desk1", "desk2"] and log.robot_desk.iloc[-1] == "desk2"
        # the goal holds on the simulator's exact poses, and nothing else was stacked
        assert world.is_on("yellow_prism_r", "green_prism_r") and world.is_on("red_prism_r", "yellow_prism_r")
        assert not any(world.is_on("blue_prism_r", o) for o in world.objects if o != "blue_prism_r")
        schemas.Scene.validate(result.final_scene)
        final_truth = true_scene(world)
        schemas.Scene.validate(final_truth)
        truth = final_truth.set_index("object_id")
        assert truth.loc["green_prism_r", "desk"] == "desk2"  # fetched from desk1
        seen = result.final_scene.set_index("object_id")
        # the camera measures a top face's centre: a prism's is its triangle's centroid, a sixth of its
        # height off the bounding-box centre the truth reports
        faces = np.array([[*world.face_centre(o), world.pose(o).z] for o in seen.index])
        assert np.allclose(seen[["x", "y", "z"]].to_numpy(float), faces, atol=0.006)
        # before / after pictures: two desk views side by side
        after = scene_png(world)
        for png in (before, after):
            img = Image.open(io.BytesIO(png))
            assert img.format == "PNG" and img.mode == "RGB"
            assert img.size == (2 * world.params.render_width, world.params.render_height)
        a = np.asarray(Image.open(io.BytesIO(before)), float)
        b = np.asarray(Image.open(io.BytesIO(after)), float)
        assert a.std() > 5 and np.abs(a - b).mean() > 0.1  # not blank, and the scene changed


def test_object_on_the_floor_is_left_out_of_the_replan(exp1):
    """A step whose effect is not seen triggers a replan (the real planner) from the perceived
    scene; an object lying on the floor is out of reach and left out of it, with a note."""
    with build_reproduction(exp1) as world:
        robot = world.robot
        # set the stage with the robot's own skills: the blue prism goes over the desk edge onto the floor
        assert robot.pick("blue_prism_r")
        robot.place_at("blue_prism_r", "desk1", [0.0, -0.42])
        world.settle(3.0)
        assert world.pose("blue_prism_r").z < 0.1
        robot.drive_to("desk2")
        replan = RealReplanner(exp1, EXP1_CONCEPTS)
        # a wrong first plan: the robot holds nothing, so the effect cannot show
        bad = plan_table([("place-on", ["yellow_prism_r", "red_prism_r", "desk2"])])
        # the paper's camera (eq. 2) sees every object: the floor beside a desk is out of every desk
        # camera's view, so the measured camera would not see the prism at all (the rule under test
        # is what the executor does with an object it sees there)
        body = Body(world, robot, VisionParams(model="eq2"))
        result = execute_plan(body, bad, replan, ExecParams(), exp1.vision.sigma, exp1.seed)
        log = result.log
        _check_log(log, world)
        assert not log.observed.iloc[0] and "not holding" in log.note.iloc[0]
        assert "on the floor" in log.note.iloc[0] and "blue_prism_r" in log.note.iloc[0]
        assert result.replans == 1 and len(replan.calls) == 1
        scene, desk, holding = replan.calls[0]
        assert "blue_prism_r" not in set(scene.object_id) and desk == "desk2" and holding is None
        assert (log.attempt == 1).sum() == len(log) - 1 and log[log.attempt == 1].observed.all()
        assert result.completed and result.left_out == ("blue_prism_r",)
        assert world.is_on("yellow_prism_r", "green_prism_r") and world.is_on("red_prism_r", "yellow_prism_r")
        # perception still reports the object on the floor (at the nearest desk), it does not crash
        floor = result.final_scene.set_index("object_id").loc["blue_prism_r"]
        assert floor.z < 0.1 and floor.desk == "desk1"


def test_failures_end_without_raising(exp1):
    with build_reproduction(exp1) as world:
        bad = plan_table([("place-on", ["yellow_prism_r", "red_prism_r", "desk2"])])
        # no replans allowed
        r0 = execute_plan(Body(world, world.robot), bad, _no_replan, ExecParams(max_replans=0), exp1.vision.sigma, 1)
        assert not r0.completed and "replans exhausted" in r0.failure and r0.replans == 0
        assert len(r0.log) == 1 and not r0.log.observed.iloc[0] and "FAILED" in r0.log.note.iloc[0]

        # a replanner that finds no plan (its expected failure; any other exception propagates)
        def broken(scene, desk, holding):
            raise PlanningError([1], "no plan today")

        r1 = execute_plan(Body(world, world.robot), bad, broken, ExecParams(), exp1.vision.sigma, 2)
        assert not r1.completed and "replan failed" in r1.failure and "no plan today" in r1.log.note.iloc[-1]
        schemas.ExecutionLog.validate(r1.log)
        schemas.Scene.validate(r1.final_scene)


# ---------------------------------------------------------------------------------- experiment 2
@pytest.mark.slow  # experiment 2's whole plan and a replan, executed: 30 s
def test_experiment2_injected_fault_is_seen_and_replanned(exp2):
    """All eight placements of a hand-written plan; the last one drops the cube for real half-way.
    The camera sees it is not in the pallet, the real planner plans the rest, and the goal holds."""
    steps = exp2_plan()
    fault = len(steps) - 1
    assert steps[fault] == ("place-in", ["cube_yellow_r", "bright_pallet_a", "desk1"])
    with build_reproduction(exp2) as world:
        replan = RealReplanner(exp2, EXP2_CONCEPTS)
        result = execute_plan(Body(world, world.robot), plan_table(steps), replan, ExecParams(fault_step=fault),
                              exp2.vision.sigma, exp2.seed, exp2.vision.fps)
        log = result.log
        _check_log(log, world)
        first = log[log.attempt == 0]
        assert len(first) == len(steps) and first.observed.iloc[:-1].all()
        failed = first.iloc[-1]
        assert not failed.observed and "fault injected" in failed.note and "not seen in bright_pallet_a" in failed.note
        assert "replanned (attempt 1" in failed.note
        # the dropped cube really fell: seen well below where it was carried after the pick
        carried = json.loads(first.iloc[-2].poses)["cube_yellow_r"][2]
        dropped = json.loads(failed.poses)["cube_yellow_r"][2]
        assert dropped < carried - 0.05
        again = log[log.attempt == 1]
        assert result.replans == 1 and len(again) >= 2 and again.observed.all()
        assert again.note.iloc[0].startswith("replan 1")
        assert "cube_yellow_r" in set(a[0] for a in again.arguments)
        assert result.completed and result.failure == ""
        contents = _in_pallets(world)
        assert len(contents["bright_pallet_a"]) == 4 and len(contents["dark_pallet_b"]) == 4
        assert all(world.objects[o].spec.shape == "cube" for o in contents["bright_pallet_a"])
        assert all(world.objects[o].spec.shape == "cylinder" for o in contents["dark_pallet_b"])
        assert all(world.is_in(o, p) for p, objs in contents.items() for o in objs)  # at rest, in place


def test_a_cube_whose_pick_missed_is_picked_again_with_the_hand_turned_45_degrees(exp2):
    """The camera gives no yaw. The first pick of a cube is aimed 5 cm beside it (a real miss); the
    replanned pick of the same cube turns the hand 45 degrees (``ExecParams.repick_turn``) and holds
    it. The turn is read from pybullet: the hand link's yaw against the cube's, modulo a quarter."""
    import pybullet as p

    with build_reproduction(exp2) as world:
        calls = []

        def again(scene, desk, holding):
            calls.append(desk)
            return plan_table([("pick", ["cube_red_r", desk])])

        plan = plan_table([("move", ["desk1", "desk2"]), ("pick", ["cube_red_r", "desk2"])])
        result = execute_plan(Body(world, world.robot), plan, again, ExecParams(fault_aim_offset=0.05),
                              exp2.vision.sigma, exp2.seed, exp2.vision.fps)
        log = result.log
        _check_log(log, world)
        missed = log[(log.attempt == 0) & (log.action == "pick")].iloc[0]
        assert not missed.observed and "skill missed" in missed.note
        repick = log[log.attempt == 1].iloc[0]
        assert repick.observed and "hand turned 45 deg" in repick.note
        assert result.completed and result.replans == 1 and calls
        r = world.robot
        assert r.holding == "cube_red_r"
        hand = p.getEulerFromQuaternion(p.getLinkState(r.arm, r.tcp_link, physicsClientId=world.client)[1])[2]
        rel = (hand - world.pose("cube_red_r").yaw) % (np.pi / 2)
        assert min(rel, np.pi / 2 - rel) == pytest.approx(np.pi / 4, abs=0.1)


def test_experiment1_pick_aimed_5_cm_off_misses_and_the_robot_recovers(exp1):
    """The first pick is aimed 5 cm beside the perceived prism (``fault_aim_offset``): the fingers
    close on nothing for real, the robot feels it holds nothing, looks again, replans with the
    real planner and still reaches the goal (judged here by the simulator's truth)."""
    with build_reproduction(exp1) as world:
        replan = RealReplanner(exp1, EXP1_CONCEPTS)
        z0 = world.pose("green_prism_r").z
        result = execute_plan(Body(world, world.robot), plan_table(EXP1_PLAN), replan,
                              ExecParams(fault_aim_offset=0.05), exp1.vision.sigma, exp1.seed, exp1.vision.fps)
        log = result.log
        _check_log(log, world)
        missed = log[(log.attempt == 0) & (log.action == "pick")].iloc[0]
        assert not missed.observed and "fault injected: pick aimed" in missed.note
        assert "skill missed" in missed.note and "not holding green_prism_r" in missed.note
        assert json.loads(missed.poses)["green_prism_r"][2] < z0 + 0.01  # seen where it stood: not lifted
        assert 1 <= result.replans <= ExecParams().max_replans and len(replan.calls) == result.replans
        assert log[log.attempt == result.replans].observed.all()
        assert result.completed and result.failure == ""
        assert world.is_on("yellow_prism_r", "green_prism_r") and world.is_on("red_prism_r", "yellow_prism_r")
