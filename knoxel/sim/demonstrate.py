"""The demonstrating robot performs every demonstration of a scenario in the simulator.

It is the teacher, so it may judge by the simulator's truth: after each step it checks that
the step's effect holds, and that the effects of its earlier steps still hold (a tower that
fell later). A demonstration with a failed step is performed again from its start layout, as
a person would re-record it, up to ``SimParams.demo_attempts`` times; only the attempt that
succeeded is recorded. One that never succeeds raises ``DemonstrationFailed``.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from knoxel.errors import KnoxelError
from knoxel.progress import progress
from knoxel.scenario import Move, Put, Scenario, Stack
from knoxel.sim.params import SimParams, derive_seed
from knoxel.sim.robot import Robot, SkillResult
from knoxel.sim.world import World, properties_rows

TRUE_POSE_COLUMNS = ["demo", "frame", "time", "object_id", "x", "y", "z", "yaw"]
OBJECT_COLUMNS = ["demo", "object_id", "desk", "shape", "instance_of", "size_x", "size_y", "size_z", "capacity",
                  "r", "g", "b"]
STEP_COLUMNS = ["demo", "step", "action", "source_id", "target_id", "t_grasp", "t_release", "t_rest", "succeeded",
                "held_at_end", "attempts"]


@dataclass
class SimRecord:
    """What the simulator recorded of the demonstrations (schemas.TruePoses, Objects, DemoSteps, BodyStates)."""

    true_poses: pd.DataFrame
    objects: pd.DataFrame
    demo_steps: pd.DataFrame
    body_states: pd.DataFrame

    @property
    def attempts(self) -> dict[int, int]:
        """Per demonstration: how many attempts it took (the recorded one is the last)."""
        d = self.demo_steps
        return {int(k): int(v) for k, v in d.groupby("demo")["attempts"].max().items()} if len(d) else {}


class DemonstrationFailed(KnoxelError):
    """A demonstration whose every attempt had a step that did not happen."""

    exit_code = 1

    def __init__(self, demo: int, step: int, what: str, attempts: int):
        super().__init__(f"demonstration {demo} step {step}: {what} (in all {attempts} attempts)")
        self.demo, self.step, self.what, self.attempts = demo, step, what, attempts


def build_demo_world(scenario: Scenario, demo_index: int, params: SimParams | None = None,
                     attempt: int = 0) -> World:
    """A fresh, settled world holding demonstration ``demo_index``'s layout and a parked robot.

    ``attempt`` > 0 draws a fresh seed (the demonstrator's jitter) for a re-recording."""
    params = params or SimParams()
    demo = scenario.demonstrations[demo_index]
    keys = ("demo", demo_index) if attempt == 0 else ("demo", demo_index, "attempt", attempt)
    world = World(scenario.desks, params, seed=derive_seed(scenario.seed, *keys))
    try:
        for o in demo.objects:
            world.add_object(o, demo.desk)
        Robot(world, demo.desk)
        world.settle(max_time=3.0)
    except Exception:
        world.close()
        raise
    return world


def step_parts(step) -> tuple[str, str, str | None]:
    """(action, source, target) of a scenario step."""
    if isinstance(step, Stack):
        return "stack", step.stack, step.onto
    if isinstance(step, Put):
        return "put", step.put, step.in_
    if isinstance(step, Move):
        return "move", step.move, None
    raise TypeError(f"unknown step {step!r}")  # pragma: no cover


def effect_holds(world: World, step, desk: str) -> bool:
    """By the simulator's truth: does the step's relation hold, its object at rest?"""
    action, src, tgt = step_parts(step)
    if action == "stack":
        return world.is_on(src, tgt)
    if action == "put":
        return world.is_in(src, tgt)
    return world.is_at(src, desk, step.to)


def run_step(robot: Robot, step, drop_at_fraction: float | None = None) -> tuple[str, str, str | None, SkillResult, SkillResult]:
    """Execute one scenario step with the robot: (action, source, target, pick result, place result).

    ``drop_at_fraction``: a real fault, the grasp released at that fraction of the carry."""
    action, src, tgt = step_parts(step)
    w = robot.world
    if action == "put":
        slot = w.free_slot(tgt, ignore=[src])
        then = slot if slot is not None else w.pose(tgt).xy
    elif action == "move":
        d = w.desks[w.object_desk(src)]
        then = [d.xy[0] + step.to[0], d.xy[1] + step.to[1]]
    else:
        then = w.face_centre(tgt)
    picked = robot.pick(src, then=then)
    if not picked:
        return action, src, tgt, picked, picked
    if action == "stack":
        placed = robot.place_on(src, tgt, drop_at_fraction)
    elif action == "put":
        placed = robot.place_in(src, tgt, drop_at_fraction)
    else:
        placed = robot.place_at(src, robot.world.object_desk(src), step.to, drop_at_fraction)
    return action, src, tgt, picked, placed


def _what(picked: SkillResult, placed: SkillResult, broken: list[int]) -> str:
    if not picked:
        return f"pick failed: {picked.note or 'object not lifted'}"
    if not placed:
        return f"place failed: {placed.note or 'effect does not hold'}"
    return "the effect of step " + ", ".join(map(str, broken)) + " no longer holds"


def _attempt(scenario: Scenario, demo_index: int, params: SimParams, attempt: int,
             advance=None) -> tuple[SimRecord, tuple[int, str] | None]:
    """One performance of a demonstration: its record and (step, what happened) of its first failed step."""
    demo = scenario.demonstrations[demo_index]
    failure = None
    with build_demo_world(scenario, demo_index, params, attempt) as world:
        robot = world.robot
        colours = world.perceived_colours([demo.desk])
        obj_rows = [dict(demo=demo_index, desk=world.object_desk(r["object_id"]), **r)
                    for r in properties_rows(world, colours)]
        t_origin = world.time
        world.start_recording(scenario.vision.fps, bodies=True)
        world.wait(params.start_rest)
        step_rows = []
        for k, step in enumerate(demo.steps):
            fault = 0.5 if k == 0 and attempt < params.demo_fault_attempts else None
            action, src, tgt, picked, placed = run_step(robot, step, fault)
            held = bool(picked) and bool(placed)
            step_rows.append(dict(
                demo=demo_index, step=k, action=action, source_id=src, target_id=tgt,
                t_grasp=(picked.t_grasp if picked.t_grasp is not None else picked.t_start) - t_origin,
                t_release=(placed.t_release if placed.t_release is not None else placed.t_end) - t_origin,
                t_rest=(placed.t_rest if placed.t_rest is not None else placed.t_end) - t_origin,
                succeeded=held))
            broken = [j for j in range(k) if not effect_holds(world, demo.steps[j], demo.desk)]
            if advance is not None:
                advance()
            if not held or broken:
                failure = (k, _what(picked, placed, broken))
                break
        robot.park()
        world.wait(max(0.0, params.rest_time - (world.time - max([r["t_rest"] + t_origin for r in step_rows], default=0))))
        world.wait(params.end_rest_margin)
        for r, step in zip(step_rows, demo.steps):
            r["held_at_end"] = effect_holds(world, step, demo.desk)
            r["attempts"] = attempt + 1
        if failure is None:
            broken = [r["step"] for r in step_rows if not r["held_at_end"]]
            if broken:
                failure = (broken[0], f"the effect of step {', '.join(map(str, broken))} no longer holds at the end")
        poses = world.stop_recording(demo_index)
        states = world.recorded_states
    record = SimRecord(poses[TRUE_POSE_COLUMNS], pd.DataFrame(obj_rows)[OBJECT_COLUMNS].astype({"capacity": "Int64"}),
                       pd.DataFrame(step_rows, columns=STEP_COLUMNS), states)
    return record, failure


def simulate_demonstration(scenario: Scenario, demo_index: int, params: SimParams | None = None,
                           advance=None) -> SimRecord:
    """Simulate one demonstration in its own world; frames are sampled at the scenario's fps.

    A failed attempt is discarded and the demonstration performed again from its start layout,
    up to ``params.demo_attempts`` attempts; raises ``DemonstrationFailed`` when none succeeds.
    ``advance()``, if given, is called after each step (a progress bar, ``knoxel.progress``)."""
    params = params or SimParams()
    failure = (0, "not attempted")
    for attempt in range(params.demo_attempts):
        record, failure = _attempt(scenario, demo_index, params, attempt, advance)
        if failure is None:
            return record
    raise DemonstrationFailed(demo_index, failure[0], failure[1], params.demo_attempts)


def simulate_demonstrations(scenario: Scenario, params: SimParams | None = None) -> SimRecord:
    """Simulate every demonstration of ``scenario``, each from its own layout in a fresh world."""
    with progress(sum(len(d.steps) for d in scenario.demonstrations), "simulating demonstrations") as advance:
        records = [simulate_demonstration(scenario, i, params, advance) for i in range(len(scenario.demonstrations))]
    return SimRecord(
        pd.concat([r.true_poses for r in records], ignore_index=True),
        pd.concat([r.objects for r in records], ignore_index=True),
        pd.concat([r.demo_steps for r in records], ignore_index=True),
        pd.concat([r.body_states for r in records], ignore_index=True),
    )
