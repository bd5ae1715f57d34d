"""The learning robot acts on its own perception (issue 11, point 5), in the real simulator.

The executor's only handle on the world is a ``knoxel.sim.Body``: no attribute of it is the
physics world, the robot or a true pose, and its skills go where the caller says the camera saw
things. The exact poses used here judge the outcome only.
"""

from __future__ import annotations

import inspect

import numpy as np
import pandas as pd
import pytest

import knoxel.execution.executor as executor_module
from knoxel.execution import targets
from knoxel.sim import Body, Robot, World, build_reproduction, perceive_scene
from knoxel.sim.world import SimObject


def test_the_body_holds_no_handle_to_the_world_or_true_poses(exp1):
    with build_reproduction(exp1) as world:
        body = Body(world, world.robot)
        for name in dir(body):
            if name.startswith("_"):
                continue
            value = getattr(body, name)
            assert not isinstance(value, (World, Robot, SimObject)), name
        assert not any(hasattr(body, n) for n in ("world", "robot", "pose", "poses", "objects"))
    # the executor's source names neither the world's true-pose API nor the robot class
    src = inspect.getsource(executor_module)
    for word in ("World", "Robot", ".pose(", "true_scene", "is_on(", "is_in("):
        assert word not in src, word


def test_skills_go_where_the_camera_says_not_where_things_are(exp1):
    """A perceived target 15 mm off the truth: the object lands 15 mm off (by the exact poses)."""
    with build_reproduction(exp1) as world:
        body = Body(world, world.robot)
        body.drive_to("desk2")
        scene = perceive_scene(world, 0.0, seed=1, n_frames=2)
        src, tgt = "yellow_prism_r", "red_prism_r"
        top = targets.clear_top(scene, "desk2", body.desk_top, exclude=(src,))
        act = body.pick(src, targets.centre(scene, src), top, targets.neighbours(scene, "desk2", (src,)),
                        then=targets.centre(scene, tgt)[:2])
        assert act.started and body.holding == src
        shift = np.array([0.015, 0.0])
        aim = targets.centre(scene, tgt)[:2] + shift
        act = body.place_on(src, tgt, aim, targets.top(scene, tgt), top)
        assert act.started and not act.dropped and body.holding is None
        landed = world.pose(src).xy - world.pose(tgt).xy
        assert np.linalg.norm(landed - shift) < 0.004, landed
        assert not hasattr(act, "ok")  # the robot is not told whether its effect holds


def test_a_pallet_slot_is_chosen_from_the_perceived_contents(exp2):
    """The learning robot fills a pallet by what it sees in it: its capacity, then full."""
    with build_reproduction(exp2) as world:
        body = Body(world, world.robot)
        pallet = "dark_pallet_b"
        cylinders = [o for o, so in world.objects.items() if so.spec.shape == "cylinder"]
        placed = 0
        for k, obj in enumerate(cylinders):
            scene = perceive_scene(world, 0.0033, seed=10 + k, n_frames=5)
            slot = targets.pallet_slot(scene, pallet, body.pallet_wall)
            if slot is None:
                break
            desk = str(scene.set_index("object_id").loc[obj, "desk"])
            top = targets.clear_top(scene, desk, body.desk_top, exclude=(obj,))
            assert body.pick(obj, targets.centre(scene, obj), top, targets.neighbours(scene, desk, (obj,)),
                             then=slot[0]).started
            pdesk = str(scene.set_index("object_id").loc[pallet, "desk"])
            assert body.place_in(obj, pallet, slot[0], slot[1],
                                 targets.clear_top(scene, pdesk, body.desk_top, exclude=(obj,))).started
            placed += 1
        capacity = world.objects[pallet].spec.capacity
        assert placed == capacity and len(cylinders) > capacity
        assert len(world.contents(pallet)) == capacity and all(world.is_in(o, pallet) for o in world.contents(pallet))


@pytest.mark.parametrize("capacity", range(1, 13))
def test_the_learning_robot_sees_a_pallet_of_any_capacity_fill_and_then_full(capacity):
    """Perceived scenes (3 mm noise on every centre): each free slot it chooses is a new one, clear of
    the objects already seen inside, until exactly ``capacity`` are in; then it sees the pallet full."""
    from knoxel.sim.trials import SIZE_RANGE, pallet_size

    rng = np.random.default_rng(capacity)
    size = pallet_size(capacity)
    wall, desk_top, edge = 0.01, 0.75, SIZE_RANGE[1]
    rows = [dict(object_id="p", desk="d", shape="pallet", size_x=size[0], size_y=size[1], size_z=size[2],
                 capacity=capacity, x=0.1, y=-0.05, z=desk_top + size[2] / 2)]
    for k in range(capacity):
        scene = pd.DataFrame(rows)
        scene[["x", "y", "z"]] += rng.normal(0, 0.003, (len(rows), 3))
        slot = targets.pallet_slot(scene, "p", wall)
        assert slot is not None, f"seen full with {k} of {capacity}"
        xy, floor = slot
        assert abs(floor - (desk_top + wall)) < 0.02
        # inside the walls with room for the object, and clear of every object already in
        assert abs(xy[0] - 0.1) + edge / 2 <= size[0] / 2 - wall + 1e-9
        assert abs(xy[1] + 0.05) + edge / 2 <= size[1] / 2 - wall + 1e-9
        for r in rows[1:]:
            assert max(abs(xy[0] - r["x"]), abs(xy[1] - r["y"])) >= edge
        rows.append(dict(object_id=f"c{k}", desk="d", shape="cube", size_x=edge, size_y=edge, size_z=edge,
                         capacity=None, x=float(xy[0]), y=float(xy[1]), z=desk_top + wall + edge / 2))
    scene = pd.DataFrame(rows)
    scene[["x", "y", "z"]] += rng.normal(0, 0.003, (len(rows), 3))
    assert targets.pallet_slot(scene, "p", wall) is None


@pytest.mark.parametrize("side", [(0.10, 0.0), (0.0, 0.10)])
def test_a_grasp_beside_a_tower_keeps_the_hand_clear_of_it(side):
    """A cube 10 cm from a two-cube tower, once along each desk axis: the Panda hand is 21 cm long
    along its fingers, so gripped with the fingers towards the tower its end would hit the tower's
    top. The learning robot, by what it perceives, grips the cube turned the other way: the tower's
    top cube does not move (pybullet's own base positions)."""
    from knoxel.scenario import Desk, SceneObject
    import pybullet as p

    with World([Desk(id="d1", xy=[0.0, 0.0])], seed=3) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.8, 0.1, 0.1], xy=[0.0, 0.0]), "d1")
        for k, oid in enumerate(("t0", "t1")):
            w.add_object(SceneObject(id=oid, shape="cube", size=0.05, rgb=[0.1, 0.2, 0.8], xy=[side[0], side[1]]), "d1")
        top = w.objects["t1"].body
        p.resetBasePositionAndOrientation(top, [side[0], side[1], w.desk_top + 0.075 + 0.001], [0, 0, 0, 1],
                                          physicsClientId=w.client)
        robot = Robot(w, "d1", jitter=0.0)
        w.settle(max_time=1.0)
        before = np.array(p.getBasePositionAndOrientation(top, physicsClientId=w.client)[0])
        assert before[2] > w.desk_top + 0.07  # the tower stands before the grasp
        body = Body(w, robot)
        scene = perceive_scene(w, 0.0, seed=1, n_frames=2)
        act = body.pick("c", targets.centre(scene, "c"), targets.clear_top(scene, "d1", body.desk_top, ("c",)),
                        targets.neighbours(scene, "d1", ("c",)))
        assert act.started and body.holding == "c"
        after = np.array(p.getBasePositionAndOrientation(top, physicsClientId=w.client)[0])
        assert np.linalg.norm(after - before) < 0.003, after - before


def test_the_learning_robot_waits_a_fixed_time_not_on_the_true_speed(exp1, monkeypatch):
    """Issue 19, point 3: a put-down through the Body never asks the simulator whether the object is
    still while it waits (``World.is_still``, what the demonstrator's wait reads, is counted), and it waits
    ``SimParams.blind_settle`` after the hand is clear."""
    with build_reproduction(exp1) as world:
        body = Body(world, world.robot)
        body.drive_to("desk2")
        scene = perceive_scene(world, 0.0, seed=1, n_frames=2)
        src = "yellow_prism_r"
        top = targets.clear_top(scene, "desk2", body.desk_top, exclude=(src,))
        assert body.pick(src, targets.centre(scene, src), top, targets.neighbours(scene, "desk2", (src,))).started

        reads: list[float] = []
        still = World.is_still

        def counted(self, obj_id):
            reads.append(self.time)
            return still(self, obj_id)
        monkeypatch.setattr(World, "is_still", counted)
        t0 = body.time
        act = body.place_at(src, "desk2", [0.0, 0.15], top)
        t1 = body.time
        monkeypatch.undo()
        # one read at most, at the very end: the skill's truth verdict, which the Body drops
        assert len(reads) <= 1 and all(t == t1 for t in reads), reads
        assert act.started and not act.dropped and body.holding is None
        assert body.time - t0 >= world.params.blind_settle
        assert world.is_at(src, "desk2", [0.0, 0.15])  # judged by the truth here: it landed
