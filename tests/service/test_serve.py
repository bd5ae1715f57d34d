"""`knoxel serve`: a scheduled deployment of the sweep flow on the session's Prefect server."""

import os
import shutil
import signal
import subprocess
import time

import pytest

from knoxel.store import Store
from tests.service.sweeps import EXPERIMENT1, SEEDS
from tests.support import BIN

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("sweep")]  # on the session's sweep

DEPLOYMENT = "knoxel-sweep/t"


def _wait_for_deployment(proc, log, timeout=120):
    from prefect.client.orchestration import get_client
    from prefect.exceptions import ObjectNotFound

    deadline = time.time() + timeout
    with get_client(sync_client=True) as client:
        while True:
            try:
                return client.read_deployment_by_name(DEPLOYMENT)
            except ObjectNotFound:
                pass
            if proc.poll() is not None or time.time() > deadline:
                raise AssertionError(f"no deployment {DEPLOYMENT} (serve exit {proc.poll()}): {log.read_text()[-3000:]}")
            time.sleep(1)


def test_serve_a_scheduled_sweep_and_run_it(sequential_sweep, prefect_server, tmp_path):
    from prefect.deployments import run_deployment

    assert sequential_sweep.proc.returncode == 0
    data = tmp_path / "served"
    shutil.copytree(sequential_sweep.data, data)  # its runs are cached: the served sweep is quick
    before = Store(data).versions("sweep")
    log = tmp_path / "serve.log"
    env = dict(os.environ, PREFECT_RUNNER_POLL_FREQUENCY="2")
    with open(log, "w") as fh:
        proc = subprocess.Popen([str(BIN / "knoxel"), "serve", "--cron", "0 3 * * *", str(EXPERIMENT1),
                                 "--seeds", SEEDS, "--data", str(data), "--name", "t", "--min-pass", "0.5"],
                                stdout=fh, stderr=subprocess.STDOUT, env=env)
    try:
        deployment = _wait_for_deployment(proc, log)
        assert [s.schedule.cron for s in deployment.schedules] == ["0 3 * * *"]
        assert deployment.parameters["seeds"] == [1, 2] and deployment.parameters["data_dir"] == str(data.resolve())
        assert deployment.parameters["min_pass"] == 0.5
        run = run_deployment(name=DEPLOYMENT, timeout=240, poll_interval=2)
        assert run.state is not None and run.state.is_completed(), (run.state, log.read_text()[-3000:])
        after = Store(data).versions("sweep")
        assert len(after) == len(before) + 1
        store = Store(data)
        df = store.load(store.latest("sweep"))
        assert list(df.seed) == [1, 2] and df.passed.all(), df.to_dict("records")
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
