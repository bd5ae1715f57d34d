"""OMUs and key frames on synthetic demonstrations with eq. (2) noise (knoxel.perception.keyframes)."""

import numpy as np
import pandas as pd
import pytest
from pydantic import ValidationError

from knoxel.perception.keyframes import KeyframeParams, Speeds, extract_keyframes, find_omus, frame_step, object_speeds
from tests.perception.perception_synth import CUBE, Z1, add_noise, make_demo, pallet_like_demo, traffic_light_demo
from knoxel.schemas import Keyframes, Omus

# (sigma, camera fps): the paper's camera, and a noisier, slower one
CAMERAS = [(0.0033, 30.0), (0.006, 15.0)]
SEEDS = [0, 1, 2]


def _check(frames_true, steps, sigma, fps, seed, early=0.15):
    frames = add_noise(frames_true, sigma, seed)
    omus, kfs = extract_keyframes(frames)
    Omus.validate(omus)
    Keyframes.validate(kfs)
    # one OMU per demonstration step, same source, in order
    assert list(omus["source_id"]) == [s.source for s in steps]
    assert list(omus["omu"]) == list(range(len(steps)))
    for omu, step in zip(omus.itertuples(), steps):
        # the key frame falls shortly after the set-down
        assert step.t_set_down - early <= omu.key_time <= step.t_set_down + 0.8
        assert omu.t_start < omu.t_end < omu.key_time
    # averaged positions are close to the truth at the key frames
    truth = frames_true.set_index(["frame", "object_id"])
    for k in kfs.itertuples():
        exact = truth.loc[(k.frame, k.object_id), ["x", "y", "z"]].to_numpy(float)
        assert np.abs(np.array([k.x, k.y, k.z]) - exact).max() < 0.006, (k.keyframe, k.object_id)
    # every object has a position at every key frame; exactly one is the source
    assert (kfs.groupby("keyframe")["object_id"].nunique() == frames["object_id"].nunique()).all()
    assert (kfs.groupby("keyframe")["is_source"].sum() == 1).all()
    return omus, kfs


@pytest.mark.parametrize("sigma, fps", CAMERAS)
@pytest.mark.parametrize("seed", SEEDS)
def test_traffic_light_omus_equal_steps(sigma, fps, seed):
    true, steps = traffic_light_demo(fps=fps)
    _check(true, steps, sigma, fps, seed)


@pytest.mark.parametrize("sigma, fps", CAMERAS)
@pytest.mark.parametrize("seed", SEEDS)
def test_six_step_demo_omus_equal_steps(sigma, fps, seed):
    true, steps = pallet_like_demo(fps=fps)
    _check(true, steps, sigma, fps, seed)


def _motion_starts(true: pd.DataFrame, steps) -> list[float]:
    """When each step's object starts to move, from its true trajectory."""
    starts, after = [], -1.0
    for step in steps:
        o = true[true["object_id"] == step.source].sort_values("time")
        moved = np.linalg.norm(np.diff(o[["x", "y", "z"]].to_numpy(float), axis=0), axis=1) > 0
        t = o["time"].to_numpy(float)[1:]
        starts.append(float(t[moved & (t > after)][0]))
        after = step.t_set_down
    return starts


@pytest.mark.parametrize("sigma, fps", CAMERAS)
def test_a_carry_in_which_the_camera_perceived_nothing_is_still_an_omu(sigma, fps):
    """The arm over the desk hides every object from the grasp to the set-down: the frames of the
    carry have no row at all, and each moved object is seen again only where it was put."""
    true, steps = traffic_light_demo(fps=fps)
    frames = add_noise(true, sigma, 3)
    starts = _motion_starts(true, steps)
    hidden = np.zeros(len(frames), dtype=bool)
    for step, start in zip(steps, starts):  # from before the object first moves until after its set-down
        hidden |= ((frames["time"] > start - 0.3) & (frames["time"] < step.t_set_down + 0.3)).to_numpy()
    omus, kfs = extract_keyframes(frames[~hidden].reset_index(drop=True))
    assert list(omus["source_id"]) == [s.source for s in steps]
    truth = true.set_index(["frame", "object_id"])
    for omu, step, start in zip(omus.itertuples(), steps, starts):
        # the first frame in which the camera saw anything again, at most a kept frame (1/5 s) late
        assert step.t_set_down + 0.3 <= omu.key_time <= step.t_set_down + 0.3 + 0.2 + 1e-6
        assert omu.t_start <= start < omu.t_end < omu.key_time
    for k in kfs.itertuples():
        exact = truth.loc[(k.frame, k.object_id), ["x", "y", "z"]].to_numpy(float)
        assert np.abs(np.array([k.x, k.y, k.z]) - exact).max() < 0.006, (k.keyframe, k.object_id)


def test_several_demonstrations_in_one_table():
    a, sa = traffic_light_demo(fps=30, demo=0)
    b, sb = pallet_like_demo(fps=30, demo=1)
    frames = add_noise(pd.concat([a, b], ignore_index=True), 0.0033, 7)
    omus, kfs = extract_keyframes(frames)
    assert omus.groupby("demo").size().to_dict() == {0: len(sa), 1: len(sb)}
    assert list(omus[omus.demo == 1]["source_id"]) == [s.source for s in sb]
    assert set(kfs[kfs.demo == 0]["object_id"]) == {"green", "yellow", "red", "blue"}


@pytest.mark.parametrize("sigma, fps", CAMERAS)
def test_slow_final_set_down_after_a_fast_carry(sigma, fps):
    # as the simulated robot does: carry at 0.25 m/s, pause, then lower 5.6 cm slowly (0.11 m/s
    # peak), so slowly that the smoothed lowering alone stays below the threshold (~0.065 m/s):
    # only the hysteresis (rest_speed, bridged gaps) keeps it in the OMU. The last 0.3 s of
    # such a set-down cover < 3 mm: the key frame may come that early, the averaged positions
    # must still be right.
    start = {"green": (-0.2, 0.1, Z1), "yellow": (0.0, -0.15, Z1), "red": (0.2, 0.1, Z1)}
    moves = [("yellow", (-0.2, 0.1, Z1 + CUBE)), ("red", (-0.2, 0.1, Z1 + 2 * CUBE))]
    true, steps = make_demo(start, moves, fps=fps, pause=0.3, lower_speed=0.11, lift=0.056)
    for seed in SEEDS:
        _check(true, steps, sigma, fps, seed, early=0.35)
    # without the hysteresis the key frames come before the lowering
    omus, _ = extract_keyframes(add_noise(true, sigma, 0), KeyframeParams(rest_speed=0.07))
    assert (omus["key_time"].to_numpy() < np.array([s.t_set_down for s in steps]) - 0.5).any()


def test_same_object_moved_twice_gives_two_omus():
    start = {"a": (0.0, 0.0, Z1), "b": (0.2, 0.0, Z1)}
    true, steps = make_demo(start, [("a", (-0.2, 0.1, Z1)), ("a", (0.2, 0.0, Z1 + CUBE))], fps=15)
    for seed in SEEDS:
        omus, _ = extract_keyframes(add_noise(true, 0.006, seed))
        assert list(omus["source_id"]) == ["a", "a"]


def test_a_still_scene_has_no_omus_even_with_the_noisy_camera():
    start = {f"o{i}": (0.1 * i, 0.0, Z1) for i in range(4)}
    true, _ = make_demo(start, [], fps=15, start_rest=20.0)
    omus, kfs = extract_keyframes(add_noise(true, 0.006, 3))
    assert omus.empty and kfs.empty


def test_threshold_needs_smoothing_of_positions():
    # At sigma = 0.006 m and 5 fps the raw speed of a still object is around the threshold
    # (mean 1.6 * sqrt(2) * sigma * 5 = 0.068 m/s); after LWR it is far below.
    start = {f"o{i}": (0.1 * i, 0.0, Z1) for i in range(3)}
    true, _ = make_demo(start, [], fps=15, start_rest=30.0)
    sp = object_speeds(add_noise(true, 0.006, 0))
    Speeds.validate(sp)
    assert sp["speed_raw"].mean() == pytest.approx(1.596 * np.sqrt(2) * 0.006 * 5, rel=0.1)
    assert (sp["speed_raw"] > 0.07).mean() > 0.3
    assert sp["speed"].max() < 0.035 and not sp["moving"].any()


def test_frames_are_thinned_to_the_target_rate():
    for fps, step in [(30, 6), (15, 3), (10, 2), (5, 1), (4, 1)]:
        true, _ = make_demo({"a": (0, 0, Z1)}, [], fps=fps, start_rest=3.0)
        assert frame_step(true, 5.0) == step
        sp = object_speeds(true)
        assert (sp["frame"] % step == 0).all()
        assert np.diff(sp["time"]).min() == pytest.approx(step / fps)


def test_stacking_on_a_jittering_or_nudged_target_is_one_omu():
    # A is set on B; while A comes down, B is pushed 8 cm (more than min_displacement):
    # B's run lies inside A's, so it is one OMU with A, the object that travelled most.
    start = {"a": (0.0, -0.15, Z1), "b": (0.2, 0.0, Z1), "c": (-0.2, 0.1, Z1)}
    true, steps = make_demo(start, [("a", (0.2, 0.0, Z1 + CUBE))], fps=30)
    t_down = steps[0].t_set_down
    b = true["object_id"] == "b"
    tt = true.loc[b, "time"].to_numpy()
    s = np.clip((tt - (t_down - 0.6)) / 0.6, 0, 1)
    true.loc[b, "x"] += 0.08 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    sp = object_speeds(add_noise(true, 0.0033, 0))
    assert sp[sp.object_id == "b"]["moving"].any()  # b's push is motion in its own right
    for seed in SEEDS:
        omus, kfs = extract_keyframes(add_noise(true, 0.0033, seed))
        assert list(omus["source_id"]) == ["a"]
        src = kfs[kfs["is_source"]]
        assert list(src["object_id"]) == ["a"]


def test_partly_overlapping_moves_of_two_objects_are_two_omus():
    # two hands: b is picked up while a is still being set down (overlap ~0.6 s of ~4 s)
    start = {"a": (-0.3, 0.0, Z1), "b": (0.3, 0.0, Z1), "c": (0.0, 0.25, Z1)}
    ta, sa = make_demo(start, [("a", (-0.1, -0.2, Z1))], fps=30)
    tb, sb = make_demo(start, [("b", (0.1, -0.2, Z1))], fps=30, start_rest=sa[0].t_set_down - 0.6 - 0.3)
    frames = tb.copy()
    a_rows = ta[ta.object_id == "a"].set_index("frame")[["x", "y", "z"]]
    mask = frames.object_id == "a"
    fa = frames.loc[mask, "frame"].clip(upper=a_rows.index.max())
    frames.loc[mask, ["x", "y", "z"]] = a_rows.loc[fa].to_numpy()
    for seed in SEEDS:
        omus, kfs = extract_keyframes(add_noise(frames, 0.0033, seed))
        assert omus["source_id"].tolist() == ["a", "b"]
        o = omus.set_index("source_id")
        assert o.loc["b", "t_start"] < o.loc["a", "t_end"]  # they do overlap
        assert o.loc["a", "key_time"] == pytest.approx(sa[0].t_set_down, abs=0.5)


def test_key_frame_positions_average_the_full_rate_frames():
    true, steps = traffic_light_demo(fps=30)
    frames = add_noise(true, 0.0033, 11)
    params = KeyframeParams(n_average=9)
    omus, kfs = extract_keyframes(frames, params)
    for k in kfs.itertuples():
        sel = frames[(frames.object_id == k.object_id) & (frames.frame >= k.frame) & (frames.frame < k.frame + 9)]
        assert len(sel) == 9  # 9 camera frames, not 9 of the 5 fps frames
        assert [k.x, k.y, k.z] == pytest.approx(sel[["x", "y", "z"]].mean().tolist())
        assert k.time == pytest.approx(omus.set_index("omu").loc[k.keyframe, "key_time"])


def test_averaging_stops_before_the_next_omu():
    start = {"a": (0.0, 0.0, Z1), "b": (0.2, 0.0, Z1)}
    true, steps = make_demo(start, [("a", (-0.2, 0.1, Z1)), ("b", (0.0, 0.2, Z1))], fps=30, rest=1.0, grip=0.1)
    params = KeyframeParams(n_average=200)
    omus, kfs = extract_keyframes(add_noise(true, 0.0033, 5), params)
    assert len(omus) == 2
    first = kfs[kfs.keyframe == 0]
    # b has not moved yet in the first key frame's average
    b = first[first.object_id == "b"]
    assert float(b["x"].iloc[0]) == pytest.approx(0.2, abs=0.003)
    assert float(b["y"].iloc[0]) == pytest.approx(0.0, abs=0.003)


def test_params_validate():
    with pytest.raises(ValidationError):
        KeyframeParams(rest_speed=0.1)
    with pytest.raises(ValidationError):
        KeyframeParams(lowess_windw_s=1.0)
    assert KeyframeParams().target_fps == 5 and KeyframeParams().speed_threshold == 0.07
    assert all(f.description for f in KeyframeParams.model_fields.values())


def test_a_larger_threshold_loses_the_omus():
    # the threshold matters: above the smoothed peak speed nothing is detected
    true, _ = traffic_light_demo(fps=30)
    sp = object_speeds(add_noise(true, 0.0033, 0), KeyframeParams(speed_threshold=0.3))
    assert find_omus(sp, KeyframeParams(speed_threshold=0.3)).empty

