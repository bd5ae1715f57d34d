"""The measured camera (issue 19 point 2), in the real simulator and its real renderer.

Truths here are taken straight from pybullet (a body's centre of mass is its bbox centre for
cubes and cylinders and its triangle's centroid for a prism) or from where the test put the
object, never from the camera's own helpers.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from knoxel.scenario import Desk, SceneObject, load_scenario
from knoxel.sim import Body, build_reproduction
from knoxel.sim._quiet import pybullet as p
from knoxel.sim.desk_cameras import DeskCameras, known_table
from knoxel.sim.vision import measure
from knoxel.sim.vision_params import VisionParams
from knoxel.sim.world import World

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

OBJECTS = [
    SceneObject(id="c", shape="cube", size=0.05, rgb=[0.9, 0.1, 0.1], xy=[-0.15, 0.05], yaw=0.3),
    SceneObject(id="y", shape="cylinder", size=0.05, rgb=[0.1, 0.8, 0.1], xy=[0.0, 0.12]),
    SceneObject(id="t", shape="prism", size=0.06, rgb=[0.1, 0.2, 0.9], xy=[0.15, 0.0], yaw=1.0),
    SceneObject(id="k", shape="pallet", size=[0.16, 0.12, 0.04], capacity=2, rgb=[0.8, 0.8, 0.2], xy=[0.0, -0.12]),
]


def _world(objects=OBJECTS) -> World:
    world = World([Desk(id="d", xy=[0.0, 0.0])])
    for o in objects:
        world.add_object(o, "d")
    world.settle(max_time=2.0)
    return world


@pytest.fixture(scope="module")
def simple():
    with _world() as w:
        yield w


def test_measured_positions_are_within_a_few_mm_of_the_truth(simple):
    frame = DeskCameras(simple, VisionParams()).frame(np.random.default_rng(1)).set_index("object_id")
    assert set(frame.index) == {o.id for o in OBJECTS}
    for o in OBJECTS:
        com, _ = p.getBasePositionAndOrientation(simple.objects[o.id].body, physicsClientId=simple.client)
        # the top face's centre: the centre of mass in xy (a prism's triangle centroid), the desk plus half the height in z
        truth = np.array([com[0], com[1], simple.params.desk_height + o.extent[2] / 2])
        err = frame.loc[o.id, ["x", "y", "z"]].to_numpy(float) - truth
        assert np.hypot(err[0], err[1]) < 0.004 and abs(err[2]) < 0.004, (o.id, err)
        assert frame.loc[o.id, "visible"] > 0.8


def test_a_prism_is_reported_at_its_triangle_not_its_bounding_box(simple):
    frame = DeskCameras(simple, VisionParams()).frame(np.random.default_rng(2)).set_index("object_id")
    pos, orn = p.getBasePositionAndOrientation(simple.objects["t"].body, physicsClientId=simple.client)
    s = 0.06
    # the bbox centre lies h/6 from the centroid along the body's +y (the prism's apex)
    yaw = p.getEulerFromQuaternion(orn)[2]
    bbox = np.array(pos[:2]) + s * math.sqrt(3) / 12 * np.array([-math.sin(yaw), math.cos(yaw)])
    measured = frame.loc["t", ["x", "y"]].to_numpy(float)
    assert np.linalg.norm(measured - np.array(pos[:2])) < 0.004 < np.linalg.norm(measured - bbox)


def test_the_frame_is_a_function_of_images_masks_and_the_known_table():
    """The same images measured with a world whose declared colours and places differ give the
    same frame and the same colours: nothing declared enters the measurement."""
    params = VisionParams()
    with _world() as a:
        cams = DeskCameras(a, params)
        shots = cams.shots()
        frame_a = measure(shots, cams.known, params, np.random.default_rng(5))
        colours_a = cams.colours()
    other = [o.model_copy(update={"rgb": [0.5, 0.5, 0.5], "xy": [o.xy[0] + 0.05, o.xy[1] - 0.03]}) for o in OBJECTS]
    with _world(other) as b:
        known_b = known_table(b)
        frame_b = measure(shots, known_b, params, np.random.default_rng(5))
        from knoxel.sim.vision import colours
        colours_b = colours(shots, known_b, params.min_colour_pixels)
        moved = DeskCameras(b, params).frame(np.random.default_rng(5))
    assert frame_a.equals(frame_b)
    assert colours_a == colours_b
    assert colours_a["c"][0] > 0.5 > colours_a["c"][1]  # the red cube's own pixels, not the declared grey
    # and the images do matter: world b's own images put the objects elsewhere
    shift = moved.set_index("object_id").x - frame_a.set_index("object_id").x
    assert np.allclose(shift, 0.05, atol=0.005)


def test_an_object_out_of_view_is_absent_and_remembered_where_last_seen():
    scenario = load_scenario(SCENARIOS / "experiment1.yaml")
    with build_reproduction(scenario) as world:
        body = Body(world, world.robot, VisionParams(model="rendered"))
        first = body.look(0.0, seed=1, n_frames=2, fps=30.0).set_index("object_id")
        assert first["seen"].all() and set(first.index) == set(world.objects)
        gone = "yellow_prism_r"
        before = first.loc[gone, ["x", "y", "z"]].to_numpy(float)
        # carried off by hand to the floor far behind every desk camera
        p.resetBasePositionAndOrientation(world.objects[gone].body, [6.0, 9.0, 0.05], [0, 0, 0, 1],
                                          physicsClientId=world.client)
        world.rest.forget()
        frame = DeskCameras(world, VisionParams()).frame(np.random.default_rng(0))
        assert gone not in set(frame.object_id) and len(frame) == len(world.objects) - 1
        second = body.look(0.0, seed=2, n_frames=2, fps=30.0).set_index("object_id")
        assert not second.loc[gone, "seen"] and second.drop(index=gone)["seen"].all()
        assert second.loc[gone, "last_seen"] == pytest.approx(first.loc[gone, "last_seen"])
        assert second.loc[gone, "last_seen"] < second.drop(index=gone)["last_seen"].min()
        assert np.allclose(second.loc[gone, ["x", "y", "z"]].to_numpy(float), before)


def test_an_object_under_another_is_not_perceived():
    """A small cube with a bigger one set exactly on it: its top is hidden, so it is absent."""
    objs = [SceneObject(id="low", shape="cube", size=0.05, rgb=[0.9, 0.1, 0.1], xy=[0.0, 0.0]),
            SceneObject(id="lid", shape="cube", size=0.08, rgb=[0.1, 0.1, 0.9], xy=[0.2, 0.0])]
    with _world(objs) as w:
        top = w.params.desk_height + 0.05 + 0.04
        p.resetBasePositionAndOrientation(w.objects["lid"].body, [0.0, 0.0, top], [0, 0, 0, 1], physicsClientId=w.client)
        w.settle(max_time=1.0)
        frame = DeskCameras(w, VisionParams()).frame(np.random.default_rng(0))
        assert list(frame.object_id) == ["lid"]


def test_leaving_the_desks_out_of_a_render_changes_no_measurement(simple):
    """The measurement's renders leave the desks out while every object is above the desk tops
    (``knoxel.sim.desk_cameras``); with the desks drawn the frame is the same, to the bit."""
    lean, whole = DeskCameras(simple, VisionParams()), DeskCameras(simple, VisionParams(), whole=True)
    a, b = lean.frame(np.random.default_rng(5)), whole.frame(np.random.default_rng(5))
    assert len(a) == len(OBJECTS)
    assert a.equals(b)
    # and the images differ where the desk is: the lean render did leave it out
    (_, lean_images), = lean.shots()
    (_, whole_images), = whole.shots()
    desk = simple.desk_bodies["d"]
    assert (whole_images.seg == desk).sum() > 1000 and (lean_images.seg == desk).sum() == 0


def test_an_object_below_the_desk_top_is_hidden_by_the_desk():
    """Under the desk top, on the floor, an object is behind the desk for the camera above it: the
    desks are drawn then, and it is not perceived."""
    with _world(OBJECTS[:1]) as w:
        cube = w.objects["c"].body
        p.resetBasePositionAndOrientation(cube, [0.0, 0.05, 0.025], [0, 0, 0, 1], physicsClientId=w.client)
        w.rest.forget()
        cameras = DeskCameras(w, VisionParams())
        assert "c" not in set(cameras.frame(np.random.default_rng(2)).object_id)
        (_, images), = cameras.shots()
        assert (images.seg == w.desk_bodies["d"]).sum() > 1000  # the desk was drawn, and hides it


def test_the_render_cache_measures_what_rendering_every_frame_measures():
    """The cache decides from the bodies' poses whether to render again; what it hands the
    measurement must be what a render would give, so no pose reaches the frame but through pixels.
    A frame with nothing moved (a cache hit) and one after an object moved, cached and uncached."""
    with _world() as w:
        cached, fresh = DeskCameras(w, VisionParams()), DeskCameras(w, VisionParams(cache=False))
        for step in range(3):
            if step == 2:
                pos, orn = p.getBasePositionAndOrientation(w.objects["c"].body, physicsClientId=w.client)
                p.resetBasePositionAndOrientation(w.objects["c"].body, [pos[0] + 0.04, pos[1], pos[2]], orn,
                                                  physicsClientId=w.client)
            a = cached.frame(np.random.default_rng(step))
            b = fresh.frame(np.random.default_rng(step))
            assert a.equals(b), step
        assert cached.renders == 2 < fresh.renders == 3  # the second frame was the cache's
        assert abs(a.set_index("object_id").loc["c", "x"] - (pos[0] + 0.04)) < 0.004  # the move is seen
