"""The resting fast path (``knoxel.sim.rest``) records what full physics records.

Each paper scenario's demonstrations are simulated twice: by default (objects at rest and clear
of the robot are not simulated) and in the reference mode ``SimParams(fast_rest=False)``, every
step at full physics as before the fast path existed. The two must agree on everything the
learner and the judge see.

Why positions agree only within a tolerance: under full physics an object resting on a desk is
not quite still, it creeps at about 0.014 mm/s (pybullet's contact drift, measured on the paper
scenes); the fast path holds it where it came to rest. After the ~100 s of experiment 2's
demonstrations that is under 2 mm. A released object rocks for a while before it counts as at
rest (speed < ``settle_speed``, 5 mm/s), and that moment is chaotic: the reference against
itself, with the demonstrator's placements moved by 0.1 micrometre (``placement_jitter``
0.002 -> 0.0020001 m), put experiment 2's ``t_rest`` up to 1.13 s apart (a cylinder rocking on
its rim in the pallet). So ``t_rest``, and the end of a demonstration (a fixed rest after its
last ``t_rest``), may differ by as much, and the recording by as many frames; every frame is
still taken on the same ``1/fps`` grid.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from knoxel.perception.keyframes import KeyframeParams, extract_keyframes
from knoxel.sim import SimParams, observe, simulate_demonstrations

CREEP = 0.00002  # m/s: a bound of the reference's resting creep (0.014 mm/s measured)
SETTLE = 0.003  # m: how far apart a rocking object's two settlings may come to rest
REST_TIME = 1.5  # s: how far apart the moments a rocking object counts as at rest may lie (1.13 s seen)
STEP_FIELDS = ["demo", "step", "action", "source_id", "target_id", "succeeded", "held_at_end", "attempts"]


@pytest.fixture(scope="module", params=["exp1", pytest.param("exp2", marks=pytest.mark.slow)])  # exp2: 20 s
def pair(request):
    """(scenario, fast record, reference record)."""
    scenario = request.getfixturevalue(request.param)
    fast = request.getfixturevalue({"exp1": "record1", "exp2": "record2"}[request.param])
    assert SimParams().fast_rest  # the session's records are the default, fast path
    return scenario, fast, simulate_demonstrations(scenario, SimParams(fast_rest=False))


def test_the_same_steps_are_recorded_with_the_same_verdicts(pair):
    _, fast, ref = pair
    pd.testing.assert_frame_equal(fast.demo_steps[STEP_FIELDS], ref.demo_steps[STEP_FIELDS])
    for col in ("t_grasp", "t_release"):  # the robot's own schedule: the same to a few physics steps
        assert np.abs(fast.demo_steps[col] - ref.demo_steps[col]).max() <= 0.05
    assert np.abs(fast.demo_steps.t_rest - ref.demo_steps.t_rest).max() <= REST_TIME


def test_frames_lie_on_the_same_grid_and_poses_agree(pair):
    scenario, fast, ref = pair
    fps = scenario.vision.fps
    for d in range(len(scenario.demonstrations)):
        f, r = (t[t.demo == d].reset_index(drop=True) for t in (fast.true_poses, ref.true_poses))
        n_f, n_r = f.frame.max() + 1, r.frame.max() + 1
        assert abs(n_f - n_r) <= REST_TIME * fps + 1
        n = min(len(f), len(r))
        f, r = f.iloc[:n], r.iloc[:n]
        assert (f[["frame", "object_id"]].values == r[["frame", "object_id"]].values).all()
        assert np.allclose(f.time, f.frame / fps, atol=1e-9) and np.allclose(r.time, r.frame / fps, atol=1e-9)
        err = np.linalg.norm(f[["x", "y", "z"]].to_numpy() - r[["x", "y", "z"]].to_numpy(), axis=1)
        allowed = SETTLE + CREEP * f.time.to_numpy()
        worst = int(np.argmax(err - allowed))
        assert err[worst] <= allowed[worst], (
            f"demo {d}: {f.object_id[worst]} at {f.time[worst]:.2f} s is {err[worst] * 1000:.2f} mm off the reference")


def test_the_learner_finds_the_same_key_frames(pair):
    scenario, fast, ref = pair
    seed = 7
    (omus_f, kf_f), (omus_r, kf_r) = (
        extract_keyframes(observe(rec.true_poses, scenario.vision.sigma, seed), None, rec.objects) for rec in (fast, ref))
    assert len(omus_f) == len(omus_r) > 0 and len(kf_f) == len(kf_r)
    assert (omus_f[["demo", "source_id"]].values == omus_r[["demo", "source_id"]].values).all()
    assert (kf_f[["demo", "keyframe", "object_id", "is_source"]].values
            == kf_r[["demo", "keyframe", "object_id", "is_source"]].values).all()
    # speeds are thresholded on frames thinned to 5 fps: an object that stops a few physics steps
    # earlier or later can end its manipulation one thinned frame earlier or later
    thinned = round(scenario.vision.fps / KeyframeParams().target_fps)
    assert np.abs(kf_f.frame.to_numpy() - kf_r.frame.to_numpy()).max() <= thinned
    cols = ["x", "y", "z"]
    assert np.abs(kf_f[cols].to_numpy(float) - kf_r[cols].to_numpy(float)).max() <= SETTLE
