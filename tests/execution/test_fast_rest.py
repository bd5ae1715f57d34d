"""The learning robot records the same looks and verdicts with the resting fast path as with full physics.

Each paper scenario's reproduction executes a hand-written plan twice: by default (objects at
rest and clear of the robot are not simulated, ``knoxel.sim.rest``) and in the reference mode
``SimParams(fast_rest=False)``. Everything the executor logs must agree: the steps, what each
look saw (the same camera noise: the seeds are the same), the verdicts and the outcome.

Tolerances (see tests/sim/test_fast_rest.py for the measurements behind them): the reference's
resting objects creep (< 0.02 mm/s) where the fast path holds them; a released object comes to
rest within a few millimetres of where it would have, at a moment up to half a second apart
(it rocks), so the robot's later steps start a few physics steps apart.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from knoxel.execution import ExecParams, execute_plan
from knoxel.sim import Body, SimParams, build_reproduction, true_scene
from knoxel.sim.rest import Mode
from knoxel.sim.vision_params import VisionParams
from tests.execution.plans import EXP1_CONCEPTS, EXP1_PLAN, EXP2_CONCEPTS, RealReplanner, exp2_plan, plan_table

CREEP = 0.00002  # m/s
SETTLE = 0.003  # m, plus the camera: both runs see the same noise, so it cancels
LATE = 0.1  # s: how far apart the two runs' steps may end
SAME = ["attempt", "step", "action", "robot_desk", "observed", "note"]


def _execute(scenario, steps, concepts, params: SimParams):
    with build_reproduction(scenario, params) as world:
        # the paper's camera (eq. 2): its noise is the same draw in both runs, so what the looks differ by
        # is the physics under test; the measured camera's is not (an object a pixel larger in one run
        # shifts every later pixel's draw), and adds a millimetre or two of its own
        body = Body(world, world.robot, VisionParams(model="eq2"))
        result = execute_plan(body, plan_table(steps), RealReplanner(scenario, concepts),
                              ExecParams(), scenario.vision.sigma, scenario.seed, scenario.vision.fps)
        return result, dict(world.rest.counts), true_scene(world)


@pytest.mark.parametrize("which", ["exp1", pytest.param("exp2", marks=pytest.mark.slow)])  # exp2: two executions, 30 s
def test_execution_logs_the_same_looks_and_verdicts(which, request):
    scenario = request.getfixturevalue(which)
    # experiment 2: its first two fetches (eight steps) keep the test short
    steps, concepts = (EXP1_PLAN, EXP1_CONCEPTS) if which == "exp1" else (exp2_plan()[:8], EXP2_CONCEPTS)
    fast, counts, truth_f = _execute(scenario, steps, concepts, SimParams())
    ref, ref_counts, truth_r = _execute(scenario, steps, concepts, SimParams(fast_rest=False))
    # the fast path really rested (skipped steps, and carried over sleeping objects); the reference never
    assert counts.get(Mode.SKIP, 0) > 0 and counts.get(Mode.CARRY, 0) > 0 and counts.get(Mode.PART, 0) > 0
    assert set(ref_counts) == {Mode.FULL}
    assert sum(counts.values()) == pytest.approx(sum(ref_counts.values()), abs=LATE * SimParams().physics_hz)

    assert fast.completed and ref.completed and fast.replans == ref.replans == 0
    a, b = fast.log, ref.log
    assert len(a) == len(b) == len(steps)
    assert a[SAME].equals(b[SAME]) and [list(x) for x in a.arguments] == [list(x) for x in b.arguments]
    assert np.abs(a.t_end.to_numpy() - b.t_end.to_numpy()).max() <= LATE
    for ra, rb in zip(a.itertuples(), b.itertuples()):
        pa, pb = json.loads(ra.poses), json.loads(rb.poses)
        assert pa.keys() == pb.keys()
        for obj in pa:
            err = float(np.linalg.norm(np.subtract(pa[obj], pb[obj])))
            assert err <= SETTLE + CREEP * rb.t_end, f"step {ra.step}: {obj} seen {err * 1000:.2f} mm apart"
    # the same final scene, by the simulator's truth
    assert truth_f.object_id.tolist() == truth_r.object_id.tolist()
    assert (truth_f.desk.values == truth_r.desk.values).all()
    err = np.linalg.norm(truth_f[["x", "y", "z"]].to_numpy(float) - truth_r[["x", "y", "z"]].to_numpy(float), axis=1)
    assert err.max() <= SETTLE + CREEP * float(b.t_end.max())
