"""World building blocks: shapes, pallets, coexisting clients."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from knoxel.scenario import Desk, SceneObject
from knoxel.sim import SimParams, World
from knoxel.sim.world import pallet_layout

DESKS = [Desk(id="d1", xy=[0.0, 0.0]), Desk(id="d2", xy=[2.5, 0.0])]


def _obj(id, shape, size, xy, **kw):
    return SceneObject(id=id, shape=shape, size=size, rgb=[0.5, 0.5, 0.5], xy=xy, **kw)


def test_shapes_rest_on_the_desk_at_their_centre():
    with World(DESKS) as w:
        specs = [_obj("c", "cube", 0.05, [0, 0]), _obj("y", "cylinder", 0.06, [0.2, 0]),
                 _obj("t", "prism", 0.05, [-0.2, 0]),
                 _obj("p", "pallet", [0.3, 0.22, 0.05], [0, 0.2], capacity=4)]
        for s in specs:
            w.add_object(s, "d2")
        assert w.settle(max_time=3.0)
        for s in specs:
            ps = w.pose(s.id)
            assert abs(ps.x - 2.5 - s.xy[0]) < 1e-3 and abs(ps.y - s.xy[1]) < 1e-3
            assert abs(ps.z - (w.desk_top + s.extent[2] / 2)) < 1.5e-3
            lo, hi = p.getAABB(w.objects[s.id].body, physicsClientId=w.client)
            assert np.allclose(np.subtract(hi, lo), s.extent, atol=7e-3)  # AABBs include contact margins
        assert w.object_desk("c") == "d2" and w.desk_at((1.2, 0.0)) is None


def test_worlds_coexist_and_close():
    a, b = World(DESKS), World(DESKS)
    try:
        assert a.client != b.client
        a.add_object(_obj("c", "cube", 0.05, [0, 0]), "d1")
        a.step(10)
        assert b.objects == {} and b.time == 0.0
    finally:
        a.close()
        b.close()
    assert a.client is None and b.client is None


def test_pallet_of_capacity_four_holds_four_small_objects_side_by_side():
    wall = SimParams().pallet_wall
    slots = pallet_layout((0.30, 0.22, 0.05), 4, wall)
    assert len(slots) == 4
    for u, v in slots:
        assert abs(u) + 0.025 <= 0.15 - wall and abs(v) + 0.025 <= 0.11 - wall
    for i, a in enumerate(slots):
        for b in slots[:i]:
            assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) >= 0.05 + 0.005
    # capacity 1 puts the slot in the middle
    assert pallet_layout((0.1, 0.1, 0.05), 1, wall) == [(0.0, 0.0)]


def test_free_slots_fill_up():
    with World(DESKS) as w:
        w.add_object(_obj("p", "pallet", [0.3, 0.22, 0.05], [0, 0], capacity=2), "d1")
        w.settle(max_time=1.0)
        slots = w.pallet_slots("p")
        assert len(slots) == 2 and np.allclose(w.free_slot("p"), slots[0])
        assert math.isclose(w.pallet_interior("p")[2], w.desk_top + SimParams().pallet_wall, abs_tol=1e-3)
