"""Stage `domain`: the PDDL2.1 world model (section 4.2), written once from its model."""

from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    from knoxel.planning.domain import domain_pddl

    return {"domain": domain_pddl(ctx.config.planning.costs)}


STAGE = Stage(
    name="domain", inputs=(), outputs=("domain",), config=("planning.costs",), run=run,
    description="the PDDL domain: desks, a robot, pick/place/move with costs, capacity and amount",
)
