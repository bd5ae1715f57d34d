"""Manipulation that holds up, in the real simulator: pallets fill to their capacity, towers of
mixed shapes stand, the demonstrator re-records a failed demonstration and stops when it
cannot. Every verdict here is computed from pybullet's own state (AABBs, base positions) or
from the recorded true poses, not by the simulator's relation helpers under test.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from knoxel.scenario import Desk, SceneObject
from knoxel.sim import Robot, SimParams, World, simulate_demonstration
from knoxel.sim.demonstrate import DemonstrationFailed
from knoxel.sim.trials import SIZE_RANGE, pallet_size, pallet_trial, tower_trial

DESKS = [Desk(id="d1", xy=[0.0, 0.0])]


def _aabb(w: World, oid: str):
    lo, hi = p.getAABB(w.objects[oid].body, physicsClientId=w.client)
    return np.array(lo), np.array(hi)


def _inside_count(w: World, pallet: str) -> int:
    """Objects whose AABB lies within the pallet's inner walls and whose bottom is on its floor."""
    lo, hi = _aabb(w, pallet)
    wall = w.params.pallet_wall
    n = 0
    for oid in w.objects:
        if oid == pallet:
            continue
        a, b = _aabb(w, oid)
        inside = np.all(a[:2] >= lo[:2] + wall - 0.004) and np.all(b[:2] <= hi[:2] - wall + 0.004)
        n += bool(inside and abs(a[2] - (lo[2] + wall)) < 0.006)
    return n


@pytest.mark.parametrize("capacity", range(1, 13))
def test_pallet_holds_exactly_its_capacity(capacity):
    """Objects of the largest trial size set into each free slot in turn: all fit, then it is full."""
    edge = SIZE_RANGE[1]
    with World(DESKS) as w:
        w.add_object(SceneObject(id="p", shape="pallet", size=pallet_size(capacity), rgb=[0.9, 0.9, 0.9],
                                 capacity=capacity, xy=[0.0, 0.0]), "d1")
        for k in range(capacity):
            w.add_object(SceneObject(id=f"c{k}", shape="cube", size=edge, rgb=[0.5, 0.5, 0.5],
                                     xy=[-0.45 + 0.06 * (k % 4), 0.3 - 0.06 * (k // 4)]), "d1")
        w.settle(max_time=1.0)
        floor = w.pallet_interior("p")[2]
        for k in range(capacity):
            slot = w.free_slot("p")
            assert slot is not None, f"pallet of capacity {capacity} refused object {k + 1}"
            body = w.objects[f"c{k}"].body
            p.resetBasePositionAndOrientation(body, [slot[0], slot[1], floor + edge / 2 + 0.001], [0, 0, 0, 1],
                                              physicsClientId=w.client)
            p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=w.client)
            w.settle(max_time=1.0)
        assert _inside_count(w, "p") == capacity
        assert w.free_slot("p") is None


@pytest.mark.parametrize("capacity", [3, 6])
def test_demonstrator_fills_a_pallet_to_its_capacity(capacity):
    rec = simulate_demonstration(pallet_trial(1, capacity), 0)
    assert rec.demo_steps.succeeded.all() and rec.demo_steps.held_at_end.all()
    last = rec.true_poses[rec.true_poses.frame == rec.true_poses.frame.max()].set_index("object_id")
    objs = rec.objects.set_index("object_id")
    pal = last.loc["pallet"]
    hx, hy = objs.loc["pallet", "size_x"] / 2 - 0.01, objs.loc["pallet", "size_y"] / 2 - 0.01
    inside = 0
    for oid, r in last.drop("pallet").iterrows():
        half = max(objs.loc[oid, "size_x"], objs.loc[oid, "size_y"]) / 2
        inside += bool(abs(r.x - pal.x) + half * 0.87 <= hx + 0.004 and abs(r.y - pal.y) + half * 0.87 <= hy + 0.004
                       and r.z - objs.loc[oid, "size_z"] / 2 < pal.z - objs.loc["pallet", "size_z"] / 2 + 0.02)
    assert inside == capacity


def _face_centroid(pose, obj) -> np.ndarray:
    """Centroid of an object's top face from its recorded bbox centre and yaw: a prism's triangle
    centroid is a sixth of the triangle's height (size_y) off the bbox centre, towards its base edge."""
    xy = np.array([pose.x, pose.y])
    if obj["shape"] != "prism":
        return xy
    off = np.array([0.0, -obj.size_y / 6])
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return xy + np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])


def _tower_stands(rec) -> None:
    """In the last recorded frame every level sits on the one below: face centroids within 1.2 cm, at its height."""
    steps = rec.demo_steps
    last = rec.true_poses[rec.true_poses.frame == rec.true_poses.frame.max()].set_index("object_id")
    objs = rec.objects.set_index("object_id")
    h = objs["size_z"]
    order = [steps.target_id.iloc[0], *steps.source_id]
    z = SimParams().desk_height
    for lower, upper in zip(order, order[1:]):
        z += h[lower]
        a, b = last.loc[upper], last.loc[lower]
        off = np.linalg.norm(_face_centroid(a, objs.loc[upper]) - _face_centroid(b, objs.loc[lower]))
        assert off < 0.012, f"{upper} slid off {lower}"
        assert abs(a.z - (z + h[upper] / 2)) < 0.005, f"{upper} not at its level"


@pytest.mark.parametrize("seed", [3, 12])
def test_five_level_towers_of_mixed_shapes_stand(seed):
    rec = simulate_demonstration(tower_trial(seed, 5), 0)
    _tower_stands(rec)
    assert rec.demo_steps.succeeded.all() and rec.demo_steps.held_at_end.all()


def test_placing_on_a_prism_aims_at_its_triangle_centroid():
    """pybullet's base position of a prism is its centre of mass: the centroid of the triangle."""
    with World(DESKS, seed=5) as w:
        w.add_object(SceneObject(id="t", shape="prism", size=0.055, rgb=[0.5, 0.5, 0.5], xy=[0.0, 0.0], yaw=0.7), "d1")
        w.add_object(SceneObject(id="c", shape="cube", size=0.045, rgb=[0.5, 0.5, 0.5], xy=[0.2, 0.1]), "d1")
        robot = Robot(w, "d1", jitter=0.0)
        w.settle(max_time=1.0)
        assert robot.pick("c") and robot.place_on("c", "t")
        centroid = np.array(p.getBasePositionAndOrientation(w.objects["t"].body, physicsClientId=w.client)[0][:2])
        bbox_centre = w.pose("t").xy
        cube = np.array(p.getBasePositionAndOrientation(w.objects["c"].body, physicsClientId=w.client)[0][:2])
        assert np.linalg.norm(centroid - bbox_centre) > 0.007  # the two differ: the test can tell them apart
        assert np.linalg.norm(cube - centroid) < 0.003


def test_a_failed_demonstration_is_performed_again_and_only_the_success_recorded():
    sc = tower_trial(2, 3)
    rec = simulate_demonstration(sc, 0, SimParams(demo_fault_attempts=1))
    assert rec.attempts == {0: 2}
    assert rec.demo_steps.succeeded.all() and (rec.demo_steps.attempts == 2).all()
    # the dropped first attempt left nothing in the record: no object ever went below the desk top
    # and the first frame is the start layout
    poses = rec.true_poses
    assert poses.z.min() > SimParams().desk_height
    first = poses[poses.frame == 0].set_index("object_id")
    for o in sc.demonstrations[0].objects:
        assert math.hypot(first.loc[o.id, "x"] - o.xy[0], first.loc[o.id, "y"] - o.xy[1]) < 0.002
    _tower_stands(rec)


def test_a_demonstration_that_keeps_failing_stops_with_its_step_and_what_happened():
    with pytest.raises(DemonstrationFailed) as err:
        simulate_demonstration(tower_trial(2, 3), 0, SimParams(demo_fault_attempts=2, demo_attempts=2))
    line = err.value.line()
    assert "\n" not in line and line.startswith("demonstration 0 step 0:") and "dropped" in line
    assert err.value.exit_code == 1 and err.value.attempts == 2


def _footprint_in_pallet(w: World, oid: str, pallet: str) -> np.ndarray:
    """The four corners of a cube's footprint in the pallet's frame, from pybullet's base poses."""
    half = w.objects[oid].spec.size / 2
    pos, orn = p.getBasePositionAndOrientation(w.objects[oid].body, physicsClientId=w.client)
    ppos, porn = p.getBasePositionAndOrientation(w.objects[pallet].body, physicsClientId=w.client)
    inv_pos, inv_orn = p.invertTransform(ppos, porn)
    corners = []
    for sx, sy in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        world = p.multiplyTransforms(pos, orn, [sx * half, sy * half, 0.0], [0, 0, 0, 1])[0]
        corners.append(p.multiplyTransforms(inv_pos, inv_orn, world, [0, 0, 0, 1])[0][:2])
    return np.array(corners)


@pytest.mark.parametrize("pallet_yaw", [0.0, 0.5])
def test_turned_largest_cubes_are_squared_into_their_own_cells(pallet_yaw):
    """Four 5.5 cm cubes turned 46 degrees are 7.8 cm across, wider than a capacity-4 pallet's 7.5 cm
    cell: the demonstrator turns each in the hand while carrying it, so each lands on the floor
    within one quarter of the pallet's interior, a different quarter each (the 2x2 grid of
    ``pallet_size(4)``), judged by the cubes' corners in the pallet's frame."""
    edge, capacity = SIZE_RANGE[1], 4
    size = pallet_size(capacity)
    with World(DESKS, seed=3) as w:
        wall = w.params.pallet_wall
        w.add_object(SceneObject(id="p", shape="pallet", size=size, rgb=[0.9, 0.9, 0.9], capacity=capacity,
                                 xy=[0.0, 0.0], yaw=pallet_yaw), "d1")
        for k in range(capacity):
            w.add_object(SceneObject(id=f"c{k}", shape="cube", size=edge, rgb=[0.5, 0.5, 0.5],
                                     xy=[-0.3 + 0.1 * k, 0.25], yaw=0.8), "d1")
        robot = Robot(w, "d1", jitter=0.0)
        w.settle(max_time=1.0)
        floor = p.getAABB(w.objects["p"].body, physicsClientId=w.client)[0][2] + wall
        hx, hy = size[0] / 2 - wall, size[1] / 2 - wall
        quarters = set()
        for k in range(capacity):
            assert robot.pick(f"c{k}", then="p") and robot.place_in(f"c{k}", "p"), f"c{k} not put in"
            uv = _footprint_in_pallet(w, f"c{k}", "p")
            assert np.all(np.abs(uv[:, 0]) <= hx + 0.002) and np.all(np.abs(uv[:, 1]) <= hy + 0.002), uv
            signs = {(bool(u > 0), bool(v > 0)) for u, v in uv}
            assert len(signs) == 1, f"c{k} straddles two cells: {uv}"
            quarters |= signs
            bottom = p.getAABB(w.objects[f"c{k}"].body, physicsClientId=w.client)[0][2]
            assert abs(bottom - floor) < 0.004, f"c{k} is not on the floor"
        assert len(quarters) == capacity
