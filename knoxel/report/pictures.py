"""The moving pictures of a run for its report: one GIF per demonstration and one of the reproduction.

The worlds are rebuilt from what the run recorded, not from whatever the scenario file says
now: the ``simulate`` stage's manifest holds the desks and demonstrations it simulated, the
``execute`` stage's manifest the reproduction and simulator parameters it used. The scenario
file (from the run record) only fills in what the manifests do not hold.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from knoxel.errors import KnoxelError
from knoxel.report.summary import RunSummary, candidate_paths

log = logging.getLogger("knoxel.report")


@dataclass
class Movie:
    title: str
    gif: bytes | None
    missing: str = ""


def _params(summary: RunSummary, name: str) -> dict[str, Any]:
    ref = summary.refs.get(name)
    if ref is None:
        return {}
    try:
        return summary.store.manifest(ref).get("params") or {}
    except KnoxelError:
        return {}


def _sim_params(params: dict[str, Any]):
    from knoxel.sim import SimParams

    try:
        return SimParams(**(params.get("sim") or {}))
    except (TypeError, ValueError):
        return SimParams()


def scenario_for(summary: RunSummary, part: str):
    """The run's scenario as far as ``part`` ("demonstrations" or "reproduction") needs it; None
    when the run's records do not say enough."""
    from knoxel.scenario import Scenario, load_scenario

    base: dict[str, Any] = {}
    if summary.scenario_path:
        for p in candidate_paths(summary.store, summary.scenario_path):
            try:
                if p.is_file():
                    base = load_scenario(p).model_dump(mode="json", by_alias=True)
                    break
            except (KnoxelError, OSError, ValueError):
                continue
    sim = _params(summary, "true_poses")
    exe = _params(summary, "execution_log")
    d = dict(base)
    if part == "demonstrations" and sim:
        d.update({k: sim[k] for k in ("desks", "demonstrations", "seed") if k in sim})
    if part == "reproduction" and exe:
        d.update({k: exe[k] for k in ("desks", "seed") if k in exe})
        if "scenario_vision" in exe:  # the manifest's "vision" is the camera's config section
            d["vision"] = exe["scenario_vision"]
        if "reproduction" in exe:
            d["reproduction"] = dict(exe["reproduction"], expect=(base.get("reproduction") or {}).get("expect", {}))
    d.setdefault("name", summary.scenario if summary.scenario else "run")
    if part == "demonstrations" and "reproduction" not in d and d.get("demonstrations"):
        # the pictures of the demonstrations do not need the reproduction; the model does
        demo = d["demonstrations"][0]
        d["reproduction"] = {"robot": {"desk": demo["desk"]},
                             "objects": [dict(demo["objects"][0], desk=demo["desk"])]}
    try:
        return Scenario.model_validate(d)
    except ValueError as e:
        log.debug("cannot rebuild the scenario for %s: %s", part, e)
        return None


def movies(summary: RunSummary) -> list[Movie]:
    """One Movie per demonstration and one of the reproduction; a Movie that cannot be made
    says why in ``missing``."""
    from knoxel.figures.animation import (demonstration_gif, demonstration_states_gif, reproduction_gif,
                                          reproduction_states_gif)
    from knoxel.progress import busy

    out: list[Movie] = []
    poses = summary.load("true_poses")
    if poses is None:
        out.append(Movie("demonstrations", None, summary.why_missing("true_poses")))
    else:
        scenario = scenario_for(summary, "demonstrations")
        params = _sim_params(_params(summary, "true_poses"))
        states = summary.load("body_states")  # None in a data dir made before they were recorded
        demos = sorted(int(d) for d in poses["demo"].unique())
        for demo in demos:
            title = f"demonstration {demo}"
            if scenario is None or demo >= len(scenario.demonstrations):
                out.append(Movie(title, None, "the scenario of this run cannot be rebuilt (file moved or changed?)"))
                continue
            try:
                with busy(f"animating {title}"):
                    gif = (demonstration_states_gif(scenario, demo, states, params) if states is not None
                           else demonstration_gif(scenario, demo, poses, params))
                out.append(Movie(title, gif))
            except Exception as e:  # noqa: BLE001 - a picture must never break the report
                out.append(Movie(title, None, f"could not render: {type(e).__name__}: {e}"))
    log_df = summary.load("execution_log")
    title = "reproduction"
    if log_df is None:
        out.append(Movie(title, None, summary.why_missing("execution_log")))
    else:
        scenario = scenario_for(summary, "reproduction")
        if scenario is None:
            out.append(Movie(title, None, "the scenario of this run cannot be rebuilt (file moved or changed?)"))
        else:
            try:
                params = _sim_params(_params(summary, "execution_log"))
                states = summary.load("reproduction_states")
                with busy(f"animating the {title}"):
                    gif = (reproduction_states_gif(scenario, states, params) if states is not None
                           else reproduction_gif(scenario, log_df, summary.load("final_truth"), params))
                out.append(Movie(title, gif))
            except Exception as e:  # noqa: BLE001
                out.append(Movie(title, None, f"could not render: {type(e).__name__}: {e}"))
    return out
