"""Run reports: Prefect artifacts of a real run, the HTML report, its GIFs, and how it renders.

One real `knoxel run scenarios/experiment1.yaml` feeds every test here: the session's run of
it (``scenario_runs``, shared with tests/e2e, so these tests are in its xdist group).
"""

from __future__ import annotations

import base64
import io
import json
import re
import shutil
import subprocess
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest
from PIL import Image

from knoxel.store import Store
from tests.support import SCENARIOS, knoxel_cli

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("run-experiment1")]

CHROMIUM = Path("/usr/bin/chromium")
DATA_URI = re.compile(r"data:(image/(?:png|gif));base64,([A-Za-z0-9+/=\s]+)")


@pytest.fixture(scope="module")
def run_dir(scenario_runs) -> Path:
    data, r = scenario_runs["experiment1"]
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    return data


@pytest.fixture(scope="module")
def report_file(run_dir) -> Path:
    r = knoxel_cli("report", "--data", run_dir)
    assert r.returncode == 0, r.stderr + r.stdout[-2000:]
    path = Path(r.stdout.strip().splitlines()[-1])
    assert path == (run_dir / "report.html").resolve() and path.is_file(), r.stdout
    return path


@pytest.fixture(scope="module")
def embedded(report_file) -> list[tuple[str, bytes]]:
    html = report_file.read_text(encoding="utf-8")
    return [(mime, base64.b64decode(re.sub(r"\s+", "", b64))) for mime, b64 in DATA_URI.findall(html)]


def _flow_run_id(client, data: Path):
    from prefect.client.schemas.filters import FlowFilter, FlowFilterName

    runs = client.read_flow_runs(flow_filter=FlowFilter(name=FlowFilterName(any_=["knoxel-run"])), limit=200)
    mine = [fr for fr in runs if str((fr.parameters.get("spec") or {}).get("data_dir")) == str(data)]
    assert mine, f"no knoxel-run flow run for data dir {data} on the server"
    return mine[0].id


def test_the_run_publishes_summary_concepts_and_links_as_prefect_artifacts(run_dir, prefect_server):
    from prefect.client.orchestration import get_client
    from prefect.client.schemas.filters import ArtifactFilter, ArtifactFilterFlowRunId

    with get_client(sync_client=True) as client:
        fr = _flow_run_id(client, run_dir)
        arts = client.read_artifacts(artifact_filter=ArtifactFilter(flow_run_id=ArtifactFilterFlowRunId(any_=[fr])))
    by_type: dict[str, list] = {}
    for a in arts:  # (Prefect's own result records have no type and no key)
        if a.type in ("markdown", "table", "link"):
            by_type.setdefault(a.type, []).append(a)
    assert by_type, ("the knoxel-run flow run has no markdown/table/link artifacts: flows/run.py must call "
                     "flows.publish.publish_run(trace) after its stages")
    for a in (a for group in by_type.values() for a in group):
        assert a.key and re.fullmatch(r"[a-z0-9-]+", a.key), a.key

    store = Store(run_dir)
    concepts = store.load(store.current("concepts"))
    goals = store.load(store.current("goals"))

    (summary,) = [a for a in by_type.get("markdown", []) if a.key == "experiment1-summary"]
    for words in concepts["words"]:
        assert words in summary.data
    for goal in goals["goal_pddl"]:
        assert goal in summary.data
    assert "F3" in summary.data and "## Plan" in summary.data and "goal satisfied" in summary.data
    plan = store.load(store.current("plan"))
    assert f"{len(plan)}. `" in summary.data  # the plan, one numbered line per step

    (table,) = [a for a in by_type.get("table", []) if a.key == "experiment1-concepts-table"]
    rows = json.loads(table.data) if isinstance(table.data, str) else table.data
    assert sorted(r["words"] for r in rows) == sorted(concepts["words"])
    assert {"relation", "source", "target", "formula"} <= set(rows[0])

    # the files: one markdown table, a row per Parquet or PNG file: | artifact | [version](file://...) | ... |
    (files,) = [a for a in by_type.get("markdown", []) if a.key == "experiment1-files"]
    links = {m.group(1): m.group(2) for m in re.finditer(r"^\| (\w+) \| \[[^\]]*\]\(([^)]+)\) \|", files.data, re.M)}
    for name in ("concepts", "frames", "plan", "speed_plot", "concept_plot", "scene_before", "scene_after"):
        assert name in links, sorted(links)
        url = urlparse(links[name])
        assert url.scheme == "file"
        assert Path(unquote(url.path)) == store.file(store.current(name))


def test_an_artifact_the_api_refuses_is_a_warning_not_a_failure(run_dir, prefect_server, monkeypatch):
    import logging

    import httpx
    import prefect.artifacts

    from knoxel.flows.publish import _Publisher, publish_run
    from knoxel.tasks import RunSpec

    # the server really refusing: a key breaking Prefect's rule
    pub = _Publisher()
    pub("Not A Valid_Key", prefect.artifacts.create_markdown_artifact, markdown="x")
    assert "Not A Valid_Key" in pub.failed and not pub.created

    def refuse(*args, **kwargs):
        request = httpx.Request("POST", "http://127.0.0.1/api/artifacts/")
        raise httpx.HTTPStatusError("422 Unprocessable Entity", request=request,
                                    response=httpx.Response(422, request=request))

    for name in ("create_markdown_artifact", "create_table_artifact"):
        monkeypatch.setattr(prefect.artifacts, name, refuse)
    store = Store(run_dir)
    run = store.runs()[-1]

    class FakeTrace:
        spec = RunSpec(scenario_path=str(SCENARIOS / "experiment1.yaml"), data_dir=str(run_dir))
        refs = {n: store.current(n) for n in run["artifacts"]}
        results = run["stages"]

    class Keep(logging.Handler):
        records: list = []

        def emit(self, record):
            self.records.append(record)

    keep = Keep(logging.WARNING)
    logging.getLogger("knoxel.publish").addHandler(keep)
    try:
        result = publish_run(FakeTrace())
    finally:
        logging.getLogger("knoxel.publish").removeHandler(keep)
    assert not result["created"] and "experiment1-summary" in result["failed"]
    # every artifact was tried
    assert set(result["failed"]) == {"experiment1-summary", "experiment1-concepts-table", "experiment1-files"}
    assert any("refused" in r.getMessage() and r.levelno == logging.WARNING for r in keep.records)

    calls = []

    def unreachable(*args, **kwargs):
        calls.append(1)
        raise httpx.ConnectError("connection refused")

    monkeypatch.setattr(prefect.artifacts, "create_markdown_artifact", unreachable)
    result = publish_run(FakeTrace())
    assert len(calls) == 1 and not result["created"]  # gave up after the first: no retry storm


def test_the_report_is_one_self_contained_page(report_file, run_dir):
    html = report_file.read_text(encoding="utf-8")
    assert "http" not in html.lower()  # no external URL of any kind, not even inside base64 by chance
    for attr in re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)""", html):
        assert attr.startswith(("data:", "#")), attr[:80]
    assert "<script" not in html.lower() and "<link" not in html.lower() and "url(" not in html.lower()
    store = Store(run_dir)
    for words in store.load(store.current("concepts"))["words"]:
        assert words in html
    assert "data:image/png" in html and "data:image/gif" in html
    for text in ("experiment1", "Stages", "Learned concepts", "forall", "Plan", "Outcome", "place-on"):
        assert text in html


def test_the_embedded_pictures_are_the_figures_and_moving_gifs(embedded):
    pngs = [d for m, d in embedded if m == "image/png"]
    gifs = [d for m, d in embedded if m == "image/gif"]
    assert len(pngs) == 4  # speed plot, concept plot, scene before, scene after
    assert len(gifs) == 3  # two demonstrations, the reproduction
    for data in pngs:
        Image.open(io.BytesIO(data)).verify()
    for data in gifs:
        with Image.open(io.BytesIO(data)) as im:
            assert im.format == "GIF" and im.n_frames > 1
            assert im.n_frames <= 60
            assert im.width >= 480  # per desk camera: large enough to see the robot's links


def test_the_animations_show_the_robot(embedded):
    # experiment 1 has no white object, and the floor, desks and objects are not white: white
    # pixels are the Panda's links, replayed from the recorded body states
    for data in [d for m, d in embedded if m == "image/gif"]:
        with Image.open(io.BytesIO(data)) as im:
            white = 0
            for k in range(0, im.n_frames, max(1, im.n_frames // 6)):
                im.seek(k)
                rgb = np.asarray(im.convert("RGB"))
                white = max(white, int((rgb.min(axis=2) > 215).sum()))
            assert white > 500, white


def test_headless_chromium_renders_the_report(report_file, tmp_path):
    if not CHROMIUM.is_file():
        pytest.skip("/usr/bin/chromium is not installed (apt-get install -y chromium)")
    shot = tmp_path / "report.png"
    r = subprocess.run([str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                        "--no-first-run", "--disable-background-networking", "--disable-component-update",
                        "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}",
                        "--window-size=1200,2000", report_file.as_uri()],
                       capture_output=True, text=True, timeout=180)
    assert shot.is_file(), r.stderr[-2000:]
    with Image.open(shot) as im:
        assert im.size == (1200, 2000)
        rgb = im.convert("RGB")
        colours = rgb.getcolors(maxcolors=1 << 24)
    assert len(colours) > 200, f"only {len(colours)} colours: a blank page?"
    assert max(n for n, _ in colours) < 0.9 * 1200 * 2000, "one colour fills the page"


def test_a_run_that_stopped_early_is_reported_with_its_missing_stages(run_dir, tmp_path):
    data = tmp_path / "early"
    shutil.copytree(run_dir, data, ignore=shutil.ignore_patterns("report.html"))
    store = Store(data)
    full = store.runs()[-1]
    upto = ["simulate", "camera", "keyframes", "knoxels"]
    kept = {s["stage"] for s in full["stages"] if s["stage"] in upto}
    arts = {n: v for n, v in full["artifacts"].items() if store.catalog[n].stage in kept}
    stages = [s for s in full["stages"] if s["stage"] in upto]
    stages += [{"stage": "projections", "state": "Skipped", "message": "after --until knoxels", "seconds": 0.0}]
    store.record_run({"scenario": full["scenario"], "overrides": {}, "artifacts": arts, "stages": stages})

    out = tmp_path / "early.html"
    r = knoxel_cli("report", "--data", data, "--out", out)
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip().splitlines()[-1]) == out.resolve()
    html = out.read_text(encoding="utf-8")
    assert "concepts: missing (stage concepts did not run)" in html
    assert "plan: missing" in html and "outcome: missing" in html and "scene_before: missing" in html
    assert "Skipped" in html and "after --until knoxels" in html
    assert html.count("data:image/gif") == 2  # the demonstrations still move; the reproduction is missing
    assert html.count("data:image/png") == 1  # the speed plot
    assert "http" not in html.lower()


def test_report_without_a_run_is_one_line_and_exit_2(tmp_path):
    r = knoxel_cli("report", "--data", tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("knoxel: no run recorded") and len(r.stderr.strip().splitlines()) == 1


def test_frames_are_thinned_to_at_most_sixty_keeping_the_last():
    from knoxel.figures.animation import frame_numbers

    assert frame_numbers(range(10)) == list(range(10))
    picked = frame_numbers(range(701))
    assert len(picked) <= 60 and picked[0] == 0 and picked[-1] == 700
    assert picked == sorted(set(picked))
    assert frame_numbers([]) == []
