"""Stage `domain`: the PDDL2.1 world model (section 4.2), written once from its model."""

from tasks._stage import RunSpec, Stage, StageContext


def params(spec: RunSpec) -> dict:
    return {"costs": spec.config.section_dict("planning")["costs"]}


def run(ctx: StageContext) -> dict:
    from knoxel.planning.domain import domain_pddl

    return {"domain": domain_pddl(ctx.config.planning.costs)}


STAGE = Stage(
    name="domain", inputs=(), params=params, run=run,
    description="the PDDL domain: desks, a robot, pick/place/move with costs, capacity and amount",
)
