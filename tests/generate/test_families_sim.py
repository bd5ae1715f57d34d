"""Every concept family end to end (issue 12, point 4): one small generated scenario each
(one desk, two demonstrations, few objects), run as one suite by the real ``knoxel sweep``
(simulator, planners, the learning robot, Prefect) and judged by the rule of docs/scenarios.md."""

from __future__ import annotations

import json

import pytest

from knoxel.evaluation.generate import FAMILIES, draw_scenario, write_suite
from knoxel.store import Store
from tests.support import knoxel_cli

pytestmark = pytest.mark.slow
SEED = 1
LIMIT = {"tower": 3, "three_concepts": 6}  # objects in the new scene (two pallets and their sources, a stack)


def small(family: str) -> dict:
    """The first draw of the family with one desk and at most five objects in the new scene
    (a tower: three levels), so that the whole set stays within a few minutes."""
    for i in range(400):
        doc = draw_scenario(family, SEED, i)
        rep = doc["reproduction"]["objects"]
        if len(doc["desks"]) == 1 and len(rep) <= LIMIT.get(family, 5):
            return doc
    raise AssertionError(f"no small draw of {family}")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory, prefect_server):
    root = tmp_path_factory.mktemp("families")
    docs = [small(f) for f in FAMILIES]
    write_suite(docs, root / "suite")
    # --min-pass 0: the sweep runs every family and each test below judges its own row
    r = knoxel_cli("sweep", root / "suite", "--seeds", "1", "--data", root / "runs", "--min-pass", "0", timeout=3000)
    assert r.returncode == 0, r.stderr + r.stdout[-3000:]
    store = Store(root / "runs")
    df = store.load(store.current("sweep"))
    return {d["family"]: row for d in docs for row in df.to_dict("records") if row["scenario"] == d["name"]}


# sort_shape's small scene has a cylinder 3.7 cm from a pallet as tall as itself: a finger landed on the
# wall until the grasp kept the fingers, not only the hand, clear of such neighbours (knoxel.sim.grasp).
@pytest.mark.parametrize("family", FAMILIES)
def test_family_passes_end_to_end(sweep, family):
    row = sweep[family]
    assert row["passed"], {k: row[k] for k in ("error", "concepts_match", "goal_satisfied", "goal_satisfied_truth",
                                               "concepts", "data_dir")}
    assert json.loads(row["concepts"])  # something was learned, judged one to one above
