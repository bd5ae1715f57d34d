"""Graceful degradation under camera noise: the learner measures the noise in the recording
and adapts the key frame extraction to it (``knoxel.perception.keyframes.estimate_noise``, ``adapted``)."""

import numpy as np
import pandas as pd
import pytest

from knoxel.perception.keyframes import KeyframeParams, adapted, estimate_noise, extract_keyframes, object_speeds
from tests.perception.perception_synth import add_noise, pallet_like_demo, traffic_light_demo


@pytest.mark.parametrize("sigma", [0.0, 0.0033, 0.01, 0.03])
def test_noise_is_measured_from_the_recording(sigma):
    true, _ = pallet_like_demo(fps=30)
    est = estimate_noise(add_noise(true, sigma, 1))
    assert est == pytest.approx(sigma, rel=0.05, abs=1e-4)


def test_paper_settings_are_left_as_they_are():
    true, _ = traffic_light_demo(fps=30)
    frames = add_noise(true, 0.0033, 0)
    assert adapted(frames) == KeyframeParams()
    on, off = extract_keyframes(frames), extract_keyframes(frames, KeyframeParams(noise_adaptive=False))
    pd.testing.assert_frame_equal(on[0], off[0])
    pd.testing.assert_frame_equal(on[1], off[1])


def test_high_noise_widens_the_window_and_averages_the_skipped_frames():
    true, _ = traffic_light_demo(fps=30)
    p = adapted(add_noise(true, 0.02, 0))
    d = KeyframeParams()
    assert p.block_average and not p.noise_adaptive
    assert d.lowess_window_s < p.lowess_window_s < 2 * d.lowess_window_s
    assert p.n_average > d.n_average
    assert (p.speed_threshold, p.rest_speed) == (d.speed_threshold, d.rest_speed)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_omus_survive_three_times_the_worst_designed_noise(seed):
    true, steps = pallet_like_demo(fps=30)
    frames = add_noise(true, 0.018, seed)
    omus, kfs = extract_keyframes(frames)
    assert list(omus["source_id"]) == [s.source for s in steps]
    for omu, step in zip(omus.itertuples(), steps):
        assert step.t_set_down - 0.15 <= omu.key_time <= step.t_set_down + 1.5
    truth = true.set_index(["frame", "object_id"])
    err = [np.abs(np.array([k.x, k.y, k.z]) - truth.loc[(k.frame, k.object_id), ["x", "y", "z"]].to_numpy(float)).max()
           for k in kfs.itertuples()]
    assert max(err) < 0.012
    # without the adaptation the same recording breaks down
    fixed, _ = extract_keyframes(frames, KeyframeParams(noise_adaptive=False))
    assert list(fixed["source_id"]) != [s.source for s in steps]


def test_block_averaging_keeps_the_kept_frames_and_lowers_the_noise():
    true, _ = traffic_light_demo(fps=30)
    frames = add_noise(true, 0.01, 4)
    plain = object_speeds(frames, KeyframeParams(noise_adaptive=False))
    block = object_speeds(frames, KeyframeParams(noise_adaptive=False, block_average=True))
    assert plain["frame"].tolist() == block["frame"].tolist()
    assert block["speed_raw"].median() < 0.6 * plain["speed_raw"].median()
