"""The Python API and its example notebook, on a real run (simulator, planners, Prefect server).

What the API returns is checked against the data dir read without knoxel: the run record's
versions and plain pandas on the Parquet files, and json on the outcome file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
import pandas as pd
import pytest
from nbclient import NotebookClient

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def notebook_run(tmp_path_factory, prefect_server):
    data = tmp_path_factory.mktemp("api") / "e1"
    nb = nbformat.read(ROOT / "examples" / "api.ipynb", as_version=4)
    os.environ["KNOXEL_EXAMPLE_DATA"] = str(data)
    try:
        NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    finally:
        os.environ.pop("KNOXEL_EXAMPLE_DATA", None)
    return nb, data


def _current(data: Path, name: str) -> Path:
    """The version the newest run record names, found without knoxel's store."""
    records = sorted((data / "runs").glob("*.json"))
    version = json.loads(records[-1].read_text())["artifacts"][name]
    folder = data / f"{name}.parquet" / version
    return next(folder.glob(f"{name}.parquet"))


def test_notebook_runs_and_prints_nothing_of_its_own(notebook_run):
    nb, _ = notebook_run
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not any(o.get("output_type") == "error" for o in c.outputs) for c in code)
    run_cell = code[0]
    # the run cell shows its value (the stage table) and no printed or logged stream
    assert not [o for o in run_cell.outputs if o.get("output_type") == "stream"], run_cell.outputs
    assert "simulate" in run_cell.outputs[-1]["data"]["text/plain"]


def test_run_result_matches_the_data_dir(notebook_run, prefect_server):
    import knoxel

    _, data = notebook_run
    result = knoxel.run("experiment1", data=data)  # the notebook's run again: every stage Cached
    assert set(result.stages["state"]) == {"Cached"}
    pd.testing.assert_frame_equal(result.concepts.reset_index(drop=True),
                                  pd.read_parquet(_current(data, "concepts")).reset_index(drop=True))
    pd.testing.assert_frame_equal(result.plan.reset_index(drop=True),
                                  pd.read_parquet(_current(data, "plan")).reset_index(drop=True))
    records = sorted((data / "runs").glob("*.json"))
    version = json.loads(records[-1].read_text())["artifacts"]["outcome"]
    raw = json.loads(next((data / "outcome.json" / version).glob("outcome.json")).read_text())
    assert result.outcome.goal_satisfied == raw["goal_satisfied"]
    assert result.outcome.goal_satisfied_truth == raw["goal_satisfied_truth"]
    assert result.outcome.plan_cost == raw["plan_cost"] and result.outcome.plan_length == len(result.plan)
    assert result.passed == (raw["goal_satisfied"] and raw["goal_satisfied_truth"])


def test_load_and_kedro_catalog_read_the_current_versions(notebook_run):
    import knoxel

    _, data = notebook_run
    d = knoxel.load(data)
    expected = pd.read_parquet(_current(data, "knoxels"))
    pd.testing.assert_frame_equal(d["knoxels"].reset_index(drop=True), expected.reset_index(drop=True))
    catalog = knoxel.kedro_catalog(data)
    pd.testing.assert_frame_equal(catalog.load("knoxels").reset_index(drop=True), expected.reset_index(drop=True))
    # an older version by name, the same way
    first = d.versions("frames")[0]
    assert len(d.read("frames", first)) == len(pd.read_parquet(next((data / "frames.parquet" / first).glob("*.parquet"))))


def test_bad_input_is_one_error_and_writes_nothing(tmp_path):
    import knoxel
    from knoxel.errors import KnoxelError

    with pytest.raises(KnoxelError) as e:
        knoxel.run("experiment1", data=tmp_path / "d", overrides={"learn.no_such_parameter": 1})
    assert "no_such_parameter" in str(e.value)
    assert not (tmp_path / "d").exists()


def test_a_script_without_a_main_guard_runs_once(tmp_path, prefect_server):
    """A plain script calling knoxel.run at its top level (no ``if __name__ == "__main__":``): the
    sealed learner's process must not run it again (multiprocessing's spawn did: a second flow run)."""
    import subprocess
    import sys

    data = tmp_path / "d"
    script = tmp_path / "unguarded.py"
    script.write_text("import knoxel\n"
                      f"r = knoxel.run('experiment1', data={str(data)!r}, until='keyframes')\n"
                      "print('script ran:', dict(zip(r.stages.stage, r.stages.state))['keyframes'])\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    said = (proc.stdout + proc.stderr).count("script ran:")
    assert said == 1 and "script ran: Completed" in proc.stdout, (proc.stdout, proc.stderr[-2000:])
    records = [json.loads(f.read_text()) for f in (data / "runs").glob("*.json")]
    assert len(records) == 1, records  # one flow run wrote its record
    assert "keyframes" in records[0]["artifacts"]  # and the sealed stage ran in it


def test_a_warm_run_reads_no_table_until_one_is_asked_for(notebook_run, prefect_server):
    """What keeps `knoxel.run` as cheap as the command line (issue 22): a run whose every stage is
    Cached gives its outcome and verdict without importing pandas, as the command's summary
    does; the first table asked for is read then, and is the stored one."""
    import subprocess
    import sys

    _, data = notebook_run
    script = (f"import sys, json, knoxel\nr = knoxel.run('experiment1', data={str(data)!r})\n"
              "before = 'pandas' in sys.modules\nplan = r.plan\n"
              "print(json.dumps({'before': before, 'after': 'pandas' in sys.modules, 'passed': r.passed,"
              " 'steps': len(plan), 'states': sorted(set(r.stages['state']))}))\n")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got == {"before": False, "after": True, "passed": True, "states": ["Cached"],
                   "steps": len(pd.read_parquet(_current(data, "plan")))}, got
