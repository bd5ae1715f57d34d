"""A planning task: perceived state + chosen goals, the written PDDL, and planner-ready variants."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import pandas as pd
import unified_planning.shortcuts as ups
from unified_planning.io.pddl_writer import ConverterToPDDLString

from knoxel.planning.domain import WorldModel, build_model, relevant_actions, write_pddl
from knoxel.planning.goals import ConceptGoal, choose_goals, concept_places, goals_table, grounded, quantified
from knoxel.planning.params import PlanningParams
from knoxel.planning.problem import Constants, ProblemObjects, WorldState, constant_names, make_problem, perceive_state


@dataclass(frozen=True)
class PlanningTask:
    """Everything the planner adapters need, and the artifacts the caller stores.

    ``problem`` is the numeric, quantified problem: the one written to PDDL and the one every
    plan is validated against.
    """

    state: WorldState
    goals: tuple[ConceptGoal, ...]
    params: PlanningParams
    constants: Constants
    model: WorldModel
    problem: ups.Problem
    objects: ProblemObjects
    domain_pddl: str
    problem_pddl: str
    goals_table: pd.DataFrame

    @property
    def concept_ids(self) -> list[int]:
        return [g.concept_id for g in self.goals]

    def goals_of(self, concepts: list[int] | None = None) -> list:
        """The goals of ``concepts`` (all when None)."""
        return [g for g in self.goals if concepts is None or g.concept_id in concepts]

    def kept_actions(self, model, concepts: list[int] | None = None):
        """The actions of ``model`` that the goals of ``concepts`` can need (``domain.relevant_actions``)."""
        return relevant_actions(model, {g.relation for g in self.goals_of(concepts)},
                                {r for r, _, _ in self.state.relations})

    def variant(self, numeric: bool, ground: bool, concepts: Sequence[int] | None = None,
                prune: bool = True) -> tuple[ups.Problem, ProblemObjects]:
        """The problem in the given model form and goal form, for a subset of the concepts.

        ``prune`` leaves out the actions that form relations no goal mentions and those that
        break relations absent from the initial state (``domain.relevant_actions``): a smaller
        search space with the same optimal cost.
        """
        model = self.model if numeric else build_model(self.params.costs, numeric=False)
        goals = self.goals_of(concepts)
        actions = self.kept_actions(model, concepts) if prune else None
        problem, po = make_problem(model, self.state, self.constants, self.problem.name, actions,
                                   {g.relation for g in goals})
        for g in goals:
            problem.add_goal(grounded(g, po, self.state) if ground else quantified(g, po))
        return problem, po


def build_task(
    scene: pd.DataFrame,
    concepts: pd.DataFrame,
    robot_desk: str,
    params: PlanningParams | None = None,
    desk_origins: Mapping[str, Sequence[float]] | None = None,
    name: str = "knoxel",
) -> PlanningTask:
    """Perceive the initial state, choose each concept's formula, and write domain and problem PDDL.

    ``scene``: a ``schemas.objects.Scene`` table; ``concepts``: a ``schemas.learning.Concepts``
    table; ``desk_origins``: desk id -> (x, y) world origin (m), needed for ``at`` concepts and
    to make empty desks known. Returns a ``PlanningTask`` whose ``domain_pddl``/``problem_pddl``
    are plain PDDL2.1 text with the goals in the paper's quantified form.
    """
    params = params or PlanningParams()
    state = perceive_state(scene, robot_desk, desk_origins, concept_places(concepts))
    goals = tuple(choose_goals(concepts, state))
    constants = constant_names(state, [kv for g in goals for kv in g.constants()])
    model = build_model(params.costs, numeric=True)
    problem, po = make_problem(model, state, constants, name, relations={g.relation for g in goals})
    for g in goals:
        problem.add_goal(quantified(g, po))
    domain_text, problem_text, writer = write_pddl(problem)
    converter = ConverterToPDDLString(problem.environment, writer.get_pddl_name)
    texts = {g.concept_id: converter.convert(quantified(g, po)) for g in goals}
    return PlanningTask(state, goals, params, constants, model, problem, po,
                        domain_text, problem_text, goals_table(goals, texts))
