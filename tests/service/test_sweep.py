"""`knoxel sweep` through the real CLI, Prefect server, simulator and planners.

The session's sweeps (experiment1 and place over seeds 1..3), sequentially and on a local Dask
cluster of two worker processes: both must give the same verdicts and the same concepts per
(scenario, seed).
"""

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from knoxel.store import Store
from knoxel.evaluation.sweep import COLUMNS, same_results
from tests.service.sweeps import EXPERIMENT1, SEEDS, run_sweep
from tests.support import BIN, SCENARIOS, knoxel_cli

pytestmark = pytest.mark.xdist_group("sweep")  # the session's sweeps are made where they are used

EXPECTED = [{"source": {"color": "yellow"}, "target": {"color": "green"}, "relation": "on"},
            {"source": {"color": "red"}, "target": {"color": "yellow"}, "relation": "on"}]


@pytest.mark.slow
def test_sequential_sweep_runs_judges_and_writes_the_sweep_artifact(sequential_sweep):
    s = sequential_sweep
    assert s.proc.returncode == 0, s.proc.stderr + s.proc.stdout[-3000:]
    assert "experiment1: 3/3 passed" in s.proc.stdout and "place: 3/3 passed" in s.proc.stdout, s.proc.stdout
    # each run says it ended, in order, before the table (issue 22: "run k of N")
    said = [ln for ln in s.proc.stdout.splitlines() if ln.startswith("run ")]
    assert [ln.split(":")[0] + ":" + ln.split(":")[1] for ln in said] == [
        f"run {k} of 6: {name} seed {seed}" for k, (name, seed) in
        enumerate([(n, seed) for n in ("experiment1", "place") for seed in (1, 2, 3)], start=1)], said
    assert all(ln.split(": ")[2].startswith("PASS") for ln in said), said
    df = s.table
    assert list(df.columns) == COLUMNS and list(zip(df.scenario, df.seed)) == [
        (n, seed) for n in ("experiment1", "place") for seed in (1, 2, 3)]
    assert df.passed.all() and (df.error == "").all(), df.to_dict("records")
    m = s.manifest
    assert m["runner"] == "sequential" and m["runs"] == 6 and m["passed"] == 6 and m["seeds"] == [1, 2, 3]
    for r in df.itertuples():
        # each run in its own data dir, inspectable with `knoxel show --data`
        assert r.data_dir == str(s.data / r.scenario / f"seed-{r.seed}")
        if r.scenario != "experiment1":
            continue
        shown = knoxel_cli("show", "concepts", "--data", r.data_dir, "--json")
        assert shown.returncode == 0, shown.stderr
        learned = [{k: c[k] for k in ("source", "target", "relation")} for c in json.loads(shown.stdout)]
        assert sorted(learned, key=json.dumps) == sorted(EXPECTED, key=json.dumps)
        assert json.loads(r.stage_seconds).keys() >= {"simulate", "plan", "execute", "outcome"}
        # the seed replaced the scenario's: the simulation's manifest says so
        store = Store(r.data_dir)
        assert store.manifest(store.current("true_poses"))["params"]["seed"] == r.seed


@pytest.mark.slow
def test_dask_sweep_gives_the_same_verdicts_and_concepts(sequential_sweep, dask_sweep):
    d = dask_sweep
    assert d.proc.returncode == 0, d.proc.stderr + d.proc.stdout[-3000:]
    assert "experiment1: 3/3 passed" in d.proc.stdout and "place: 3/3 passed" in d.proc.stdout, d.proc.stdout
    assert d.manifest["runner"] == "dask"
    assert same_results(sequential_sweep.table, d.table) == []
    # Dask's own log lines stay out of the user's way
    assert "distributed." not in d.proc.stderr, d.proc.stderr[-2000:]


# the session's sweeps' runs, named as a plain `knoxel run` names its run, and the sweep's own
NAMES = sorted([f"{n}-seed{k}" for n in ("experiment1", "place") for k in (1, 2, 3)] + ["sweep-experiment1+place-seeds1-3"])


def _flow_runs(sweep, client):
    """The flow runs of the session's server that started during ``sweep``, with knoxel's names."""
    from datetime import datetime, timezone

    from prefect.client.schemas.filters import FlowRunFilter, FlowRunFilterName, FlowRunFilterStartTime

    window = FlowRunFilterStartTime(after_=datetime.fromtimestamp(sweep.started, timezone.utc),
                                    before_=datetime.fromtimestamp(sweep.started + sweep.seconds, timezone.utc))
    return client.read_flow_runs(flow_run_filter=FlowRunFilter(start_time=window, name=FlowRunFilterName(any_=NAMES)))


@pytest.mark.slow
def test_sweep_flow_runs_are_named_after_their_scenarios_and_seeds(sequential_sweep, prefect_server):
    """The sweep's flow run says what it sweeps; its runs are named as a plain `knoxel run` names its run."""
    from prefect.client.orchestration import get_client

    assert sequential_sweep.proc.returncode == 0
    with get_client(sync_client=True) as client:
        runs = _flow_runs(sequential_sweep, client)
    assert sorted(r.name for r in runs) == NAMES


@pytest.mark.slow
def test_dask_runs_report_to_the_prefect_server(dask_sweep, prefect_server):
    """The runs made inside the Dask workers are flow runs (with their stage tasks) on the session's server."""
    from prefect.client.orchestration import get_client
    from prefect.client.schemas.filters import TaskRunFilter, TaskRunFilterFlowRunId

    assert dask_sweep.proc.returncode == 0
    with get_client(sync_client=True) as client:
        runs = _flow_runs(dask_sweep, client)
        assert sorted(r.name for r in runs) == NAMES  # the same names as a sequential sweep's
        assert all(r.state.is_completed() for r in runs), [(r.name, r.state) for r in runs]
        children = [r.id for r in runs if not r.name.startswith("sweep-")]
        tasks = client.read_task_runs(task_run_filter=TaskRunFilter(flow_run_id=TaskRunFilterFlowRunId(any_=children)))
    assert {t.name.rsplit("-", 1)[0] for t in tasks} >= {"simulate", "concepts", "plan", "outcome"}


@pytest.mark.slow
def test_the_live_line_says_which_run_of_the_sweep_is_running(sequential_sweep, tmp_path):
    """On a terminal each stage's line names its run (issue 22: sweeps show no "run k of N");
    a copy of the session's sweep, every stage served from the cache, on a pseudo-terminal."""
    from tests.e2e.test_run_progress import _run_on_a_terminal

    assert sequential_sweep.proc.returncode == 0
    data = tmp_path / "tty"
    shutil.copytree(sequential_sweep.data, data)
    code, shown = _run_on_a_terminal(["sweep", str(EXPERIMENT1), "--seeds", SEEDS, "--data", str(data)])
    assert code == 0, shown[-3000:]
    for k in (1, 2):
        for stage in ("simulate", "concepts", "execute"):
            assert f"run {k} of 2: experiment1 seed {k}: running {stage}" in shown, (k, stage, shown[-3000:])
    assert "run 2 of 2: experiment1 seed 2: PASS" in shown


@pytest.mark.slow
def test_a_failing_run_is_recorded_and_the_sweep_goes_on(sequential_sweep, tmp_path):
    """Seed 1's data dir cannot take a new plan version (a file where its folder goes): that run
    fails for real in stage plan; seed 2 (all stages cached) still runs and passes."""
    assert sequential_sweep.proc.returncode == 0
    data = tmp_path / "broken"
    shutil.copytree(sequential_sweep.data, data)
    plan_dir = data / "experiment1" / "seed-1" / "plan.parquet"
    shutil.rmtree(plan_dir)
    plan_dir.write_text("not a folder")
    r = run_sweep(data)
    # below the default --min-pass (every run passes): exit 1 with one line, after the table
    assert r.proc.returncode == 1, r.proc.stderr
    assert r.proc.stderr == "knoxel: sweep: 1/2 runs passed (50 %), below --min-pass 1 (100 %)\n", r.proc.stderr
    assert "experiment1: 1/2 passed (1 failed to run)" in r.proc.stdout, r.proc.stdout
    assert "ERROR" in r.proc.stdout and "PASS" in r.proc.stdout
    df = r.table.set_index("seed")
    assert not df.loc[1, "passed"] and df.loc[1, "error"].startswith("stage plan:"), df.loc[1].to_dict()
    assert "\n" not in df.loc[1, "error"]
    assert df.loc[1, "concepts_match"] and not df.loc[1, "goal_satisfied"]  # it learned; it did not reproduce
    assert df.loc[2, "passed"] and df.loc[2, "error"] == ""


@pytest.mark.slow
def test_a_planner_timeout_fails_every_run_with_its_error(sequential_sweep, tmp_path):
    assert sequential_sweep.proc.returncode == 0
    data = tmp_path / "timeout"
    shutil.copytree(sequential_sweep.data, data)
    r = run_sweep(data, "--set", "planning.timeout=0.001", "--set", "planning.diagnosis_timeout=0.001",
                  "--min-pass", "0")
    assert r.proc.returncode == 0, r.proc.stderr  # --min-pass 0: the sweep itself does not fail
    assert "experiment1: 0/2 passed (2 failed to run)" in r.proc.stdout, r.proc.stdout
    df = r.table
    assert list(df.seed) == [1, 2]  # the second run was made after the first failed
    assert not df.passed.any() and df.concepts_match.all()  # learning (cached) was fine; planning was not
    assert all(e.startswith("stage plan:") and "timed out" in e for e in df.error), list(df.error)
    assert r.manifest["overrides"] == {"planning.timeout": 0.001, "planning.diagnosis_timeout": 0.001}


@pytest.mark.parametrize("args, message", [
    (["--seeds", "5..1"], "--seeds '5..1'"),
    (["--seeds", SEEDS, "--runner", "spark"], "--runner spark: unknown runner"),
    (["--seeds", SEEDS, "--min-pass", "1.5"], "--min-pass 1.5: expected a fraction"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    r = knoxel_cli("sweep", EXPERIMENT1, "--data", tmp_path / "d", *args, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert r.stderr.startswith("knoxel: ") and message in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("kwargs, message", [
    ({"seeds": "one"}, "--seeds 'one'"),
    ({"address": "tcp://127.0.0.1:1"}, "--address"),
    ({"sets": ["planning.nope=1"]}, "--set planning.nope"),
    ({"sets": ["planning.timeout"]}, "expected SECTION.NAME=VALUE"),
])
def test_the_command_checks_its_input_before_running(tmp_path, kwargs, message):
    """The same checks as above, in process (the CLI turns each InputError into one line and exit 2)."""
    from knoxel.cli.commands.sweep import _inputs
    from knoxel.errors import InputError

    args = {"scenarios": [EXPERIMENT1], "seeds": SEEDS, "data": tmp_path / "d", "runner": "sequential",
            "address": None, "sets": None, **kwargs}
    with pytest.raises(InputError, match=re.escape(message)):
        _inputs(**args)
    assert not (tmp_path / "d").exists()


def test_the_command_gives_the_flow_absolute_paths(tmp_path, monkeypatch):
    from knoxel.cli.commands.sweep import _inputs

    monkeypatch.chdir(tmp_path)
    params = _inputs([EXPERIMENT1], "1..3", Path("d"), "dask", None, ["planning.timeout=5"])
    assert params == {"scenarios": [str(EXPERIMENT1.resolve())], "seeds": [1, 2, 3], "data_dir": str(tmp_path / "d"),
                      "runner": "dask", "address": None, "overrides": {"planning.timeout": 5}, "min_pass": 1.0}


def test_a_broken_scenario_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "experiment1.yaml").read_text().replace("seed: 1", "seed: one"))
    r = knoxel_cli("sweep", EXPERIMENT1, bad, "--seeds", SEEDS, "--data", tmp_path / "d", timeout=120)
    assert r.returncode == 2 and r.stderr.startswith(f"knoxel: {bad}: seed") and r.stderr.count("\n") == 1, r.stderr
    assert not (tmp_path / "d").exists()


def test_serve_needs_a_real_server(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env["PREFECT_HOME"] = str(tmp_path / "home")
    r = subprocess.run([str(BIN / "knoxel"), "serve", "--cron", "0 3 * * *", str(EXPERIMENT1), "--seeds", SEEDS,
                        "--data", str(tmp_path / "d")], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2 and "PREFECT_API_URL" in r.stderr and r.stderr.count("\n") == 1, r.stderr
