"""`knoxel demo` of several scenarios: run side by side, reported in the order given, each judged alone.

"no-green" is experiment 1 with no green object to reproduce on, so its learned "yellow on
green" cannot be planned: its run fails at a stage while the others pass.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

from knoxel.store import LOCK, Store
from tests.support import BIN, ROOT, SCENARIOS, knoxel_cli

pytestmark = pytest.mark.slow


def _copy(tmp_path: Path, name: str, drop: str | None = None) -> Path:
    text = (SCENARIOS / "experiment1.yaml").read_text().replace("name: experiment1", f"name: {name}")
    if drop is not None:
        lines = [ln for ln in text.splitlines() if drop not in ln]
        assert len(lines) == len(text.splitlines()) - 1
        text = "\n".join(lines) + "\n"
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def _demo(*args, env: dict | None = None) -> subprocess.CompletedProcess:
    """`knoxel demo` with stdout and stderr in one stream, in the order they were written."""
    return subprocess.run([str(BIN / "knoxel"), "demo", *map(str, args)], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, cwd=ROOT, env=env, timeout=900)


def _summaries(out: str) -> list[str]:
    """Each heading (without its wall time), summary and error line; not the stage tables, whose
    states say Completed in one run and Cached in the next."""
    kept, keep = [], False
    for line in out.splitlines():
        if "  (data: " in line:
            kept.append(re.sub(r", \d+ s\)$", ")", line))
        keep = keep or line == "summary"
        if keep or line.startswith("knoxel:"):
            kept.append(line)
        keep = keep and not line.startswith(("PASS", "FAIL"))
    return kept


def _states(out: str, heading: str) -> list[str]:
    """The stage states of the table printed under ``heading``."""
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(heading))
    states = []
    for line in lines[start + 1:]:
        if line == "summary":
            return states
        cells = [c.strip() for c in line.strip("│").split("│")]
        if len(cells) == 3 and cells[1] in ("Completed", "Cached", "Failed", "Skipped"):
            states.append(cells[1])
    raise AssertionError(f"no summary after {heading!r}")


def test_demo_runs_side_by_side_and_reports_each_in_the_order_given(tmp_path, prefect_home):
    """Three scenarios, two at a time, the first one twice (one data dir), one failing; on a
    background server of a private Prefect home that the command itself starts."""
    good, bad = _copy(tmp_path, "experiment1"), _copy(tmp_path, "no-green", drop="green_prism_r")
    data = tmp_path / "data"
    env = {k: v for k, v in os.environ.items() if k != "PREFECT_API_URL"}
    env.update(PREFECT_HOME=str(prefect_home(tmp_path / "prefect-home")), KNOXEL_SERVER_IDLE_TIMEOUT="600")
    try:
        side = _demo(good, bad, good, "--data", data, "--jobs", "2", env=env)
        status = subprocess.run([str(BIN / "knoxel"), "server", "status"], env=env, capture_output=True, text=True)
        said = _stages_said(data)
        recorded = _task_runs(re.search(r"API (http://\S+/api)", status.stdout).group(1), said) \
            if status.returncode == 0 else []
        # One at a time in the command's own process (everything now cached) says the same.
        one = _demo(good, bad, good, "--data", data, "--jobs", "1", env=env)
    finally:
        subprocess.run([str(BIN / "knoxel"), "server", "stop"], env=env, capture_output=True)
    out = side.stdout
    assert side.returncode == 1, out[-3000:]
    assert "Traceback" not in out and "running 3 scenarios side by side, 2 at a time" in out
    assert status.returncode == 0, status.stdout + status.stderr  # the server the command started

    heading = f"{good}  (data: {data / 'experiment1'}"
    errors = [ln for ln in out.splitlines() if ln.startswith("knoxel:")]
    assert len(errors) == 1 and str(bad) in errors[0] and "stage plan" in errors[0], errors
    # In the order given, whichever ended first: good, then bad's line, then good again.
    first = out.index(heading)
    second = out.index(heading, first + 1)
    assert first < out.index("PASS by the judging rule") < out.index(errors[0]) < second
    assert out.count("PASS by the judging rule") == 2
    # The second run of the same data dir started after the first ended: it found every stage cached.
    assert set(_states(out[second:], heading)) == {"Cached"}

    ok = Store(data / "experiment1")
    assert ok.load(ok.current("outcome"))["goal_satisfied"] is True
    records = sorted((data / "no-green" / "runs").glob("*.json"))
    assert len(records) == 2  # side by side, then one at a time
    record = json.loads(records[0].read_text())
    states = {s["stage"]: s["state"] for s in record["stages"]}
    assert states["concepts"] == "Completed" and states["plan"] == "Failed", states
    assert "outcome" not in record["artifacts"]

    assert one.returncode == 1 and "side by side" not in one.stdout
    assert _summaries(one.stdout) == _summaries(out) and len(_summaries(out)) > 10

    # Prefect's server has every stage of the side-by-side runs as its run record says it ended: a
    # worker process ends without the interpreter's teardown, but not before Prefect sent its records.
    assert recorded == said


def _stages_said(data: Path) -> list[tuple[str, str, str]]:
    """(scenario, stage, state) of every stage that ran or was found in the side-by-side runs, as their
    run records (the first two of experiment1's, the first of no-green's) say it ended."""
    return sorted((name, stage["stage"], stage["state"]) for name in ("experiment1", "no-green")
                  for path in sorted((data / name / "runs").glob("*.json"))[: 2 if name == "experiment1" else 1]
                  for stage in json.loads(path.read_text())["stages"] if stage["state"] != "Skipped")


def _task_runs(api: str, expected: list, wait: float = 60.0) -> list[tuple[str, str, str]]:
    """(scenario, task, state) of every task run on the server, once they are ``expected`` or ``wait``
    seconds have passed (the server records them from Prefect's events, a moment after they were sent)."""
    def post(path: str) -> list[dict]:
        req = urllib.request.Request(f"{api}/{path}", data=b"{}", headers={"content-type": "application/json"})
        with urllib.request.urlopen(req, timeout=30) as r:
            return json.loads(r.read())

    deadline = time.time() + wait
    while True:
        flows = {f["id"]: f["name"].removesuffix("-seed1") for f in post("flow_runs/filter")}
        found = sorted((flows.get(t["flow_run_id"], "?"), t["name"], t["state_name"]) for t in post("task_runs/filter"))
        if found == expected or time.time() > deadline:
            return found
        time.sleep(1)


def _holder(lock: Path) -> int | None:
    """The pid of a process with ``lock`` open (a run in that data dir holds it while it runs)."""
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if any(os.readlink(fd) == str(lock) for fd in (proc / "fd").iterdir()):
                return int(proc.name)
        except OSError:
            continue
    return None


def test_a_run_whose_process_is_killed_fails_alone(tmp_path, prefect_server):
    doomed, good = _copy(tmp_path, "doomed"), _copy(tmp_path, "experiment1")
    data = tmp_path / "data"
    demo = subprocess.Popen([str(BIN / "knoxel"), "demo", str(doomed), str(good), "--data", str(data), "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    try:
        deadline, pid = time.time() + 300, None
        while pid is None and time.time() < deadline and demo.poll() is None:
            time.sleep(0.2)
            pid = _holder(data / "doomed" / LOCK)
        assert pid is not None and pid != demo.pid, "the doomed run never started"
        os.kill(pid, signal.SIGKILL)
        out, _ = demo.communicate(timeout=600)
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 1, out[-3000:]
    errors = [ln for ln in out.splitlines() if ln.startswith("knoxel:")]
    assert len(errors) == 1 and str(doomed) in errors[0] and "killed by SIGKILL" in errors[0], errors
    assert out.index(errors[0]) < out.index(f"{good}  (data: ") < out.index("PASS by the judging rule")
    ok = Store(data / "experiment1")
    assert ok.load(ok.current("outcome"))["goal_satisfied"] is True


def test_demo_of_a_broken_file_runs_nothing_and_exits_2(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nseed: 1\n")
    also = tmp_path / "also.yaml"
    also.write_text((SCENARIOS / "experiment1.yaml").read_text().replace("seed: 1", "seed: one"))
    data = tmp_path / "data"
    r = knoxel_cli("demo", SCENARIOS / "experiment1.yaml", broken, also, "--data", data)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and str(broken) in lines[0] and str(also) in lines[1] and "seed" in lines[1], lines
    assert not data.exists() and r.stdout == ""
    s = knoxel_cli("demo", SCENARIOS / "experiment1.yaml", "--set", "sim.nonsense=1", "--data", data)
    assert s.returncode == 2 and len(s.stderr.strip().splitlines()) == 1 and "sim.nonsense" in s.stderr, s.stderr
    assert not data.exists()
