"""The grasp setting (``knoxel.sim.grasp``): the hand's and fingers' extents against pybullet's own
AABBs of the Panda's links, and the fingers kept off a neighbouring pallet's wall, in the real
simulator: each verdict from pybullet's contact query, not from the chooser's bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from knoxel.scenario import Desk, SceneObject
from knoxel.sim import Robot, World
from knoxel.sim import grasp
from knoxel.sim.grasp import Obstacle, choose_grasp

DESKS = [Desk(id="d1", xy=[0.0, 0.0])]
GAP = 0.035  # m: the pallet wall beyond the cylinder's surface in the pick test


@pytest.fixture(scope="module")
def panda_down():
    """A bare Panda with its hand pointing down (yaw 0) at (0.5, 0, 0.3): (client, body, links by name)."""
    cid = p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
    body = p.loadURDF("franka_panda/panda.urdf", [0, 0, 0], useFixedBase=True, physicsClientId=cid)
    n = p.getNumJoints(body, physicsClientId=cid)
    info = [p.getJointInfo(body, j, physicsClientId=cid) for j in range(n)]
    links = {i[12].decode(): i[0] for i in info}
    movable = [i[0] for i in info if i[2] != p.JOINT_FIXED]
    for _ in range(5):
        q = p.calculateInverseKinematics(body, links["panda_grasptarget"], [0.5, 0, 0.3],
                                         p.getQuaternionFromEuler([math.pi, 0, 0]), maxNumIterations=200,
                                         physicsClientId=cid)
        for j, v in zip(movable, q):
            p.resetJointState(body, j, v, physicsClientId=cid)
    yield cid, body, links, {i[1].decode(): i[0] for i in info}
    p.disconnect(cid)


def _aabb_about_tcp(cid, body, links, link):
    tcp = np.array(p.getLinkState(body, links["panda_grasptarget"], computeForwardKinematics=True,
                                  physicsClientId=cid)[0])
    lo, hi = p.getAABB(body, links[link], physicsClientId=cid)
    return np.array(lo) - tcp, np.array(hi) - tcp


@pytest.mark.parametrize("opening", [0.0, 0.02, 0.04])
def test_extents_match_pybullets_aabbs(panda_down, opening):
    cid, body, links, joints = panda_down
    for j in ("panda_finger_joint1", "panda_finger_joint2"):
        p.resetJointState(body, joints[j], opening, physicsClientId=cid)
    # hand yaw 0 points down with the finger axis along world -y (grasp.finger_axis)
    assert grasp.finger_axis(0.0) == pytest.approx((0.0, -1.0))
    lo, hi = _aabb_about_tcp(cid, body, links, "panda_hand")
    assert max(-lo[1], hi[1]) == pytest.approx(grasp.HAND_HALF_SPAN, abs=1e-3)
    assert max(-lo[0], hi[0]) == pytest.approx(grasp.HAND_HALF_WIDTH, abs=1e-3)
    assert lo[2] == pytest.approx(grasp.HAND_BOTTOM_ABOVE_TCP, abs=1e-3)
    for finger in ("panda_leftfinger", "panda_rightfinger"):
        lo, hi = _aabb_about_tcp(cid, body, links, finger)
        assert max(abs(lo[1]), abs(hi[1])) == pytest.approx(opening + grasp.FINGER_OUTER_BEYOND_OPENING, abs=1e-3)
        assert max(-lo[0], hi[0]) == pytest.approx(grasp.FINGER_HALF_WIDTH, abs=1e-3)
        assert -lo[2] == pytest.approx(grasp.FINGER_TIP_BELOW_TCP, abs=1e-3)


def _pallet_beside(gap: float, top: float) -> Obstacle:
    """A 20 x 13 cm pallet (1 cm walls) whose near wall is ``gap`` beyond a 5 cm cylinder at the
    origin, along -y (where the fingers of hand yaw 0 point)."""
    return Obstacle.around(0.0, -(0.025 + gap + 0.065), top, 0.20, 0.13, wall=0.01)


def test_fingers_turn_away_from_a_pallet_wall_as_tall_as_the_object():
    # the TCP 2 cm below the tops; open 4 cm a finger, each finger's outer face 7.04 cm out along
    # its axis: the wall's face at 2.5 + 4 = 6.5 cm is under it, across the axis it is 6.5 cm away
    tcp_z, top = 0.78, 0.80
    s = choose_grasp(0.0, True, (0.0, 0.0), tcp_z, 0.05, [_pallet_beside(0.04, top)], 0.01, 0.004, (0.015, 0.006), 0.04)
    ux, uy = grasp.finger_axis(s.yaw)
    assert abs(uy) == pytest.approx(0.0, abs=1e-9) and s.opening == pytest.approx(0.04)
    # a pallet whose walls end below the finger tips does not turn the hand
    low = _pallet_beside(0.04, tcp_z - grasp.FINGER_TIP_BELOW_TCP - 0.001)
    assert choose_grasp(0.0, True, (0.0, 0.0), tcp_z, 0.05, [low], 0.01, 0.004, (0.015, 0.006), 0.04).yaw == 0.0
    # a grip that cannot turn (not equal both ways) opens less instead: 2.5 + 0.6 + 3.04 < 6.5 - 0.4
    s = choose_grasp(0.0, False, (0.0, 0.0), tcp_z, 0.05, [_pallet_beside(0.04, top)], 0.01, 0.004, (0.015, 0.006), 0.04)
    assert s.yaw == 0.0 and s.opening == pytest.approx(0.025 + 0.006)


def test_an_object_inside_a_pallet_is_gripped_between_its_walls():
    # a 5 cm cube in a 12 x 20 cm pallet of walls as tall: along y the fingers fit inside the walls
    pallet = Obstacle.around(0.0, 0.0, 0.80, 0.12, 0.20, wall=0.01)
    s = choose_grasp(math.pi / 2, True, (0.0, 0.0), 0.78, 0.05, [pallet], 0.01, 0.004, (0.015, 0.006), 0.04)
    assert abs(grasp.finger_axis(s.yaw)[0]) == pytest.approx(0.0, abs=1e-9)


def _finger_contacts(w: World, r: Robot, oid: str) -> int:
    links = [j for j in range(p.getNumJoints(r.arm, physicsClientId=w.client))
             if p.getJointInfo(r.arm, j, physicsClientId=w.client)[12].decode() in ("panda_leftfinger", "panda_rightfinger")]
    return sum(bool(p.getContactPoints(r.arm, w.objects[oid].body, linkIndexA=k, physicsClientId=w.client))
               for k in links)


@pytest.mark.parametrize("side", [(1, 0), (0, 1)])
def test_a_cylinder_3_5_cm_from_a_pallet_as_tall_is_picked_without_touching_the_wall(side):
    """The pallet stands 3.5 cm beside the cylinder on one axis or the other (a sort_shape family
    scene had 3.7 cm; a finger landed on the wall and the pick missed), so on one of them the
    fingers first point at it. The pick holds the cylinder, and no finger ever touched the pallet
    (pybullet's contact points after every physics step)."""
    dx, dy = side
    with World(DESKS) as w:
        w.add_object(SceneObject(id="cyl", shape="cylinder", size=0.05, rgb=[0.8, 0.2, 0.2], xy=[0.0, 0.0]), "d1")
        # the pallet's near wall GAP beyond the cylinder's surface; its walls 5 cm tall like the cylinder
        w.add_object(SceneObject(id="pal", shape="pallet", size=[0.20, 0.13, 0.05], rgb=[0.3, 0.3, 0.3],
                                 xy=[dx * (0.025 + GAP + 0.10), dy * (0.025 + GAP + 0.065)], capacity=2), "d1")
        w.settle(max_time=1.0)
        r = Robot(w, "d1")
        touched = []
        step = w.step

        def watched(n: int = 1) -> None:
            for _ in range(n):
                step()
                touched.append(_finger_contacts(w, r, "pal"))
        w.step = watched
        res = r.pick("cyl")
        assert res and r.holding == "cyl"
        assert max(touched) == 0
