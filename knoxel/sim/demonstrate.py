"""The demonstrating robot performs every demonstration of a scenario in the simulator."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from knoxel.progress import progress
from knoxel.scenario import Move, Put, Scenario, Stack
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.robot import Robot, SkillResult
from knoxel.sim.world import World, properties_rows

TRUE_POSE_COLUMNS = ["demo", "frame", "time", "object_id", "x", "y", "z", "yaw"]
OBJECT_COLUMNS = ["demo", "object_id", "desk", "shape", "instance_of", "size_x", "size_y", "size_z", "capacity",
                  "r", "g", "b"]
STEP_COLUMNS = ["demo", "step", "action", "source_id", "target_id", "t_grasp", "t_release", "t_rest", "succeeded"]


@dataclass
class SimRecord:
    """What the simulator recorded of the demonstrations (schemas.TruePoses, Objects, DemoSteps)."""

    true_poses: pd.DataFrame
    objects: pd.DataFrame
    demo_steps: pd.DataFrame


def build_demo_world(scenario: Scenario, demo_index: int, params: SimParams | None = None) -> World:
    """A fresh, settled world holding demonstration ``demo_index``'s layout and a parked robot."""
    params = params or SimParams()
    demo = scenario.demonstrations[demo_index]
    world = World(scenario.desks, params, seed=derive_seed(scenario.seed, "demo", demo_index))
    try:
        for o in demo.objects:
            world.add_object(o, demo.desk)
        Robot(world, demo.desk)
        world.settle(max_time=3.0)
    except Exception:
        world.close()
        raise
    return world


def run_step(robot: Robot, step) -> tuple[str, str, str | None, SkillResult, SkillResult]:
    """Execute one scenario step with the robot: (action, source, target, pick result, place result)."""
    if isinstance(step, Stack):
        action, src, tgt = "stack", step.stack, step.onto
    elif isinstance(step, Put):
        action, src, tgt = "put", step.put, step.in_
    elif isinstance(step, Move):
        action, src, tgt = "move", step.move, None
    else:  # pragma: no cover
        raise TypeError(f"unknown step {step!r}")
    w = robot.world
    if action == "put":
        slot = w.free_slot(tgt, ignore=[src])
        then = slot if slot is not None else w.pose(tgt).xy
    elif action == "move":
        d = w.desks[w.object_desk(src)]
        then = [d.xy[0] + step.to[0], d.xy[1] + step.to[1]]
    else:
        then = w.pose(tgt).xy
    picked = robot.pick(src, then=then)
    if not picked:
        return action, src, tgt, picked, picked
    if action == "stack":
        placed = robot.place_on(src, tgt)
    elif action == "put":
        placed = robot.place_in(src, tgt)
    else:
        placed = robot.place_at(src, robot.world.object_desk(src), step.to)
    return action, src, tgt, picked, placed


def simulate_demonstration(scenario: Scenario, demo_index: int, params: SimParams | None = None,
                           advance=None) -> SimRecord:
    """Simulate one demonstration in its own world; frames are sampled at the scenario's fps.

    ``advance()``, if given, is called after each step (a progress bar, ``knoxel.progress``)."""
    params = params or SimParams()
    demo = scenario.demonstrations[demo_index]
    with build_demo_world(scenario, demo_index, params) as world:
        robot = world.robot
        colours = world.perceived_colours([demo.desk])
        obj_rows = [dict(demo=demo_index, desk=world.object_desk(r["object_id"]), **r)
                    for r in properties_rows(world, colours)]
        t_origin = world.time
        world.start_recording(scenario.vision.fps)
        world.wait(params.start_rest)
        step_rows = []
        for k, step in enumerate(demo.steps):
            action, src, tgt, picked, placed = run_step(robot, step)
            step_rows.append(dict(
                demo=demo_index, step=k, action=action, source_id=src, target_id=tgt,
                t_grasp=(picked.t_grasp if picked.t_grasp is not None else picked.t_start) - t_origin,
                t_release=(placed.t_release if placed.t_release is not None else placed.t_end) - t_origin,
                t_rest=(placed.t_rest if placed.t_rest is not None else placed.t_end) - t_origin,
                succeeded=bool(picked) and bool(placed)))
            if advance is not None:
                advance()
        robot.park()
        world.wait(max(0.0, 1.5 - (world.time - max([r["t_rest"] + t_origin for r in step_rows], default=0))))
        world.wait(0.1)
        poses = world.stop_recording(demo_index)
    return SimRecord(poses[TRUE_POSE_COLUMNS], pd.DataFrame(obj_rows)[OBJECT_COLUMNS].astype({"capacity": "Int64"}),
                     pd.DataFrame(step_rows, columns=STEP_COLUMNS))


def simulate_demonstrations(scenario: Scenario, params: SimParams | None = None) -> SimRecord:
    """Simulate every demonstration of ``scenario``, each from its own layout in a fresh world."""
    with progress(sum(len(d.steps) for d in scenario.demonstrations), "simulating demonstrations") as advance:
        records = [simulate_demonstration(scenario, i, params, advance) for i in range(len(scenario.demonstrations))]
    return SimRecord(
        pd.concat([r.true_poses for r in records], ignore_index=True),
        pd.concat([r.objects for r in records], ignore_index=True),
        pd.concat([r.demo_steps for r in records], ignore_index=True),
    )
