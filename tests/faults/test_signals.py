"""SIGINT (Ctrl-C) and SIGTERM sent to a real `knoxel run` while it runs: it stops at once, with
the shell's codes 130 and 143, writes no half version, and the rerun resumes from the last
stored stage (the stages stored before the signal are Cached).
"""

from __future__ import annotations

import signal
import time

import pytest

from knoxel.tasks import STAGES
from tests.support import SCENARIOS, knoxel_cli, stage_states
from tests.faults.helpers import check_data_dir, kill, start_cli

pytestmark = pytest.mark.slow

SCENARIO = SCENARIOS / "experiment1.yaml"
STOPS_WITHIN = 20.0  # s from the signal to the end of the process


# every output the stage declares: a run stopped between publishing two of them shows none (the
# store's rule), so a signal sent before the last one is published rightly reruns the stage
SIMULATE_OUTPUTS = STAGES["simulate"].outputs


def _stored(data, names=SIMULATE_OUTPUTS) -> bool:
    """Every output of stage simulate is published (a stage's outputs are published one by one)."""
    return all(any((v / "manifest.json").is_file() for v in (data / f"{n}.parquet").glob("*")) for n in names)


@pytest.fixture(scope="module", params=[signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def signalled(request, tmp_path_factory, prefect_server):
    data = tmp_path_factory.mktemp(f"signal-{request.param.name}") / "data"
    # as a terminal's foreground job: SIGINT at its default (a job started with `&` ignores it, and so would its child)
    proc = start_cli("run", SCENARIO, "--data", data, "--until", "keyframes",
                     preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 600
        while proc.poll() is None and not _stored(data) and time.time() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, f"the run ended before the signal: {proc.communicate()}"
        proc.send_signal(request.param)
        sent = time.time()
        out, err = proc.communicate(timeout=120)
        took = time.time() - sent
    finally:
        if proc.poll() is None:
            kill(proc)
    report = check_data_dir(data)
    rerun = knoxel_cli("run", SCENARIO, "--data", data, "--until", "keyframes")
    return {"sig": request.param, "rc": proc.returncode, "took": took, "err": err, "report": report,
            "rerun": rerun}


def test_the_run_stops_at_once_with_the_shell_code(signalled):
    s = signalled
    # the shell shows 128 + N for a process ended by signal N (Python's -N); knoxel may also exit 128 + N itself
    assert s["rc"] in (-s["sig"], 128 + s["sig"]), (s["rc"], s["err"][-2000:])
    assert s["took"] < STOPS_WITHIN, f"{s['took']:.1f} s after {s['sig'].name}"
    assert "Traceback" not in s["err"], s["err"][-2000:]


def test_nothing_half_written_and_the_rerun_resumes(signalled):
    s = signalled
    assert s["report"].problems == []
    r = s["rerun"]
    assert r.returncode == 0, r.stderr
    states = stage_states(r.stdout)
    assert states["simulate"] == "Cached", r.stdout + r.stderr  # stored before the signal: not run again
    assert states["keyframes"] == "Completed", r.stdout
