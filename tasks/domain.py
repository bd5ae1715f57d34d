"""Stage `domain`: the PDDL2.1 world model (section 4.2) as its problem uses it.

The domain declares only the types that the problem has objects of, and the predicates and
actions over them (``knoxel.planning.domain.new_problem``): Metric-FF refuses a declared type
without an object. So it is written from the same perceived scene and concepts as the problem.
"""

from knoxel.tasks import problem as problem_stage
from knoxel.tasks._blind import BlindContext
from knoxel.tasks._stage import Stage


def run(ctx: BlindContext) -> dict:
    return {"domain": problem_stage.build(ctx).domain_pddl}


STAGE = Stage(
    name="domain", inputs=("scene", "concepts"), outputs=("domain",), config=("planning.costs",),
    params=problem_stage.params, run=run,
    description="the PDDL domain: desks, a robot, pick/place/move with costs, capacity and amount, "
                "over the types the problem has objects of",
)
