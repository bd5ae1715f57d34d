"""Key frames on the real simulator: both paper scenarios, OMUs against the recorded demo steps.

Each scenario is simulated once per camera setting (module-scoped); noise realisations are
cheap and several are checked.
"""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pybullet")

from knoxel.perception.keyframes import extract_keyframes  # noqa: E402
from knoxel.perception.knoxels import build_knoxels, desk_origins  # noqa: E402
from knoxel.scenario import load_scenario  # noqa: E402
from knoxel.sim.camera import observe  # noqa: E402
from knoxel.sim.demonstrate import simulate_demonstrations  # noqa: E402
from knoxel.sim.params import SimParams  # noqa: E402
from knoxel.schemas import DemoSteps, Keyframes, Knoxels, Objects, Omus  # noqa: E402

pytestmark = pytest.mark.slow  # runs the pybullet simulator (~1 min on 2 busy cores)

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
# (label, fps, sigma): the paper's camera (as in the scenario files) and a noisier, slower one
CAMERAS = [("paper", None, None), ("noisy15", 15.0, 0.006)]
SEEDS = [0, 1]


def _scenario(name, fps, sigma):
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    if fps is not None:
        sc = sc.model_copy(update={"vision": sc.vision.model_copy(update={"fps": fps, "sigma": sigma})})
    return sc


_CACHE: dict = {}


def _simulated(name, fps, sigma):
    key = (name, fps, sigma)
    if key not in _CACHE:
        sc = _scenario(name, fps, sigma)
        _CACHE[key] = (sc, simulate_demonstrations(sc, SimParams()))
    return _CACHE[key]


@pytest.fixture(scope="module", autouse=True)
def _release_cache():
    yield
    _CACHE.clear()


def _perceive(sc, rec, seed):
    frames = observe(rec.true_poses, sc.vision.sigma, seed)
    return extract_keyframes(frames)


@pytest.mark.parametrize("label, fps, sigma", CAMERAS, ids=[c[0] for c in CAMERAS])
@pytest.mark.parametrize("name", ["experiment1", "experiment2"])
def test_omus_equal_demo_steps(name, label, fps, sigma):
    sc, rec = _simulated(name, fps, sigma)
    steps = DemoSteps.validate(rec.demo_steps)
    assert steps["succeeded"].all()
    if fps is not None:
        assert sc.vision.fps == 15.0 and sc.vision.sigma == 0.006
    for seed in SEEDS:
        omus, kfs = _perceive(sc, rec, seed)
        Omus.validate(omus)
        Keyframes.validate(kfs)
        for demo, st in steps.groupby("demo"):
            om = omus[omus.demo == demo].sort_values("omu")
            assert om["source_id"].tolist() == st.sort_values("step")["source_id"].tolist(), (label, seed, demo)
            # each key frame lies between the step's grasp and the next step's grasp, near the release
            nxt = list(st["t_grasp"].iloc[1:]) + [np.inf]
            for k, s, t_next in zip(om.itertuples(), st.itertuples(), nxt):
                assert s.t_grasp < k.key_time < t_next
                assert abs(k.key_time - s.t_release) < 0.6, (label, seed, demo, k.omu)


@pytest.mark.parametrize("label, fps, sigma", CAMERAS, ids=[c[0] for c in CAMERAS])
def test_experiment1_second_key_frame_red_on_yellow(label, fps, sigma):
    sc, rec = _simulated("experiment1", fps, sigma)
    omus, kfs = _perceive(sc, rec, SEEDS[0])
    kn = Knoxels.validate(build_knoxels(kfs, Objects.validate(rec.objects), desk_origins(sc.desks, SimParams().desk_height)))
    for demo in range(len(sc.demonstrations)):
        k2 = kn[(kn.demo == demo) & (kn.keyframe == 1)]
        n_objects = len(sc.demonstrations[demo].objects)
        assert len(k2) == n_objects  # n - 1 objects + the origin
        ry = k2[(k2.src_color == "red") & (k2.tgt_color == "yellow")]
        assert len(ry) == 1, (label, demo)
        ry = ry.iloc[0]
        # the demonstrator aligns face centroids: a prism's lies size_y / 6 off its bbox centre,
        # so the bbox centres (the camera's) of a prism on a prism may differ by up to size_y / 3
        objs = rec.objects[rec.objects.demo == demo].set_index("object_id")
        off = sum(objs.loc[o, "size_y"] / 6 for o in (ry.source_id, ry.target_id) if objs.loc[o, "shape"] == "prism")
        tol = 0.01 + off
        assert abs(ry.dx) < tol and abs(ry.dy) < tol and abs(ry.gap_z) < 0.008, (label, demo, ry.dx, ry.dy, ry.gap_z)
