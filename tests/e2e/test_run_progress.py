"""Every stage shows that it is running, on a terminal only (issue 22: "only two stages show
progress, leaving 10 to 20 s of blank screen").

A real `knoxel run` on a pseudo-terminal (the real CLI, Prefect server, simulator and planners):
what it draws, its escape codes removed, names each stage of the run while it runs, with the
simulator's and the executor's bars inside. The session's ordinary run of the same scenario,
its stdout a pipe, has none of it.
"""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import time

import pytest

from tests.support import BIN, SCENARIOS

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("run-experiment1")]

_ESCAPE = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def _run_on_a_terminal(args: list[str], timeout: float = 900) -> tuple[int, str]:
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="120", LINES="40", TERM="xterm")
    env.pop("KNOXEL_PROGRESS", None)
    proc = subprocess.Popen([str(BIN / "knoxel"), *args], stdin=slave, stdout=slave, stderr=slave, env=env)
    os.close(slave)
    chunks, deadline = [], time.time() + timeout
    try:
        while time.time() < deadline:
            ready, _, _ = select.select([master], [], [], 5)
            if not ready:
                if proc.poll() is not None:
                    break
                continue
            try:
                data = os.read(master, 65536)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    return proc.returncode, _ESCAPE.sub("", b"".join(chunks).decode(errors="replace"))


@pytest.fixture(scope="module")
def shown(tmp_path_factory, prefect_server) -> str:
    data = tmp_path_factory.mktemp("tty") / "experiment1"
    code, text = _run_on_a_terminal(["run", str(SCENARIOS / "experiment1.yaml"), "--data", str(data)])
    assert code == 0, text[-3000:]
    return text


def _stages() -> list[str]:
    from knoxel.tasks import ORDER

    return list(ORDER)


def test_every_stage_shows_it_is_running_on_a_terminal(shown):
    missing = [s for s in _stages() if f"running {s}" not in shown]
    assert not missing, f"no 'running <stage>' line for {missing}"
    for bar in ("simulating demonstrations", "executing the plan"):  # the long stages' bars, inside
        assert bar in shown, bar
    assert "PASS by the judging rule" in shown  # and the display is gone before the verdict


def test_nothing_of_it_off_a_terminal(scenario_runs):
    _, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr
    assert not re.search(r"running (%s)\b" % "|".join(_stages()), r.stdout + r.stderr)
    assert "simulating demonstrations" not in r.stdout + r.stderr


def test_demo_side_by_side_tells_the_command_each_stage_of_each_run(scenario_runs, tmp_path):
    """`knoxel demo`'s workers draw nothing themselves (two bars would overwrite each other); each
    tells the command every stage it starts, which the command shows one line per run. Two real
    worker processes on copies of the session's run (every stage found in the cache)."""
    import shutil

    from knoxel.cli.commands.demo import Finished, side_by_side
    from knoxel.tasks import RunSpec

    data, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr
    specs = []
    for k in range(2):
        shutil.copytree(data, tmp_path / f"copy{k}")
        specs.append(RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(tmp_path / f"copy{k}")))
    told: dict[int, list] = {0: [], 1: []}
    outcomes = list(side_by_side(specs, 2, lambda i, stage: told[i].append(stage)))
    assert all(isinstance(o, Finished) for o in outcomes), outcomes
    assert told[0] == told[1] == [*_stages(), None], told
