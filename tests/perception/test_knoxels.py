"""Knoxels from key frames (knoxel.perception.knoxels), and the speed figure (knoxel.figures.speeds)."""

import io

import numpy as np
import pandas as pd
import pytest

import knoxel.perception.knoxels as knoxels_module
from knoxel.figures.speeds import speed_figure
from knoxel.perception.keyframes import extract_keyframes, object_speeds
from knoxel.perception.knoxels import build_knoxels, desk_origins, ground_objects
from knoxel.scenario import Desk
from knoxel.space import Context, Domain, discrete_mismatch, distance
from tests.perception.perception_synth import CUBE, DESK_TOP, Z1, add_noise, traffic_light_demo
from knoxel.schemas import Knoxels, Objects, Scene
from knoxel.schemas.knoxels import ORIGIN, PROPERTIES

ORIGINS = {"desk1": (0.0, 0.0, DESK_TOP), "desk2": (2.5, 0.0, DESK_TOP)}

# id, desk, shape, class, rgb
OBJS = [
    ("green", "desk1", "cube", "green_cube", (0.10, 0.70, 0.20)),
    ("yellow", "desk1", "prism", "yellow_prism", (0.90, 0.80, 0.20)),
    ("red", "desk1", "cylinder", "orange_cylinder", (0.95, 0.45, 0.10)),  # rather orange
    ("blue", "desk1", "cube", "blue_cube", (0.10, 0.20, 0.85)),
    ("far", "desk2", "cube", "far_cube", (0.10, 0.70, 0.20)),
]


def _objects(demo=0):
    return Objects.validate(pd.DataFrame([
        dict(demo=demo, object_id=i, desk=d, shape=s, instance_of=c, size_x=CUBE, size_y=CUBE, size_z=CUBE,
             capacity=pd.NA, r=rgb[0], g=rgb[1], b=rgb[2]) for i, d, s, c, rgb in OBJS]))


def _stacked_keyframes(demo=0, err=0.0):
    """Key frame 0: yellow set on green; key frame 1: red set on yellow (a traffic light)."""
    g = (-0.2, 0.1)
    pos0 = {"green": (*g, Z1), "yellow": (g[0] + err, g[1], Z1 + CUBE), "red": (0.2, 0.1, Z1),
            "blue": (0.25, -0.2, Z1), "far": (2.6, 0.0, Z1)}
    pos1 = dict(pos0, red=(g[0] - err, g[1] + err, Z1 + 2 * CUBE + err / 2))
    rows = []
    for kf, (pos, src) in enumerate([(pos0, "yellow"), (pos1, "red")]):
        for o, (x, y, z) in pos.items():
            rows.append(dict(demo=demo, keyframe=kf, frame=100 * (kf + 1), time=3.0 * (kf + 1), object_id=o,
                             x=x, y=y, z=z, is_source=o == src))
    return pd.DataFrame(rows)


def test_stacked_scene_knoxels():
    kn = build_knoxels(_stacked_keyframes(err=0.002), _objects(), ORIGINS)
    Knoxels.validate(kn)
    # 4 objects at desk1: 3 object knoxels + 1 origin knoxel per key frame; desk2's object is not a target
    assert kn.groupby("keyframe").size().tolist() == [4, 4]
    assert (kn.groupby("keyframe")["target_kind"].apply(lambda s: (s == ORIGIN).sum()) == 1).all()
    assert "far" not in set(kn["target_id"])
    assert kn["knoxel_id"].tolist() == list(range(len(kn)))
    ry = kn[(kn.source_id == "red") & (kn.target_id == "yellow")].iloc[0]
    assert abs(ry.dx) < 0.005 and abs(ry.dy) < 0.005 and abs(ry.gap_z) < 0.005
    assert ry.dz == pytest.approx(CUBE, abs=0.005)
    assert (ry.src_color, ry.tgt_color) == ("red", "yellow")  # the orange one is red
    assert (ry.src_shape, ry.tgt_shape, ry.src_instance_of) == ("cylinder", "prism", "orange_cylinder")
    assert ry.ix > 0.9 and ry.iy > 0.9 and ry.iz < 0.2
    # red on green (two layers down) is not resting on it
    rg = kn[(kn.source_id == "red") & (kn.target_id == "green")].iloc[0]
    assert rg.gap_z == pytest.approx(CUBE, abs=0.005)
    yg = kn[(kn.keyframe == 0) & (kn.target_id == "green")].iloc[0]
    assert (yg.source_id, abs(yg.gap_z) < 1e-9) == ("yellow", True)


def test_origin_is_a_virtual_point_target():
    kn = build_knoxels(_stacked_keyframes(), _objects(), ORIGINS)
    o = kn[kn.target_kind == ORIGIN]
    assert o["target_id"].unique().tolist() == ["origin:desk1"]
    assert (o[["tgt_color", "tgt_shape", "tgt_instance_of"]] == ORIGIN).all().all()
    red = o[o.source_id == "red"].iloc[0]
    assert (red.dx, red.dy, red.dz) == pytest.approx((-0.2, 0.1, Z1 + 2 * CUBE - DESK_TOP))
    assert red.gap_z == pytest.approx(2 * CUBE)  # bottom of the red one over the desk top
    assert (red.ix, red.iy, red.iz) == (0.0, 0.0, 0.0)  # a point has no extent


def test_n_objects_give_n_minus_1_plus_origin_per_key_frame_over_demos():
    kfs = pd.concat([_stacked_keyframes(0), _stacked_keyframes(1)], ignore_index=True)
    objs = pd.concat([_objects(0), _objects(1)], ignore_index=True)
    kn = build_knoxels(kfs, objs, ORIGINS)
    assert kn.groupby(["demo", "keyframe"]).size().tolist() == [4, 4, 4, 4]
    assert kn["knoxel_id"].is_unique


def test_missing_desk_origin_is_an_error():
    with pytest.raises(ValueError, match="desk1"):
        build_knoxels(_stacked_keyframes(), _objects(), {"desk2": (2.5, 0, DESK_TOP)})


def test_desk_origins_from_scenario_desks():
    desks = [Desk(id="desk1", xy=[0.0, 0.0]), Desk(id="desk2", xy=[2.5, -1.0])]
    assert desk_origins(desks) == {"desk1": (0.0, 0.0, 0.75), "desk2": (2.5, -1.0, 0.75)}
    assert desk_origins(desks, desk_top_z=0.8)["desk2"] == (2.5, -1.0, 0.8)


def test_ground_objects_on_objects_and_scene():
    g = ground_objects(_objects())
    assert g["color"].tolist() == ["green", "yellow", "red", "blue", "green"]
    assert g.loc[g.object_id == "red", "hue"].iloc[0] == pytest.approx(0.0686, abs=1e-3)
    assert {"hue", "saturation", "value"} <= set(g.columns)
    scene = _objects().drop(columns=["demo"]).assign(x=0.0, y=0.0, z=Z1)
    scene = Scene.validate(scene)
    gs = ground_objects(scene)
    assert gs["color"].tolist() == g["color"].tolist()
    assert list(gs.columns[: len(scene.columns)]) == list(scene.columns)
    with pytest.raises(ValueError, match="r, g, b"):
        ground_objects(scene.drop(columns=["g"]))


def test_discrete_properties_in_distances_as_documented():
    doc = knoxels_module.__doc__
    assert "0 when the two" in doc and "discrete_mismatch" in doc
    kn = build_knoxels(_stacked_keyframes(), _objects(), ORIGINS)
    cols = [f"src_{p}" for p in PROPERTIES] + [f"tgt_{p}" for p in PROPERTIES]
    a = kn[(kn.source_id == "red") & (kn.target_id == "yellow")][cols].to_numpy()[0]
    b = kn[(kn.source_id == "red") & (kn.target_id == "green")][cols].to_numpy()[0]
    mism = discrete_mismatch(a, b)
    # red-on-yellow vs red-over-green: same source constants, every target constant differs
    assert mism.tolist() == [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    assert discrete_mismatch(a, a).tolist() == [0.0] * 6
    # in eq. (1) a mismatch counts 1 x its weight
    w = np.array([2.0, 0.5, 0.25, 1.0, 1.0, 1.0])
    dom = Domain("props", tuple(cols))
    d = distance(mism, np.zeros(6), Context(dom, tuple(w)))
    assert d == pytest.approx(np.sqrt(w[3:].sum()))
    only_shape = np.array([0, 1, 0, 0, 0, 0.0])
    assert distance(only_shape, np.zeros(6), Context(dom, tuple(w))) == pytest.approx(np.sqrt(0.5))


def test_pipeline_from_frames_to_knoxels():
    true, steps = traffic_light_demo(fps=30)
    omus, kfs = extract_keyframes(add_noise(true, 0.0033, 4))
    objs = _objects()
    objs = objs[objs.object_id != "far"]
    kn = build_knoxels(kfs, objs, ORIGINS)
    assert len(kn) == len(steps) * 4
    ry = kn[(kn.keyframe == 1) & (kn.source_id == "red") & (kn.target_id == "yellow")].iloc[0]
    assert abs(ry.dx) < 0.004 and abs(ry.dy) < 0.004 and abs(ry.gap_z) < 0.004


def test_speed_figure_is_a_png_with_one_panel_per_demo():
    import matplotlib.image as mpimg

    a, _ = traffic_light_demo(fps=30, demo=0)
    b, _ = traffic_light_demo(fps=30, demo=1)
    frames = add_noise(pd.concat([a, b], ignore_index=True), 0.0033, 0)
    sp = object_speeds(frames)
    omus, _ = extract_keyframes(frames)
    png = speed_figure(sp, omus)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    img2 = mpimg.imread(io.BytesIO(png))
    png1 = speed_figure(sp[sp.demo == 0], omus[omus.demo == 0])
    img1 = mpimg.imread(io.BytesIO(png1))
    assert img2.shape[0] == pytest.approx(2 * img1.shape[0], rel=0.02)
