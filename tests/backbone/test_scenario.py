"""Scenario loading: every contract file loads; every broken one gives one clear error."""

from pathlib import Path

import pytest
import yaml

from knoxel.errors import ScenarioError
from knoxel.scenario import Put, Stack, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[2]


def base() -> dict:
    return yaml.safe_load((ROOT / "scenarios" / "experiment1.yaml").read_text())


def pallet_base() -> dict:
    return yaml.safe_load((ROOT / "scenarios" / "experiment2.yaml").read_text())


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "scenarios").glob("*.yaml")))
def test_shipped_scenarios_load(name):
    s = load_scenario(ROOT / "scenarios" / name)
    assert s.demonstrations and s.reproduction.objects


def test_paper_scenarios_are_the_shared_ones():
    shared = ROOT.parent / "shared" / "scenarios"
    if not shared.is_dir():
        pytest.skip("no shared/ beside the checkout")
    schema_comment = "# yaml-language-server: $schema=../docs/scenario.schema.json\n"
    for f in shared.glob("*.yaml"):
        shipped = (ROOT / "scenarios" / f.name).read_text()
        # the shipped copy adds one first line: the schema editors validate and complete it with
        assert shipped.startswith(schema_comment) and shipped[len(schema_comment):] == f.read_text()


def test_models_are_typed():
    s = load_scenario(ROOT / "scenarios" / "experiment2.yaml")
    assert isinstance(s.demonstrations[0].steps[0], Put)
    assert s.demonstrations[0].steps[0].in_ == "bright_pallet_a"
    pallet = s.demonstrations[0].objects[0]
    assert pallet.instance_of == "bright_pallet" and pallet.capacity == 4
    assert pallet.extent == (0.30, 0.22, 0.05)
    e1 = load_scenario(ROOT / "scenarios" / "experiment1.yaml")
    assert isinstance(e1.demonstrations[0].steps[0], Stack)
    assert e1.vision.sigma == 0.0033 and e1.demonstrations[0].objects[0].instance_of == "green_cube_1"
    assert e1.reproduction.expect.concepts[0].relation == "on"


def fault(data: dict) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "x.yaml")
    e = info.value
    assert "\n" not in str(e) and str(e).startswith("x.yaml: ")
    assert e.exit_code == 2
    return e


def test_missing_required_key():
    d = base(); del d["seed"]
    e = fault(d)
    assert e.path == "seed" and "missing" in e.message


def test_missing_nested_key():
    d = base(); del d["demonstrations"][1]["objects"][2]["rgb"]
    assert fault(d).path == "demonstrations[1].objects[2].rgb"


def test_unknown_shape():
    d = base(); d["demonstrations"][0]["objects"][1]["shape"] = "sphere"
    e = fault(d)
    assert e.path == "demonstrations[0].objects[1].shape" and "sphere" in e.message


def test_duplicate_object_id():
    d = base(); d["demonstrations"][0]["objects"][1]["id"] = "green_cube_1"
    e = fault(d)
    assert e.path == "demonstrations[0].objects[1].id" and "duplicate" in e.message


def test_step_names_unknown_object():
    d = base(); d["demonstrations"][0]["steps"][1]["onto"] = "purple_cube"
    e = fault(d)
    assert e.path == "demonstrations[0].steps[1].onto" and "purple_cube" in e.message


def test_pallet_without_capacity():
    d = pallet_base(); del d["demonstrations"][0]["objects"][1]["capacity"]
    e = fault(d)
    assert e.path == "demonstrations[0].objects[1]" and "capacity" in e.message


def test_object_off_its_desk():
    d = base(); d["demonstrations"][0]["objects"][0]["xy"] = [0.49, 0.10]
    e = fault(d)
    assert e.path == "demonstrations[0].objects[0].xy" and "off desk" in e.message


def test_reproduction_object_off_its_desk():
    d = base(); d["reproduction"]["objects"][0]["xy"] = [0.10, 0.34]
    assert fault(d).path == "reproduction.objects[0].xy"


def test_two_objects_overlapping():
    d = base(); d["demonstrations"][0]["objects"][1]["xy"] = [-0.18, 0.11]
    e = fault(d)
    assert e.path == "demonstrations[0].objects[1].xy" and "overlaps" in e.message


def test_unknown_key_is_an_error():
    d = base(); d["vision"]["sigam"] = 0.1
    e = fault(d)
    assert e.path == "vision.sigam" and "unknown key" in e.message


def test_put_into_a_non_pallet():
    d = pallet_base(); d["demonstrations"][0]["steps"][0]["in"] = "cube_blue"
    assert fault(d).path == "demonstrations[0].steps[0].in"


def test_unknown_desk():
    d = base(); d["reproduction"]["objects"][0]["desk"] = "desk9"
    assert fault(d).path == "reproduction.objects[0].desk"


def test_bad_name():
    d = base(); d["name"] = "Experiment 1"
    assert fault(d).path == "name"


def test_bare_on_in_expect_is_understood():
    d = base(); d["reproduction"]["expect"]["concepts"][0]["relation"] = True
    assert parse_scenario(d).reproduction.expect.concepts[0].relation == "on"


def test_yaml_syntax_error(tmp_path):
    f = tmp_path / "broken.yaml"
    f.write_text("name: x\nseed: [1, 2\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(f) in str(info.value) and "YAML syntax error" in str(info.value) and "line" in info.value.path


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "nope.yaml")
    assert info.value.exit_code == 2


def test_optional_keys_default():
    d = base(); del d["vision"]; del d["description"]; d["desks"][0].pop("size", None)
    s = parse_scenario(d)
    assert s.vision.fps == 30 and s.vision.sigma == 0.0033 and s.desks[0].size == [1.0, 0.7]
