"""Planner adapters through unified-planning's OneshotPlanner; every plan validated before return.

Each planner (SymK, Fast Downward, ENHSP) gets the model and goal form it handles; the default
chain gives SymK a budget to prove a plan optimal, then LAMA plans the committed goal and then
the real one. The chain and why: docs/design/planners.md.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass

import pandas as pd
import unified_planning.shortcuts as ups
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.plans import ActionInstance, SequentialPlan

from knoxel.planning.committed import commit
from knoxel.planning.actions import BY_NAME
from knoxel.planning.errors import PlanningError
from knoxel.planning.goals import grounded
from knoxel.planning.params import PlanningParams
from knoxel.planning.size import ground_actions
from knoxel.planning.task import PlanningTask

ups.get_environment().credits_stream = None

SOLVED = (Status.SOLVED_SATISFICING, Status.SOLVED_OPTIMALLY)
UNSOLVABLE = (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY)


@dataclass(frozen=True)
class PlannerSpec:
    """How one planner is called: the UP engine and the task form it is handed."""

    engine: str
    numeric: bool
    ground_goals: bool
    optimal: bool
    # its budget is CPU seconds of its search (the driver's limit), not wall seconds: whether
    # it finishes then depends on the task and the machine, not on how busy the machine is
    cpu_budget: bool = False


PLANNERS: dict[str, PlannerSpec] = {
    "fast-downward": PlannerSpec("fast-downward", numeric=False, ground_goals=False, optimal=False),
    "fast-downward-opt": PlannerSpec("fast-downward-opt", numeric=False, ground_goals=True, optimal=True),
    "enhsp": PlannerSpec("enhsp", numeric=True, ground_goals=True, optimal=False),
    "symk": PlannerSpec("symk-opt", numeric=False, ground_goals=False, optimal=True, cpu_budget=True),
}


@dataclass(frozen=True)
class Attempt:
    """One planner call: status, the plan mapped to the numeric problem (if any), wall time."""

    status: Status
    plan: SequentialPlan | None
    seconds: float
    log: str


def _literals_only(problem: ups.Problem) -> bool:
    """Every goal is a conjunction of (negated) atoms."""
    def literal(g) -> bool:
        return g.is_fluent_exp() or (g.is_not() and g.arg(0).is_fluent_exp())

    return all(all(literal(a) for a in (g.args if g.is_and() else [g])) for g in problem.goals)


# Fast Downward's driver (SymK's too) exits with this code when the search used up its CPU
# time limit (https://www.fast-downward.org/ExitCodes); UP reports it as INTERNAL_ERROR.
SEARCH_OUT_OF_TIME = "search exit code: 23"


def _engine(spec: PlannerSpec, problem: ups.Problem, cpu_budget: float | None = None):
    if spec.engine == "fast-downward-opt" and _literals_only(problem):
        # up-fast-downward's optimal engine moves the goal into the precondition of an extra
        # action, to keep disjunctive goals free of axioms. With a goal of literals only that
        # is not needed, and harmful: FD expands each negated literal of a multi-valued
        # variable into a disjunction (3^10 copies of that action in experiment 2). So call
        # the same A*/LM-cut search on the task as it is.
        return ups.OneshotPlanner(name="fast-downward", params={"fast_downward_search_config": "astar(lmcut())"})
    if cpu_budget is not None:
        # the driver's limit is whole seconds (it rounds down): round up, so a budget is never 0
        return ups.OneshotPlanner(name=spec.engine, params={"symk_search_time_limit": str(math.ceil(cpu_budget))})
    return ups.OneshotPlanner(name=spec.engine)


# Fast Downward's and SymK's drivers write their translated task to output.sas in their working
# folder (driver/arguments.py DEFAULT_SAS_FILE): two planners started from one folder read each
# other's task. os.chdir is process-wide, so each engine's command line is started instead in a
# temporary folder of that call's own, by this launcher (exec keeps the pid that UP's timeout kills).
_START_IN = "import os,sys; os.chdir(sys.argv[1]); os.execvp(sys.argv[2], sys.argv[2:])"


def _started_in(engine, folder: str):
    """The engine, its command lines started in ``folder``; a TypeError for an engine that runs no
    command line (nothing then says where it writes)."""
    from unified_planning.engines.pddl_planner import PDDLPlanner

    if not isinstance(engine, PDDLPlanner):
        raise TypeError(f"planner engine {engine.name} runs no command line: cannot give it a folder of its own")
    for name in ("_get_cmd", "_get_anytime_cmd"):
        build = getattr(engine, name, None)
        if build is None:
            continue

        def in_folder(domain: str, problem: str, plan: str, _build=build) -> list[str]:
            return [sys.executable, "-S", "-c", _START_IN, folder, *_build(domain, problem, plan)]

        setattr(engine, name, in_folder)
    return engine


def _run(task: PlanningTask, planner: str, timeout: float, concepts: list[int] | None = None,
         cpu_budget: float | None = None) -> Attempt:
    spec = PLANNERS[planner]
    problem, _ = task.variant(spec.numeric, spec.ground_goals, concepts)
    return _call(task, spec, problem, timeout, cpu_budget)


def _call(task: PlanningTask, spec: PlannerSpec, problem: ups.Problem, timeout: float,
          cpu_budget: float | None = None) -> Attempt:
    start = time.perf_counter()
    with warnings.catch_warnings():
        # ENHSP's declared problem kind does not cover every goal feature: UP warns, it works.
        warnings.filterwarnings("ignore", message="We cannot establish whether")
        # the translated task, plan and logs of this call, removed afterwards
        with tempfile.TemporaryDirectory(prefix="knoxel-planner-") as folder, \
                _engine(spec, problem, cpu_budget) as engine:
            result = _started_in(engine, os.path.abspath(folder)).solve(problem, timeout=timeout)
    seconds = time.perf_counter() - start
    log = "\n".join(m.message for m in (result.log_messages or []))
    status = result.status
    if cpu_budget is not None and status == Status.INTERNAL_ERROR and SEARCH_OUT_OF_TIME in log:
        status = Status.TIMEOUT
    plan = None
    if status in SOLVED and result.plan is not None:
        plan = _to_numeric(task, result.plan)
    return Attempt(status, plan, seconds, log)


def _run_committed(task: PlanningTask, planner: str, timeout: float) -> Attempt | None:
    """The planner on the committed goal (``committed.commit``); None where there is none."""
    literals = commit(task.goals, task.state)
    if literals is None:
        return None
    spec = PLANNERS[planner]
    problem, po = task.variant(spec.numeric, True)
    problem.clear_goals()
    F = po.model.fluents
    for rel, x, y in literals:
        problem.add_goal(F["on-desk"](po.obj(x)) if rel == "on-desk" else F[rel](po.obj(x), po.obj(y)))
    return _call(task, spec, problem, timeout)


def _to_numeric(task: PlanningTask, plan: SequentialPlan) -> SequentialPlan:
    """The same plan over the numeric problem's actions and objects."""
    out = []
    for ai in plan.actions:
        name = ai.action.name
        action = task.problem.action(name)
        args = [task.problem.object(p.object().name) for p in ai.actual_parameters[: task.model.arity[name]]]
        out.append(ActionInstance(action, args))
    return SequentialPlan(out)


def _reason(status: Status, planner: str, timeout: float) -> str:
    if status == Status.TIMEOUT:
        return f"{planner} timed out after {timeout:g} s"
    if status in UNSOLVABLE:
        return f"{planner} found the goal unsolvable ({status.name})"
    return f"{planner} failed ({status.name})"


def _culprits(task: PlanningTask, planner: str, timeout: float) -> tuple[list[int], str]:
    """The concepts whose goal alone is proven unplannable; all of them when none is.

    Only a proof counts: a concept whose goal alone merely times out is undecided, not a
    culprit, so which concepts are named never depends on how fast the machine is.
    """
    ids = task.concept_ids
    if len(ids) == 1:
        return ids, "its goal cannot be planned"
    alone = {c: _run(task, planner, timeout, [c]).status for c in ids}
    proven = [c for c, st in alone.items() if st in UNSOLVABLE]
    if proven:
        return proven, "its goal alone cannot be planned" if len(proven) == 1 else "each of their goals alone cannot be planned"
    if all(st in SOLVED for st in alone.values()):
        return ids, "each goal can be planned alone, but not all together"
    undecided = ", ".join(str(c) for c, st in alone.items() if st not in SOLVED)
    return ids, f"no concept's goal alone was proven unplannable (undecided within {timeout:g} s: concept(s) {undecided})"


def _valid(task: PlanningTask, plan: SequentialPlan) -> tuple[bool, str]:
    # UP's own validator, in this process: no outside tool, nothing written anywhere
    with ups.PlanValidator(name="sequential_plan_validator") as validator:
        check = validator.validate(task.problem, plan)
    return check.status.name == "VALID", str(check.reason)


def _fallback(params: PlanningParams) -> str | None:
    """The planner that takes over from an optimal one, if any."""
    if PLANNERS[params.planner].optimal and params.fallback not in ("none", params.planner):
        return params.fallback
    return None


def first_planner(task: PlanningTask, params: PlanningParams | None = None) -> str:
    """The planner ``solve`` runs first: ``params.planner``, unless it is an optimal planner with
    a fallback and either its budget is 0 or the task has more than ``optimal_size_limit``
    ground actions (``size.ground_actions``), too big to prove anything in the budget; then
    the fallback. A pure function of the task and the parameters, never of the machine.
    """
    params = params or task.params
    fallback = _fallback(params)
    if fallback is None:
        return params.planner
    if min(params.optimal_budget, params.timeout) <= 0 or ground_actions(task) > params.optimal_size_limit:
        return fallback
    return params.planner


def solve(task: PlanningTask, params: PlanningParams | None = None) -> pd.DataFrame:
    """A validated plan for the task as a ``schemas.planning.Plan`` table.

    ``params`` (default: the task's) selects the planner, its fallback and their time limits;
    the action costs are the task's. With a fallback, an optimal planner gets ``optimal_budget``
    seconds (CPU seconds of SymK's search within ``timeout`` wall; wall seconds, at most
    ``timeout``, for the others), or none when the task has more than ``optimal_size_limit``
    ground actions (``first_planner``); if it has not finished by then, the fallback planner
    plans, first a committed goal (``knoxel.planning.committed``), then, if that fails, the
    real goal, each within ``timeout``. The table's ``planner`` column names the planner whose plan it is and
    ``optimal`` says whether that plan is proven optimal.

    Raises ``PlanningError`` naming the concept(s) at fault when a goal is false in every
    state (a source with no possible target), when every planner failed, timed out or
    proved the goal unsolvable (the culprits are those proven unplannable alone), or when a
    returned plan does not validate.
    """
    params = params or task.params
    planner = params.planner
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r} (one of {sorted(PLANNERS)})")
    if params.costs != task.params.costs:
        raise ValueError("action costs are part of the task: build the task with these costs")
    # A grounded goal that simplifies to false needs no planner to be refuted.
    _, po = task.variant(True, True, [])
    false = [g.concept_id for g in task.goals if grounded(g, po, task.state).is_false()]
    if false:
        raise PlanningError(false, "no object satisfies the target properties for every source object: the goal is false in every state")

    fallback = _fallback(params)
    failures: list[str] = []
    table, proven = _plan_first(task, params, failures)
    if table is not None:
        return table
    if fallback and not proven:
        table = _plan_fallback(task, fallback, params.timeout, failures)
        if table is not None:
            return table
    culprit_planner = fallback if fallback and not proven else planner
    culprits, why = _culprits(task, culprit_planner, params.diagnosis_timeout)
    raise PlanningError(culprits, f"{'; '.join(failures)}; {why}")


def _plan_first(task: PlanningTask, params: PlanningParams, failures: list[str]) -> tuple[pd.DataFrame | None, bool]:
    """(the configured planner's plan or None, whether it proved the goal unsolvable); why not into ``failures``."""
    planner = params.planner
    spec = PLANNERS[planner]
    fallback = _fallback(params)
    budget = min(params.optimal_budget, params.timeout) if fallback else params.timeout
    if first_planner(task, params) != planner:
        if budget <= 0:
            failures.append(f"{planner} not run (optimal_budget 0)")
        else:
            failures.append(f"{planner} not run ({ground_actions(task)} ground actions > optimal_size_limit "
                            f"{params.optimal_size_limit})")
        return None, False
    cpu = bool(fallback) and spec.cpu_budget  # the budget is CPU seconds; timeout stays the wall limit
    wall = params.timeout if cpu else budget
    attempt = _run(task, planner, wall, cpu_budget=budget if cpu else None)
    if attempt.plan is not None:
        ok, reason = _valid(task, attempt.plan)
        if not ok:
            raise PlanningError(task.concept_ids, f"{planner} returned a plan that does not validate: {reason}")
        return plan_table(task, attempt.plan, planner, attempt.seconds, optimal=spec.optimal), False
    if cpu and attempt.status == Status.TIMEOUT and SEARCH_OUT_OF_TIME in attempt.log:
        failures.append(f"{planner} used up its CPU budget of {math.ceil(budget)} s (optimal_budget) after "
                        f"{attempt.seconds:.1f} s wall")
    else:
        failures.append(_reason(attempt.status, planner, wall))
    # a proof: no other planner will find a plan
    return None, attempt.status in UNSOLVABLE


def _plan_fallback(task: PlanningTask, fallback: str, timeout: float, failures: list[str]) -> pd.DataFrame | None:
    """The fallback planner's plan, of the committed goal first, then the real one; why not into ``failures``."""
    spent = 0.0
    for run, what in ((_run_committed, "on the committed goal"), (_run, "")):
        attempt = run(task, fallback, timeout)
        if attempt is None:
            continue
        spent += attempt.seconds
        if attempt.plan is not None:
            ok, reason = _valid(task, attempt.plan)
            if ok:
                return plan_table(task, attempt.plan, fallback, spent, optimal=False)
            failures.append(f"{fallback} {what} returned a plan that does not validate: {reason}".replace("  ", " "))
        else:
            failures.append(f"{_reason(attempt.status, fallback, timeout)} {what}".strip())
    return None


def plan_table(task: PlanningTask, plan: SequentialPlan, planner: str, seconds: float, optimal: bool) -> pd.DataFrame:
    costs = task.params.costs.model_dump()
    rows = [dict(step=i, action=ai.action.name, arguments=[str(p.object().name) for p in ai.actual_parameters],
                 cost=float(costs[BY_NAME[ai.action.name].kind]), planner=planner, planning_time=float(seconds),
                 optimal=bool(optimal))
            for i, ai in enumerate(plan.actions)]
    return pd.DataFrame(rows, columns=["step", "action", "arguments", "cost", "planner", "planning_time", "optimal"])
