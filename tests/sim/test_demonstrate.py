"""The demonstrating robot in the real simulator: schemas, physical outcomes, timing."""

from __future__ import annotations

import colorsys

import numpy as np

from knoxel import schemas
from knoxel.sim import SimParams, simulate_demonstration
from tests.sim.helpers import at_time, speeds, still_intervals

PARAMS = SimParams()


def test_tables_validate(record1, record2):
    for rec in (record1, record2):
        schemas.TruePoses.validate(rec.true_poses)
        schemas.Objects.validate(rec.objects)
        schemas.DemoSteps.validate(rec.demo_steps)


def test_frames_cover_every_object_at_fps(record1, exp1):
    tp = record1.true_poses
    for d, demo in enumerate(exp1.demonstrations):
        g = tp[tp.demo == d]
        assert set(g.object_id) == {o.id for o in demo.objects}
        assert (g.groupby("frame").size() == len(demo.objects)).all()
        dt = np.diff(np.sort(g.time.unique()))
        assert np.allclose(dt, 1 / exp1.vision.fps, atol=1e-6)


def test_every_step_succeeded(record1, record2):
    for rec in (record1, record2):
        assert rec.demo_steps.succeeded.all()
        assert (rec.demo_steps.t_grasp < rec.demo_steps.t_release).all()
        assert (rec.demo_steps.t_release <= rec.demo_steps.t_rest).all()


def test_stacked_source_rests_on_target(record1, exp1):
    tp = record1.true_poses
    for d, demo in enumerate(exp1.demonstrations):
        size = {o.id: o.extent for o in demo.objects}
        steps = record1.demo_steps[record1.demo_steps.demo == d]
        for _, st in steps.iterrows():
            # the pose once the step's object has come to rest, and the speeds around then
            now = at_time(tp, d, st.t_rest + 0.5)
            src, tgt = now.loc[st.source_id], now.loc[st.target_id]
            assert np.hypot(src.x - tgt.x, src.y - tgt.y) < 0.01
            expect_z = tgt.z + size[st.target_id][2] / 2 + size[st.source_id][2] / 2
            assert abs(src.z - expect_z) < 0.004
            t, v = speeds(tp, d, st.source_id)
            assert np.all(v[(t > st.t_rest + 0.1) & (t < st.t_rest + 1.0)] < 0.01)
        # and at the end of the demonstration the whole tower stands
        end = tp[(tp.demo == d) & (tp.frame == tp[tp.demo == d].frame.max())].set_index("object_id")
        for _, st in steps.iterrows():
            s, g = end.loc[st.source_id], end.loc[st.target_id]
            assert np.hypot(s.x - g.x, s.y - g.y) < 0.01
            assert abs(s.z - g.z - 0.05) < 0.004


def test_put_objects_end_inside_pallet_walls(record2, exp2):
    tp = record2.true_poses
    for d, demo in enumerate(exp2.demonstrations):
        spec = {o.id: o for o in demo.objects}
        end = tp[(tp.demo == d) & (tp.frame == tp[tp.demo == d].frame.max())].set_index("object_id")
        for _, st in record2.demo_steps[record2.demo_steps.demo == d].iterrows():
            o, pal = end.loc[st.source_id], end.loc[st.target_id]
            px, py, pz = spec[st.target_id].extent
            half = spec[st.source_id].extent[0] / 2
            wall = PARAMS.pallet_wall
            c, s = np.cos(pal.yaw), np.sin(pal.yaw)
            u = c * (o.x - pal.x) + s * (o.y - pal.y)
            v = -s * (o.x - pal.x) + c * (o.y - pal.y)
            assert abs(u) + half <= px / 2 - wall + 0.002
            assert abs(v) + half <= py / 2 - wall + 0.002
            bottom = o.z - spec[st.source_id].extent[2] / 2
            floor = pal.z - pz / 2 + wall
            assert abs(bottom - floor) < 0.004
            assert bottom < pal.z + pz / 2  # below the wall tops


def test_carry_speed_is_plausible(record1, record2):
    for rec in (record1, record2):
        for _, st in rec.demo_steps.iterrows():
            t, v = speeds(rec.true_poses, st.demo, st.source_id)
            carry = v[(t > st.t_grasp) & (t <= st.t_release + 0.05)]
            assert 0.05 <= carry.max() <= 0.6, (st.source_id, carry.max())


def test_objects_rest_between_steps_and_at_both_ends(record1, record2):
    for rec in (record1, record2):
        for d in rec.demo_steps.demo.unique():
            steps = rec.demo_steps[rec.demo_steps.demo == d].sort_values("step")
            tp = rec.true_poses
            end = tp[tp.demo == d].time.max()
            rests = still_intervals(tp, d)
            # from the start to the first grasp, between steps, and after the last one
            gaps = [(0.0, steps.t_grasp.iloc[0])]
            gaps += list(zip(steps.t_rest.iloc[:-1], steps.t_grasp.iloc[1:]))
            gaps += [(steps.t_rest.iloc[-1], end)]
            for k, (a, b) in enumerate(gaps):
                need = 1.5 if k == len(gaps) - 1 else 1.0
                assert b - a >= need
                # a still interval of at least `need` s lies within the gap
                assert any(min(e, b) - max(s, a) >= need - 1 / 30 for s, e in rests), (d, k, a, b)
            assert rests[0][0] == 0.0 and rests[0][1] >= 1.0  # a still start


def test_rendered_colours_keep_their_hue(record1, exp1):
    for d, demo in enumerate(exp1.demonstrations):
        seen = record1.objects[record1.objects.demo == d].set_index("object_id")
        for o in demo.objects:
            h_true = colorsys.rgb_to_hsv(*o.rgb)[0] * 360
            row = seen.loc[o.id]
            h_seen, s_seen, _ = colorsys.rgb_to_hsv(row.r, row.g, row.b)
            dh = abs((h_seen * 360 - h_true + 180) % 360 - 180)
            assert dh < 12, (o.id, h_true, h_seen * 360)
            assert s_seen > 0.5
            # shaded, not recoloured: no channel brighter than declared by much
            assert max(row.r, row.g, row.b) <= max(o.rgb) + 0.05


def test_objects_table_has_known_properties(record2, exp2):
    obj = record2.objects.set_index("object_id")
    for o in exp2.demonstrations[0].objects:
        row = obj.loc[o.id]
        assert row["shape"] == o.shape and row.instance_of == o.instance_of and row.desk == "desk1"
        assert np.allclose([row.size_x, row.size_y, row.size_z], o.extent)
        if o.shape == "pallet":
            assert row.capacity == o.capacity
    bright, dark = obj.loc["bright_pallet_a"], obj.loc["dark_pallet_b"]
    assert min(bright.r, bright.g, bright.b) > 0.6 and max(dark.r, dark.g, dark.b) < 0.3


def test_demonstration_is_deterministic(record1, exp1):
    again = simulate_demonstration(exp1, 0, SimParams())
    first = record1.true_poses[record1.true_poses.demo == 0].reset_index(drop=True)
    assert len(again.true_poses) == len(first)
    assert np.allclose(again.true_poses[["x", "y", "z"]].to_numpy(), first[["x", "y", "z"]].to_numpy(), atol=1e-9)


def test_demonstrations_start_from_their_own_layout(record1, exp1):
    tp = record1.true_poses
    for d, demo in enumerate(exp1.demonstrations):
        desk = exp1.desk(demo.desk)
        first = tp[(tp.demo == d) & (tp.frame == 0)].set_index("object_id")
        for o in demo.objects:
            assert abs(first.loc[o.id].x - desk.xy[0] - o.xy[0]) < 0.002
            assert abs(first.loc[o.id].y - desk.xy[1] - o.xy[1]) < 0.002
            assert abs(first.loc[o.id].z - PARAMS.desk_height - o.extent[2] / 2) < 0.002
