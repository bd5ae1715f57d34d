"""Stage `simulate`: the demonstrating robot acts out the scenario's demonstrations in pybullet."""

from knoxel.scenario import scenario_fingerprint
from knoxel.tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    s = scenario_fingerprint(spec.scenario)
    # The learner's later stages do not depend on the reproduction or the expect block.
    return {
        "desks": s["desks"], "demonstrations": s["demonstrations"], "seed": s["seed"],
        "fps": s["vision"]["fps"],
    }


def run(ctx: StageContext) -> dict:
    from knoxel.sim.demonstrate import simulate_demonstrations

    record = simulate_demonstrations(ctx.scenario, ctx.config.sim)
    ctx.notes["attempts"] = {str(k): v for k, v in record.attempts.items()}  # per demonstration, the recorded one last
    return {"true_poses": record.true_poses, "objects": record.objects, "demo_steps": record.demo_steps,
            "body_states": record.body_states}


STAGE = Stage(
    name="simulate", inputs=(), outputs=("true_poses", "objects", "demo_steps", "body_states"), config=("sim",), params=params, run=run, reads_scenario=True,
    description="pybullet: the demonstrating robot carries out every demonstration step",
)
