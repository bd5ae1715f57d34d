"""The gripper holds by what its pads touch, in the real simulator (pybullet; no mocks).

Every verdict here is read from pybullet itself (the object's base pose, the number of
constraints, the finger links' contact points), not from the gripper's own bookkeeping.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from knoxel.scenario import Desk, SceneObject
from knoxel.sim import Robot, SkillOutcome, World
from knoxel.sim.arm import TUCK

DESKS = [Desk(id="d1", xy=[0.0, 0.0])]


@pytest.fixture()
def cube_world():
    with World(DESKS) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.5, 0.5, 0.5], xy=[0.0, 0.0]), "d1")
        w.settle(max_time=1.0)
        yield w, Robot(w, "d1")


def _z(w: World, oid: str) -> float:
    return p.getBasePositionAndOrientation(w.objects[oid].body, physicsClientId=w.client)[0][2]


def _constraints(w: World) -> int:
    return p.getNumConstraints(physicsClientId=w.client)


def _pads_touching(w: World, r: Robot, oid: str) -> int:
    """How many finger links have a contact point with the object (pybullet's own contact query)."""
    links = [j for j in range(p.getNumJoints(r.arm, physicsClientId=w.client))
             if p.getJointInfo(r.arm, j, physicsClientId=w.client)[12].decode() in ("panda_leftfinger", "panda_rightfinger")]
    return sum(bool(p.getClosestPoints(r.arm, w.objects[oid].body, 0.002, linkIndexA=k, physicsClientId=w.client))
               for k in links)


def _counting_constraints(w: World) -> list[int]:
    """Record pybullet's constraint count after every physics step (instrumentation, not a mock)."""
    seen: list[int] = []
    step = w.step

    def counted(n: int = 1) -> None:
        for _ in range(n):
            step()
            seen.append(_constraints(w))
    w.step = counted
    return seen


def test_a_pick_aimed_5_cm_off_holds_nothing_and_lifts_nothing(cube_world):
    w, r = cube_world
    z0 = _z(w, "c")
    x, y = w.pose("c").xy
    seen = _counting_constraints(w)
    res = r.pick("c", at=[x + 0.05, y, z0], clear_top=w.desk_top, neighbours=[])
    assert not res and res.outcome is SkillOutcome.MISSED and r.holding is None
    assert max(seen) == 0  # a constraint never formed, at any step
    assert _z(w, "c") < z0 + 0.005  # not lifted (it may have been pushed, never raised)


def test_a_pick_on_target_holds_by_both_pads_and_lifts(cube_world):
    w, r = cube_world
    z0 = _z(w, "c")
    res = r.pick("c")
    assert res and res.outcome is SkillOutcome.DONE and r.holding == "c"
    assert _constraints(w) == 1 and _pads_touching(w, r, "c") == 2
    assert _z(w, "c") > z0 + 0.05


def test_open_lets_go_and_nothing_is_held(cube_world):
    w, r = cube_world
    assert r.pick("c")
    z_held = _z(w, "c")
    r.open_hand()
    assert r.holding is None and _constraints(w) == 0
    w.wait(1.0)
    assert _z(w, "c") < z_held - 0.05  # it fell out of the opened fingers


def test_a_held_object_pulled_free_is_released(cube_world):
    """Pulled sideways harder than the grasp holds, the object slips, a pad loses touch and the grasp breaks."""
    w, r = cube_world
    assert r.pick("c")
    body = w.objects["c"].body
    pulled = 0
    while r.holding is not None and pulled < 240:
        p.applyExternalForce(body, -1, [0.0, 0.0, 400.0], [0, 0, 0], p.LINK_FRAME, physicsClientId=w.client)
        w.rest.forget()  # a force from outside the physics: the rest guard cannot foresee it
        r._hold_still(1.0 / w.params.physics_hz)
        pulled += 1
    assert r.holding is None and _constraints(w) == 0
    assert _pads_touching(w, r, "c") < 2


def test_closing_on_nothing_forms_no_constraint():
    """An empty desk: the fingers shut on air, no constraint at any step, nothing held."""
    with World(DESKS) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.5, 0.5, 0.5], xy=[0.3, 0.2]), "d1")
        w.settle(max_time=1.0)
        r = Robot(w, "d1")
        seen = _counting_constraints(w)
        z = w.desk_top + 0.025
        res = r.pick("c", at=[-0.1, 0.0, z], clear_top=w.desk_top, neighbours=[])
        assert res.outcome is SkillOutcome.MISSED and r.holding is None and max(seen) == 0


def _finger_links(w: World, r: Robot) -> list[int]:
    return [j for j in range(p.getNumJoints(r.arm, physicsClientId=w.client))
            if p.getJointInfo(r.arm, j, physicsClientId=w.client)[12].decode() in ("panda_leftfinger", "panda_rightfinger")]


def _tilt_and_yaw(w: World, oid: str) -> tuple[float, float]:
    """From pybullet's quaternion: the angle of the object's up axis off the vertical, and its yaw."""
    orn = p.getBasePositionAndOrientation(w.objects[oid].body, physicsClientId=w.client)[1]
    m = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    return float(np.arccos(np.clip(m[2, 2], -1, 1))), float(np.arctan2(m[1, 0], m[0, 0]))


@pytest.mark.parametrize("cube_yaw", [0.7, -0.7])
def test_a_turned_cube_is_gripped_across_two_faces_by_an_upright_hand(cube_yaw):
    """The approach starts with the hand turned away (folded back, as after a put-down); the
    fingers must still close square to the cube's faces, the hand pointing straight down."""
    with World(DESKS) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.5, 0.5, 0.5], xy=[0.0, 0.0], yaw=cube_yaw), "d1")
        w.settle(max_time=1.0)
        r = Robot(w, "d1")
        r._joint_move(TUCK)
        assert r.pick("c")
        left, right = (np.array(p.getLinkState(r.arm, k, computeForwardKinematics=True, physicsClientId=w.client)[4])
                       for k in _finger_links(w, r))
        across = right - left
        assert abs(across[2]) < 0.003 * np.linalg.norm(across) / 0.05  # the pads at one height: the hand is upright
        tilt, yaw = _tilt_and_yaw(w, "c")
        off = (np.arctan2(across[1], across[0]) - yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
        assert abs(off) < 0.05, f"fingers {off:.2f} rad off the cube's face normal"
        assert tilt < 0.05, f"the cube turned {tilt:.2f} rad in the fingers"


def test_an_object_carried_while_the_base_turns_is_set_down_upright_where_asked():
    """A put-down beyond reach: the robot drives round the desk holding the cube, its base (and so
    its hand) turning; the cube must arrive upright at the spot."""
    desk = [Desk(id="d1", xy=[0.0, 0.0], size=[1.2, 0.8])]
    with World(desk) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.5, 0.5, 0.5], xy=[-0.45, 0.25]), "d1")
        w.settle(max_time=1.0)
        r = Robot(w, "d1")
        assert r.pick("c")
        yaw0 = r.base.yaw
        res = r.place_at("c", "d1", [0.45, -0.25])
        assert abs(np.angle(np.exp(1j * (r.base.yaw - yaw0)))) > 0.5  # it drove round, turning
        pos = np.array(p.getBasePositionAndOrientation(w.objects["c"].body, physicsClientId=w.client)[0])
        tilt, _ = _tilt_and_yaw(w, "c")
        assert tilt < 0.05 and abs(pos[2] - (w.desk_top + 0.025)) < 0.004
        assert np.linalg.norm(pos[:2] - [0.45, -0.25]) < 0.02
        assert res
