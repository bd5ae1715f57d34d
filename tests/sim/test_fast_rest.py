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
still taken on the same ``1/fps`` grid. A later rest moves the rest of the demonstration later
(by 0.46 s in experiment 2, once the carried load rides unsimulated, ``RIDE``), so the steps are
compared each from its own start: its carry from the grasp, its rest from the moment of rest.

Why a carried load agrees only within ``LAG``: under full physics the grasp constraint is soft,
and the load trails the kinematic hand by up to ~5 mm at carry speed (4.6 mm measured); riding,
it is where the constraint holds it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from knoxel.perception.keyframes import KeyframeParams, extract_keyframes
from knoxel.sim import SimParams, observe, simulate_demonstrations

CREEP = 0.00002  # m/s: a bound of the reference's resting creep (0.014 mm/s measured)
SETTLE = 0.003  # m: how far apart a rocking object's two settlings may come to rest
REST_TIME = 1.5  # s: how far apart the moments a rocking object counts as at rest may lie (1.2 s seen)
LAG = 0.007  # m: how far the reference's carried load may trail the hand (4.6 mm seen)
SCHEDULE = 0.05  # s: the robot's own schedule within a step, the same to a few physics steps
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
    f, r = fast.demo_steps, ref.demo_steps
    pd.testing.assert_frame_equal(f[STEP_FIELDS], r[STEP_FIELDS])
    assert np.abs((f.t_release - f.t_grasp) - (r.t_release - r.t_grasp)).max() <= SCHEDULE  # each carry
    assert np.abs((f.t_rest - f.t_release) - (r.t_rest - r.t_release)).max() <= REST_TIME  # each settling
    # a step starts later by at most what the settling before it took longer
    for _, d_f in f.groupby("demo"):
        d_r = r.loc[d_f.index]
        shift = (d_f.t_grasp - d_r.t_grasp).to_numpy()
        assert abs(shift[0]) <= SCHEDULE and np.abs(np.diff(shift)).max(initial=0) <= REST_TIME + SCHEDULE


def _along(fast: pd.DataFrame, ref: pd.DataFrame, oid: str, t0_f: float, t0_r: float, span: float) -> np.ndarray:
    """Distances (m) between ``oid``'s fast frames from ``t0_f`` on for ``span`` s and the reference
    at the same time after ``t0_r`` (interpolated: the two clocks may be a few physics steps apart)."""
    fo = fast[(fast.object_id == oid) & (fast.time >= t0_f) & (fast.time <= t0_f + span)]
    ro = ref[ref.object_id == oid]
    t = fo.time.to_numpy() - t0_f + t0_r
    at = np.stack([np.interp(t, ro.time, ro[c]) for c in "xyz"], axis=1)
    return np.linalg.norm(fo[["x", "y", "z"]].to_numpy() - at, axis=1)


def test_frames_lie_on_the_same_grid_and_poses_agree(pair):
    scenario, fast, ref = pair
    fps = scenario.vision.fps
    for d in range(len(scenario.demonstrations)):
        f, r = (t[t.demo == d].reset_index(drop=True) for t in (fast.true_poses, ref.true_poses))
        assert abs((f.frame.max() + 1) - (r.frame.max() + 1)) <= 2 * REST_TIME * fps + 1
        assert np.allclose(f.time, f.frame / fps, atol=1e-9) and np.allclose(r.time, r.frame / fps, atol=1e-9)
        assert set(f.object_id) == set(r.object_id)
        steps_f = fast.demo_steps[fast.demo_steps.demo == d]
        steps_r = ref.demo_steps.loc[steps_f.index]
        for (_, sf), (_, sr) in zip(steps_f.iterrows(), steps_r.iterrows()):
            allowed = SETTLE + CREEP * sf.t_rest
            for oid in sorted(set(f.object_id)):
                carry = _along(f, r, oid, sf.t_grasp, sr.t_grasp, sf.t_release - sf.t_grasp)
                rest = _along(f, r, oid, sf.t_rest, sr.t_rest, 1.0)  # the rest after the step, both at rest
                limit = LAG + allowed if oid == sf.source_id else allowed
                assert carry.max() <= limit, (
                    f"demo {d} step {sf.step}: {oid} while carried is {carry.max() * 1000:.2f} mm off the reference")
                assert rest.max() <= allowed, (
                    f"demo {d} step {sf.step}: {oid} at rest is {rest.max() * 1000:.2f} mm off the reference")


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
    # earlier or later can end its manipulation one thinned frame earlier or later; key frame k
    # closes step k, so it comes as much later as that step's release
    thinned = round(scenario.vision.fps / KeyframeParams().target_fps)
    steps = ["demo", "step"]
    late = fast.demo_steps.set_index(steps).t_release - ref.demo_steps.set_index(steps).t_release
    shift = np.round(late.loc[list(zip(kf_f.demo, kf_f.keyframe))].to_numpy() * scenario.vision.fps)
    assert np.abs(kf_f.frame.to_numpy() - kf_r.frame.to_numpy() - shift).max() <= thinned
    cols = ["x", "y", "z"]
    assert np.abs(kf_f[cols].to_numpy(float) - kf_r[cols].to_numpy(float)).max() <= SETTLE
