"""Regression sweeps: one row per run (scenario, seed), judged by the rule of docs/scenarios.md."""

from typing import Optional

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class Sweep(Table):
    scenario: Series[str] = col("scenario name")
    scenario_path: Series[str] = col("the scenario file")
    # Optional so that sweeps stored before families existed still read as history.
    family: Optional[Series[str]] = col("the scenario's concept family (`family:` of a generated scenario); '' when none")
    seed: Series[int] = col("the seed the run used (replacing the scenario's)")
    data_dir: Series[str] = col("the run's own data dir, where its artifacts stay inspectable")
    passed: Series[bool] = col("the run passes the judging rule of docs/scenarios.md")
    concepts_match: Series[bool] = col("learned and expected concepts match one to one")
    goal_satisfied: Series[bool] = col("the goal holds as the learning robot perceives it")
    goal_satisfied_truth: Series[bool] = col("the goal holds by the simulator's exact poses")
    relations_match: Series[bool] = col("relations equal expect.relations (true when not given)")
    concepts: Series[str] = col("JSON list of the learned concepts (source, target, relation, formula, words)")
    formulas: Series[str] = col("the formulas applied, comma-separated in concept order")
    plan_cost: Series[float] = col("cost of the plan; null when no plan was made", nullable=True)
    plan_length: Series[float] = col("actions in the plan; null when no plan was made", nullable=True)
    stage_seconds: Series[str] = col("JSON object: stage -> wall seconds (cached stages count ~0)")
    seconds: Series[float] = col("wall time of the whole run (s)", ge=0)
    error: Series[str] = col("the one-line error of a failed run; '' when it ran through")
