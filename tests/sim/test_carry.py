"""No carried pauses, or no split OMUs (issue 11, point 4).

Where one working pose reaches both ends of a carry, the robot picks from it and does not drive
while carrying. Where none does, the base drives with the object held in the air; the key
frame extraction, given the objects' extents, does not cut the carry at those pauses.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from knoxel.perception.keyframes import extract_keyframes
from knoxel.scenario import Desk, SceneObject, parse_scenario
from knoxel.sim import Robot, SimParams, World, observe, simulate_demonstration

EXTENTS = pd.DataFrame([dict(demo=0, object_id="a", size_x=0.05, size_y=0.05, size_z=0.05),
                        dict(demo=0, object_id="b", size_x=0.05, size_y=0.05, size_z=0.05)])


def _frames_with_a_pause_in_mid_air(pause: float, fps: float = 30.0) -> pd.DataFrame:
    """b is lifted, carried 0.2 m, held still in the air for ``pause`` s, carried on, set down."""
    z0, zc = 0.775, 0.9
    legs = [(2.0, (0.0, z0)), (1.0, (0.0, zc)), (1.0, (0.2, zc)), (pause, (0.2, zc)), (1.0, (0.5, zc)),
            (1.0, (0.5, z0)), (3.0, (0.5, z0))]
    pts, t, (x, z) = [], 0.0, (0.0, z0)
    for dur, (x1, z1) in legs:
        n = int(round(dur * fps))
        for k in range(n):
            s = (k + 1) / n
            s = s ** 3 * (10 - 15 * s + 6 * s * s)
            pts.append((x + (x1 - x) * s, z + (z1 - z) * s))
        x, z = x1, z1
    rows = []
    for i, (bx, bz) in enumerate([(0.0, z0)] + pts):
        rows.append(dict(demo=0, frame=i, time=i / fps, object_id="a", x=0.3, y=0.2, z=z0))
        rows.append(dict(demo=0, frame=i, time=i / fps, object_id="b", x=bx, y=0.0, z=bz))
    return observe(pd.DataFrame(rows).assign(yaw=0.0), 0.0033, 4)


def test_a_pause_in_mid_air_does_not_end_the_manipulation():
    frames = _frames_with_a_pause_in_mid_air(2.5)
    cut, _ = extract_keyframes(frames)
    assert len(cut) == 2  # without the extents a 2.5 s pause reads as rest (the bug this guards)
    omus, kfs = extract_keyframes(frames, objects=EXTENTS)
    assert len(omus) == 1 and omus.source_id.iloc[0] == "b"
    b = kfs[(kfs.keyframe == 0) & (kfs.object_id == "b")].iloc[0]
    assert abs(b.x - 0.5) < 0.01 and abs(b.z - 0.775) < 0.01  # the key frame is after the set-down


def test_an_object_resting_on_another_is_supported():
    """A pause with b set on a (on its top) is rest: two OMUs, also with the extents."""
    fps, z0 = 30.0, 0.775
    rows, i = [], 0

    def add(bx, bz, n):
        nonlocal i
        for _ in range(n):
            rows.append(dict(demo=0, frame=i, time=i / fps, object_id="a", x=0.3, y=0.0, z=z0))
            rows.append(dict(demo=0, frame=i, time=i / fps, object_id="b", x=bx, y=0.0, z=bz))
            i += 1

    add(0.0, z0, 60)
    for k in range(1, 61):
        s = k / 60
        s = s ** 3 * (10 - 15 * s + 6 * s * s)
        rows_x, rows_z = 0.3 * s, z0 + 0.05 * s + 0.1 * np.sin(np.pi * s)
        add(rows_x, rows_z, 1)
    add(0.3, z0 + 0.05, 75)  # on a's top for 2.5 s
    for k in range(1, 61):
        s = k / 60
        s = s ** 3 * (10 - 15 * s + 6 * s * s)
        add(0.3 - 0.5 * s, z0 + 0.05 * (1 - s) + 0.1 * np.sin(np.pi * s), 1)
    add(-0.2, z0, 90)
    frames = observe(pd.DataFrame(rows).assign(yaw=0.0), 0.0033, 5)
    omus, _ = extract_keyframes(frames, objects=EXTENTS)
    assert len(omus) == 2


def _carry(then: bool) -> bool:
    """Pick the cube near the desk's -x edge and put it down near the middle; did the base drive meanwhile?"""
    with World([Desk(id="d", xy=[0.0, 0.0])], seed=1) as w:
        w.add_object(SceneObject(id="c", shape="cube", size=0.05, rgb=[0.5, 0.5, 0.5], xy=[-0.45, 0.0]), "d")
        robot = Robot(w, "d", jitter=0.0)
        w.settle(max_time=1.0)
        goal = np.array([0.2, -0.15])
        assert robot.pick("c", then=goal if then else None)
        stand = (robot.base.x, robot.base.y, robot.base.yaw)
        assert robot.place_at("c", "d", goal)
        return (robot.base.x, robot.base.y, robot.base.yaw) != stand


def test_the_robot_picks_from_a_pose_that_reaches_both_ends_of_a_carry():
    assert not _carry(then=True)  # one pose reaches both ends: no driving with the cube
    assert _carry(then=False)  # told nothing, it stands nearest the cube and must drive to the goal


def test_a_carry_no_pose_reaches_is_one_manipulation_for_the_learner():
    """A move along a 1.8 m desk: no working pose reaches both ends, the base drives with the cube."""
    sc = parse_scenario(dict(
        name="long-move", seed=3, desks=[dict(id="d", xy=[0.0, 0.0], size=[1.8, 0.7])],
        demonstrations=[dict(desk="d", objects=[
            dict(id="c", shape="cube", size=0.05, rgb=[0.8, 0.2, 0.2], xy=[-0.8, 0.0]),
            dict(id="k", shape="cube", size=0.05, rgb=[0.2, 0.2, 0.8], xy=[0.0, 0.25])],
            steps=[dict(move="c", to=[0.8, 0.0])])],
        reproduction=dict(robot=dict(desk="d"), objects=[
            dict(id="c", shape="cube", size=0.05, rgb=[0.8, 0.2, 0.2], desk="d", xy=[0.0, 0.0])])))
    rec = simulate_demonstration(sc, 0, SimParams())
    assert rec.demo_steps.succeeded.all()
    frames = observe(rec.true_poses, sc.vision.sigma, 7)
    omus, kfs = extract_keyframes(frames, objects=rec.objects)
    assert len(omus) == 1 and omus.source_id.iloc[0] == "c"
    c = kfs[kfs.object_id == "c"].iloc[0]
    assert abs(c.x - 0.8) < 0.02 and abs(c.z - (SimParams().desk_height + 0.025)) < 0.01
