"""A sweep's history, its report and failing loudly, with real runs.

Two scenarios (experiment1 and place, each given a `family:` as `knoxel generate` writes it)
and two seeds, swept twice into one data dir so that the history has two versions. The first
sweep passes. Before the second, seed 1 of experiment1 is made to fail for real in stage
plan (a file where its plan versions go), and the second sweep sets a parameter that breaks
what `place` learns (`learn.place_decimals=0` rounds the learned place to the desk origin),
so its runs are judged failures: the sweep is below the default --min-pass and must fail
loudly. The runs of the first come from the session's sequential sweep (cached stages).
"""

from __future__ import annotations

import base64
import html as html_module
import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest
from PIL import Image

from tests.support import SCENARIOS, knoxel_cli

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("sweep")]  # on the session's sweep

CHROMIUM = Path("/usr/bin/chromium")
SEEDS = "1..2"
BREAK = ("--set", "learn.place_decimals=0")


class Hook:
    """A webhook on loopback that keeps what is POSTed to it: where the notification goes."""

    def __init__(self) -> None:
        import http.server
        import threading

        received = self.received = []

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_POST(self):  # noqa: N802 - http.server's name
                received.append(self.rfile.read(int(self.headers.get("Content-Length") or 0)).decode())
                self.send_response(200)
                self.end_headers()

            def log_message(self, *args):
                pass

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/notify"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()


def _automation(hook: Hook, tmp: Path) -> subprocess.CompletedProcess:
    """docs/sweep-failed-automation.yaml on the session's server, notifying ``hook`` (a real
    custom-webhook notification block), made the way docs/service.md says."""
    from prefect.blocks.notifications import CustomWebhookNotificationBlock

    from tests.support import BIN, ROOT

    block = CustomWebhookNotificationBlock(name="knoxel-sweep-test", url=hook.url, method="POST",
                                           allow_private_urls=True,
                                           json_data={"subject": "{{subject}}", "body": "{{body}}"})
    block_id = block.save("knoxel-sweep-test-hook", overwrite=True)
    text = (ROOT / "docs" / "sweep-failed-automation.yaml").read_text().replace("BLOCK_ID", str(block_id))
    (tmp / "automation.yaml").write_text(text)
    return subprocess.run([str(BIN / "prefect"), "automation", "create", "--from-file", str(tmp / "automation.yaml")],
                          capture_output=True, text=True, timeout=120)


class Sweeps:
    def __init__(self, root: Path):
        self.root = root
        self.hook = Hook()
        self.automation: subprocess.CompletedProcess | None = None
        self.data = root / "hist"
        self.scenarios = [root / "sc" / "experiment1.yaml", root / "sc" / "place.yaml"]
        self.procs: list[subprocess.CompletedProcess] = []

    def sweep(self, *args: str, data: Path | None = None) -> subprocess.CompletedProcess:
        return knoxel_cli("sweep", *self.scenarios, "--seeds", SEEDS, "--data", data or self.data, *args, timeout=900)

    def tables(self) -> list[tuple[str, pd.DataFrame]]:
        """The stored sweep tables read with plain pandas, oldest first (not through knoxel)."""
        root = self.data / "sweep.parquet"
        return [(v.name, pd.read_parquet(v / "sweep.parquet")) for v in sorted(root.iterdir())
                if (v / "manifest.json").is_file()]


@pytest.fixture(scope="module")
def sweeps(sequential_sweep, tmp_path_factory, prefect_server) -> Sweeps:
    assert sequential_sweep.proc.returncode == 0
    s = Sweeps(tmp_path_factory.mktemp("history"))
    (s.root / "sc").mkdir()
    for path, family in zip(s.scenarios, ("stack", "place")):
        path.write_text((SCENARIOS / path.name).read_text() + f"\nfamily: {family}\n")
    for name in ("experiment1", "place"):  # seeds 1..2 of the session's sweep: every stage cached
        for seed in (1, 2):
            shutil.copytree(sequential_sweep.data / name / f"seed-{seed}", s.data / name / f"seed-{seed}")
    s.procs.append(s.sweep())
    s.automation = _automation(s.hook, s.root)  # before the failing sweep
    plan = s.data / "experiment1" / "seed-1" / "plan.parquet"
    shutil.rmtree(plan)
    plan.write_text("not a folder")
    s.procs.append(s.sweep(*BREAK))
    return s


def test_the_first_sweep_passes_and_the_second_fails_loudly(sweeps):
    first, second = sweeps.procs
    assert first.returncode == 0, first.stderr + first.stdout[-3000:]
    assert "first sweep in this data dir" in first.stdout
    assert second.returncode == 1, second.stderr + second.stdout[-3000:]
    assert second.stderr == "knoxel: sweep: 1/4 runs passed (25 %), below --min-pass 1 (100 %)\n", second.stderr
    # the table and what changed are printed before the failure
    assert "ERROR" in second.stdout and "FAIL" in second.stdout and "PASS" in second.stdout
    assert "since the sweep before: stopped passing: experiment1, place" in second.stdout, second.stdout
    assert "family place: 0/2 passed" in second.stdout
    (v1, t1), (v2, t2) = sweeps.tables()
    assert t1.passed.all() and list(t1.family) == ["stack", "stack", "place", "place"]
    t2 = t2.set_index(["scenario", "seed"])
    assert t2.loc[("experiment1", 1), "error"].startswith("stage plan:")
    assert t2.loc[("experiment1", 2), "passed"]
    assert not t2.loc[("place", 1), "concepts_match"] and not t2.loc[("place", 2), "concepts_match"]


def test_a_lower_min_pass_lets_the_same_sweep_through(sweeps, tmp_path):
    data = tmp_path / "copy"
    shutil.copytree(sweeps.data, data)
    r = sweeps.sweep(*BREAK, "--min-pass", "0.25", data=data)
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    assert "experiment1: 1/2 passed (1 failed to run)" in r.stdout and r.stderr == ""


def test_the_prefect_flow_runs_end_failed_below_min_pass_with_their_artifacts(sweeps, prefect_server):
    from prefect.client.orchestration import get_client
    from prefect.client.schemas.filters import ArtifactFilter, ArtifactFilterFlowRunId, FlowFilter, FlowFilterName

    with get_client(sync_client=True) as client:
        runs = client.read_flow_runs(flow_filter=FlowFilter(name=FlowFilterName(any_=["knoxel-sweep"])), limit=200)
        mine = sorted((r for r in runs if r.parameters.get("data_dir") == str(sweeps.data.resolve())),
                      key=lambda r: r.start_time)
        assert [r.state.type.value for r in mine] == ["COMPLETED", "FAILED"], [(r.name, r.state) for r in mine]
        assert mine[1].parameters["min_pass"] == 1.0
        arts = client.read_artifacts(artifact_filter=ArtifactFilter(flow_run_id=ArtifactFilterFlowRunId(
            any_=[mine[1].id])))
    by_key = {a.key: a for a in arts if a.key}
    md, table = by_key["sweep-hist-summary"], by_key["sweep-hist-runs"]
    assert md.type == "markdown" and table.type == "table"
    assert "1/4 (25 %) runs passed" in md.data and "BELOW --min-pass 1" in md.data
    assert "| place | place | 0 | 2 | 0 % |" in md.data and "stopped passing: experiment1, place" in md.data
    rows = json.loads(table.data) if isinstance(table.data, str) else table.data
    verdicts = {(r["scenario"], r["seed"]): (r["verdict"], r["stage"]) for r in rows}
    assert verdicts == {("experiment1", 1): ("ERROR", "plan"), ("experiment1", 2): ("PASS", ""),
                        ("place", 1): ("FAIL", "concepts"), ("place", 2): ("FAIL", "concepts")}


def test_a_failed_sweep_sends_the_notification_of_the_documented_automation(sweeps):
    import time

    assert sweeps.automation.returncode == 0, sweeps.automation.stdout + sweeps.automation.stderr
    deadline = time.time() + 90
    while not sweeps.hook.received and time.time() < deadline:
        time.sleep(1)
    assert len(sweeps.hook.received) == 1, sweeps.hook.received  # the failed sweep only, not the passing one
    note = json.loads(sweeps.hook.received[0])
    assert note["subject"].startswith("knoxel sweep failed: ")
    assert "below --min-pass 1" in note["body"] and str(sweeps.data.resolve()) in note["body"], note


def _expected(tables):
    """The numbers, computed here with pandas from the stored tables."""
    (_, t1), (_, t2) = tables
    per = lambda t, key: {k: (int(g.passed.sum()), len(g)) for k, g in t.groupby(key)}  # noqa: E731
    passing = lambda t: {k for k, g in t.groupby("scenario") if g.passed.all()}  # noqa: E731
    return {
        "scenarios": per(t2, "scenario"), "families": per(t2, "family"), "seeds": per(t2, "seed"),
        "history": [round(t.passed.mean(), 4) for t in (t1, t2)],
        "stopped": sorted(passing(t1) - passing(t2)), "started": sorted(passing(t2) - passing(t1)),
        "runs_stopped": sorted((r.scenario, r.seed) for r in t1.merge(t2, on=["scenario", "seed"]).itertuples()
                               if r.passed_x and not r.passed_y),
    }


def test_show_sweep_json_gives_the_numbers(sweeps):
    r = knoxel_cli("show", "sweep", "--data", sweeps.data, "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    want = _expected(sweeps.tables())
    assert {s["scenario"]: (s["passed"], s["runs"]) for s in got["scenarios"]} == want["scenarios"]
    assert {s["family"]: (s["passed"], s["runs"]) for s in got["families"]} == want["families"]
    assert {s["seed"]: (s["passed"], s["runs"]) for s in got["seeds"]} == want["seeds"]
    assert [p["pass_rate"] for p in got["history"]] == want["history"]
    assert [p["version"] for p in got["history"]] == [v for v, _ in sweeps.tables()]
    assert sorted(got["changes"]["scenarios_stopped_passing"]) == want["stopped"] == ["experiment1", "place"]
    assert sorted(got["changes"]["scenarios_started_passing"]) == want["started"] == []
    assert sorted((x["scenario"], x["seed"]) for x in got["changes"]["runs_stopped_passing"]) == want["runs_stopped"]
    stages = {(f["scenario"], f["seed"]): f["stage"] for f in got["failed"]}
    assert stages == {("experiment1", 1): "plan", ("place", 1): "concepts", ("place", 2): "concepts"}
    assert got["min_pass"] == 1.0 and got["meets_min_pass"] is False
    assert {"simulate", "plan", "execute"} <= set(got["stage_seconds"])
    # the table form says the same in words
    t = knoxel_cli("show", "sweep", "--data", sweeps.data)
    assert t.returncode == 0 and "place: 0/2 passed" in t.stdout and "stopped passing: experiment1, place" in t.stdout


@pytest.fixture(scope="module")
def report(sweeps) -> Path:
    r = knoxel_cli("report", "--data", sweeps.data, "--no-movies", timeout=900)
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    assert "Warning" not in r.stderr, r.stderr  # matplotlib's date axis warned of one sweep's zero span
    path = Path(r.stdout.strip().splitlines()[-1])
    assert path == (sweeps.data / "report.html").resolve() and path.is_file()
    return path


def test_the_sweep_report_shows_rates_failures_trend_and_links(report, sweeps):
    html = report.read_text(encoding="utf-8")
    assert "http" not in html.lower() and "<script" not in html.lower()
    for text in ("Pass rate per scenario", "Pass rate per family", "Pass rate per seed", "Trend across sweeps",
                 "Failed runs", "Time per stage", "1/2 (50 %)", "0/2 (0 %)", "1/4 (25 %) runs passed",
                 "below --min-pass 1", "stopped passing: experiment1, place"):
        assert text in html, text
    # each failed run with the stage it failed in and why
    t2 = sweeps.tables()[-1][1].set_index(["scenario", "seed"])
    reason = t2.loc[("experiment1", 1), "error"].split(": ", 1)[1]
    assert "<code>plan</code>" in html and reason in html_module.unescape(html)  # escaped as the page's templates do
    assert "<code>concepts</code>" in html and "do not match the expected ones" in html
    # two trend plots (per scenario, per family), real PNGs
    pngs = [base64.b64decode(re.sub(r"\s+", "", b)) for b in re.findall(r"data:image/png;base64,([A-Za-z0-9+/=\s]+)", html)]
    assert len(pngs) == 2
    for png in pngs:
        with Image.open(io.BytesIO(png)) as im:
            assert im.format == "PNG" and im.size[0] > 400
    # a link to each run's own report, written alongside
    hrefs = re.findall(r'href="([^"]+)"', html)
    want = {f"{s}/seed-{n}/report.html" for s in ("experiment1", "place") for n in (1, 2)}
    assert want <= set(hrefs), hrefs
    for h in want:
        page = (report.parent / h).read_text(encoding="utf-8")
        assert "knoxel run:" in page
    assert "stage plan" in (report.parent / "experiment1/seed-1/report.html").read_text() or \
        "Failed" in (report.parent / "experiment1/seed-1/report.html").read_text()


def test_headless_chromium_renders_the_sweep_report(report, tmp_path):
    if not CHROMIUM.is_file():
        pytest.skip("/usr/bin/chromium is not installed (apt-get install -y chromium)")
    shot = tmp_path / "sweep.png"
    r = subprocess.run([str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                        "--no-first-run", "--disable-background-networking", "--disable-component-update",
                        "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}",
                        "--window-size=1200,1800", report.as_uri()], capture_output=True, text=True, timeout=180)
    assert shot.is_file(), r.stderr[-2000:]
    with Image.open(shot) as im:
        assert im.size == (1200, 1800)
        colours = im.convert("RGB").getcolors(maxcolors=1 << 24)
    assert len(colours) > 200, f"only {len(colours)} colours: a blank page?"
    assert max(n for n, _ in colours) < 0.9 * 1200 * 1800, "one colour fills the page"
