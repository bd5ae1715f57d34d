"""The conceptual space (knoxel.space) and HSV colour grounding (knoxel.perception.colour)."""

import colorsys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from knoxel.perception.colour import FOCAL_COLOURS, FOCAL_HUES, HSV, HSV_CONTEXT, ground_colour, rgb_to_hsv
from knoxel.space.relations import ON
from knoxel.space import Context, Domain, Prototype, differences, discrete_mismatch, distance, nearest_prototype


def test_focal_prototypes_are_the_papers_hues_and_three_achromatic():
    names = [p.name for p in FOCAL_COLOURS]
    assert sorted(names) == ["black", "blue", "green", "grey", "red", "white", "yellow"]
    hues = {p.name: p.centre[0] for p in FOCAL_COLOURS if p.name in FOCAL_HUES}
    assert hues == pytest.approx({"red": 0.0, "yellow": 1 / 6, "green": 1 / 3, "blue": 2 / 3})
    assert all(p.centre[1:] == (1.0, 1.0) and p.context.weights == HSV_CONTEXT.weights
               for p in FOCAL_COLOURS if p.name in FOCAL_HUES)
    # achromatic: saturation 0, and hue (undefined there) has no weight
    achromatic = {p.name: p for p in FOCAL_COLOURS if p.name not in FOCAL_HUES}
    assert set(achromatic) == {"white", "grey", "black"}
    assert all(p.centre[1] == 0.0 and p.context.weights[0] == 0.0 for p in achromatic.values())


@pytest.mark.parametrize("rgb, name", [
    ([0.92, 0.92, 0.88], "white"),  # experiment 2's bright pallet (was "yellow" with hues only)
    ([0.15, 0.15, 0.18], "black"),  # its dark pallet (was "blue")
    ([0.631, 0.639, 0.647], "white"),  # a white cylinder as the camera saw it with a prism on top
    ([0.443, 0.384, 0.443], "grey"),  # a grey cylinder as rendered
    ([0.5, 0.5, 0.5], "grey"), ([1.0, 1.0, 1.0], "white"), ([0.0, 0.0, 0.0], "black"),
    ([0.7, 0.2, 0.2], "red"),  # a dull red (saturation 0.7, value 0.7): still a hue
])
def test_unsaturated_colours_ground_to_achromatic_prototypes(rgb, name):
    assert ground_colour(np.array(rgb)) == [name]


def test_focal_colour_table_is_data():
    from knoxel.perception.colour import load_focal_colours

    protos = load_focal_colours("name,hue_deg,saturation,value,w_hue,w_saturation,w_value\n"
                                "red,0,1,1,1,0.2,0.2\ncyan,180,1,1,1,0.2,0.2\n")
    assert ground_colour(np.array([0.1, 0.9, 0.9]), protos) == ["cyan"]
    with pytest.raises(ValueError, match="line 2"):
        load_focal_colours("name,hue_deg,saturation,value,w_hue,w_saturation,w_value\nred,x,1,1,1,1,1\n")


@pytest.mark.parametrize("rgb, name", [
    ([1.0, 0.0, 0.0], "red"), ([1.0, 1.0, 0.0], "yellow"), ([0.0, 1.0, 0.0], "green"), ([0.0, 0.0, 1.0], "blue"),
    ([0.85, 0.10, 0.10], "red"), ([0.95, 0.85, 0.10], "yellow"), ([0.10, 0.70, 0.20], "green"), ([0.10, 0.20, 0.85], "blue"),
])
def test_pure_and_scenario_colours_ground_to_their_focal_colour(rgb, name):
    assert ground_colour(np.array(rgb)) == [name]


def test_context_weights_are_the_papers():
    assert HSV_CONTEXT.weights == (1.0, 0.2, 0.2)
    assert HSV.dims == ("hue", "saturation", "value")
    # a full step in saturation costs sqrt(0.2), the same step in hue 1
    assert distance(np.array([0.5, 1.0, 1.0]), np.array([0.5, 0.0, 1.0]), HSV_CONTEXT) == pytest.approx(np.sqrt(0.2))
    assert distance(np.array([0.5, 1.0, 1.0]), np.array([0.5, 1.0, 0.0]), HSV_CONTEXT) == pytest.approx(np.sqrt(0.2))
    assert distance(np.array([0.1, 1.0, 1.0]), np.array([0.3, 1.0, 1.0]), HSV_CONTEXT) == pytest.approx(0.2)


def test_hue_wraps_around():
    assert distance(np.array([0.99, 1, 1]), np.array([0.01, 1, 1]), HSV_CONTEXT) == pytest.approx(0.02)
    assert differences(np.array([0.99]), np.array([0.01]), np.array([1.0])) == pytest.approx([-0.02])
    red_350 = colorsys.hsv_to_rgb(350 / 360, 0.9, 0.9)
    assert rgb_to_hsv(np.array(red_350))[0] == pytest.approx(350 / 360)
    assert ground_colour(np.array(red_350)) == ["red"]
    # the distance to red is taken the short way round: 10 deg, not 350 deg
    _, d = nearest_prototype(rgb_to_hsv(np.array([red_350])), FOCAL_COLOURS)
    assert d[0] == pytest.approx(np.sqrt((10 / 360) ** 2 + 0.2 * 0.1**2 * 2))


def test_rather_orange_is_red():
    orange = np.array([0.95, 0.45, 0.10])
    hue_deg = rgb_to_hsv(orange)[0] * 360
    assert 20 < hue_deg < 30  # an orange: nearer red (0) than yellow (60)
    assert ground_colour(orange) == ["red"]


def test_grounding_many_colours_at_once():
    rgb = np.array([[0.95, 0.45, 0.10], [0.20, 0.65, 0.15], [0.90, 0.80, 0.20], [0.15, 0.25, 0.80]])
    assert ground_colour(rgb) == ["red", "green", "yellow", "blue"]


# Voronoi borders in hue (all prototypes share s = v = 1 and the context): half-way between
# neighbouring focal hues.
BORDERS_DEG = np.array([30.0, 90.0, 180.0, 300.0])


def _deg_to_border(h_deg: float) -> float:
    d = np.abs((h_deg - BORDERS_DEG + 180) % 360 - 180)
    return float(d.min())


@settings(max_examples=150, deadline=None)
@given(
    h=st.floats(0, 360, exclude_max=True),
    s=st.floats(0.8, 1.0), v=st.floats(0.8, 1.0),
    noise=st.lists(st.floats(-0.02, 0.02), min_size=3, max_size=3),
)
def test_nearest_prototype_is_stable_under_small_noise(h, s, v, noise):
    # With chroma s*v >= 0.64 an rgb perturbation of <= 0.02 per channel moves the hue by
    # < 60 * 0.08 / 0.6 = 8 deg, so a colour 10 deg from every border keeps its constant.
    if _deg_to_border(h) < 10:
        return
    rgb = np.array(colorsys.hsv_to_rgb(h / 360, s, v))
    noisy = np.clip(rgb + np.array(noise), 0, 1)
    assert ground_colour(noisy) == ground_colour(rgb)


def test_stability_premise_is_real_near_a_border():
    # the property above is not vacuous: across a border the constant does change
    assert ground_colour(np.array(colorsys.hsv_to_rgb(29 / 360, 1, 1))) == ["red"]
    assert ground_colour(np.array(colorsys.hsv_to_rgb(31 / 360, 1, 1))) == ["yellow"]


def test_prototype_membership_hypersphere():
    dom = Domain("d", ("a", "b"))
    p = Prototype("p", Context(dom, (1.0, 1.0)), (0.0, 0.0), radius=0.5)
    pts = np.array([[0.3, 0.3], [0.36, 0.36], [0.0, 0.5], [0.0, 0.51], [-0.49, 0.0]])
    assert p.contains(pts).tolist() == [True, False, True, False, True]


def test_prototype_membership_ellipsoid():
    # the "on" prototype: semi-axes 3 cm in x/y, 1.2 cm in the gap
    assert ON.context.weights == pytest.approx((1 / 0.03**2, 1 / 0.03**2, 1 / 0.012**2))
    pts = np.array([[0.029, 0.0, 0.0], [0.0, 0.0, 0.013], [0.02, 0.0, 0.008], [0.025, 0.0, 0.008], [0.0, 0.0, -0.011]])
    assert ON.contains(pts).tolist() == [True, False, True, False, True]
    # an ellipsoid is not a sphere: the same offset is in along x, out along the gap
    assert ON.contains(np.array([0.02, 0, 0])) and not ON.contains(np.array([0, 0, 0.02]))


def test_context_from_semi_axes_and_radius_scale_together():
    dom = Domain("d", ("a",))
    p = Prototype("p", Context.from_semi_axes(dom, (2.0,)), (1.0,), radius=1.5)
    assert p.contains(np.array([[3.9], [4.1], [-1.9], [-2.1]])).tolist() == [True, False, True, False]


def test_discrete_dimensions_count_zero_or_one():
    a = np.array(["red", "cube", "green_cube_1"], dtype=object)
    b = np.array(["red", "cylinder", "x"], dtype=object)
    assert discrete_mismatch(a, b).tolist() == [0.0, 1.0, 1.0]
    # constants carry no order: red vs yellow is as far as red vs blue
    assert discrete_mismatch(np.array(["red"]), np.array(["yellow"])) == discrete_mismatch(np.array(["red"]), np.array(["blue"]))
