"""Issue 22 point 4: the scenario format is in the repository, and editors can check it.

docs/scenarios.md lists every key of the models that validate scenarios (found here by walking
the models' JSON Schema, not by the generator of the doc's table); docs/scenario.schema.json is
what `knoxel schema scenario` prints; every shipped scenario names that file for the YAML
language server and validates against it with jsonschema; a misspelt key names itself and the
closest known one.
"""

from __future__ import annotations

import json
import re

import jsonschema
import pytest
import yaml

from knoxel.errors import ScenarioError
from knoxel.scenario import Scenario, parse_scenario
from tests.support import ROOT, SCENARIOS, knoxel_cli

DOC = ROOT / "docs" / "scenarios.md"
SCHEMA = ROOT / "docs" / "scenario.schema.json"
COMMENT = "# yaml-language-server: $schema=../docs/scenario.schema.json"


def _schema_paths(schema: dict, node: dict, prefix: str = "") -> set[str]:
    """Every key path of the JSON Schema, `[]` after a list of mappings (an independent walk)."""
    def resolve(n: dict) -> list[dict]:
        if "$ref" in n:
            return resolve(schema["$defs"][n["$ref"].rsplit("/", 1)[-1]])
        for k in ("anyOf", "oneOf", "allOf"):
            if k in n:
                return [m for sub in n[k] for m in resolve(sub)]
        return [n]

    paths: set[str] = set()
    for obj in resolve(node):
        for key, sub in obj.get("properties", {}).items():
            for s in resolve(sub):
                if s.get("type") == "array" and any("properties" in i for i in resolve(s.get("items", {}))):
                    paths.add(f"{prefix}{key}[]")
                    paths |= _schema_paths(schema, s["items"], f"{prefix}{key}[].")
                else:
                    paths.add(f"{prefix}{key}")
                    if "properties" in s:
                        paths |= _schema_paths(schema, s, f"{prefix}{key}.")
    return paths


def _doc_keys() -> dict[str, list[str]]:
    text = DOC.read_text()
    table = text[text.index("<!-- keys: begin"):text.index("<!-- keys: end -->")]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in table.splitlines() if line.startswith("| `")]
    return {r[0].strip("`"): r for r in rows}


def test_the_doc_lists_every_key_of_the_models():
    schema = Scenario.model_json_schema(by_alias=True)
    paths = _schema_paths(schema, schema)
    assert {"name", "vision.sigma", "demonstrations[].steps[].onto", "reproduction.objects[].class",
            "reproduction.expect.concepts[].relation"} <= paths  # the walk itself finds nested keys
    documented = _doc_keys()
    assert paths - set(documented) == set(), "keys of the models missing from docs/scenarios.md"
    assert set(documented) - paths == set(), "docs/scenarios.md lists keys the models do not have"
    for key, row in documented.items():
        assert row[2], f"{key}: no meaning in the doc's table"


def test_the_doc_gives_each_default_and_unit_as_the_models_do():
    documented = _doc_keys()
    assert documented["vision.sigma"][1] == str(Scenario.model_fields["vision"].default.sigma)
    assert documented["vision.fps"][1] == "30.0" and "(Hz)" in documented["vision.fps"][2]
    assert documented["desks[].size"][1] == "[1.0, 0.7]" and "(m)" in documented["desks[].size"][2]
    assert documented["seed"][1] == "required"
    assert "(rad)" in documented["demonstrations[].objects[].yaw"][2]
    r = knoxel_cli("schema", "scenario", "--keys")
    assert r.returncode == 0, r.stderr
    text = DOC.read_text()
    assert r.stdout in text, "the doc's key table is not what `knoxel schema scenario --keys` prints: regenerate it"


def test_the_shipped_schema_is_the_generated_one_and_validates_the_shipped_scenarios():
    r = knoxel_cli("schema", "scenario")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == json.loads(SCHEMA.read_text()), "docs/scenario.schema.json is stale"
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    files = sorted(SCENARIOS.glob("*.yaml"))
    assert len(files) >= 5
    for f in files:
        assert f.read_text().splitlines()[0] == COMMENT, f"{f.name} does not name the schema on its first line"
        assert list(validator.iter_errors(yaml.safe_load(f.read_text()))) == [], f.name
    bad = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    bad["demonstrations"][0]["objects"][0]["shape"] = "sphere"
    assert list(validator.iter_errors(bad)), "the schema accepts a shape the models reject"
    assert knoxel_cli("schema", "nothing").returncode == 2


def test_the_doc_example_is_a_valid_scenario():
    text = DOC.read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    full = [b for b in blocks if b.lstrip().startswith("# yaml-language-server") and "name:" in b]
    assert full, "no complete example in docs/scenarios.md"
    for b in full:
        parse_scenario(yaml.safe_load(b), "docs/scenarios.md example")


def _fault(data) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        parse_scenario(data, "f.yaml")
    return e.value


@pytest.mark.parametrize("where, typo, meant, path", [
    ((), "demonstration", "demonstrations", "demonstration"),
    (("vision",), "sigam", "sigma", "vision.sigam"),
    (("demonstrations", 0, "steps", 0), "ontoo", "onto", "demonstrations[0].steps[0].ontoo"),
    (("reproduction", "objects", 1), "clas", "class", "reproduction.objects[1].clas"),
    (("reproduction",), "expects", "expect", "reproduction.expects"),
])
def test_a_misspelt_key_names_itself_and_the_closest_known_one(where, typo, meant, path):
    data = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    node = data
    for part in where:
        node = node[part]
    node[typo] = node.pop(meant) if meant in node else 1
    e = _fault(data)
    assert e.line() == f"f.yaml: {path}: unknown key `{typo}`; did you mean `{meant}`?", e.line()


def test_an_unknown_key_like_no_known_one_gets_no_guess_and_other_faults_still_count():
    data = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    data["colour_of_the_sky"] = "blue"
    assert _fault(data).message == "unknown key `colour_of_the_sky`"
    data = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    data["demonstration"] = data.pop("demonstrations")
    data.pop("seed")  # a second fault: counted, while the typo's own "missing" is not
    assert _fault(data).message.endswith("did you mean `demonstrations`? (and 1 more)")


def test_every_misspelt_key_is_named_in_the_one_error(tmp_path):
    """Two typos, one at the top and one nested: both named with their guesses, one line, exit 2."""
    data = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    data["sede"] = data.pop("seed")
    data["vision"]["sigm"] = data["vision"].pop("sigma")
    f = tmp_path / "typos.yaml"
    f.write_text(yaml.safe_dump(data))
    r = knoxel_cli("run", f, "--data", tmp_path / "d")
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip()
    assert len(err.splitlines()) == 1 and "more)" not in err, err  # their own "missing" keys do not count
    assert "sede: unknown key `sede`; did you mean `seed`?" in err, err
    assert "vision.sigm: unknown key `sigm`; did you mean `sigma`?" in err, err


def test_the_console_reports_a_typo_in_one_line(tmp_path):
    data = yaml.safe_load((SCENARIOS / "experiment1.yaml").read_text())
    data["demonstration"] = data.pop("demonstrations")
    f = tmp_path / "typo.yaml"
    f.write_text(yaml.safe_dump(data))
    r = knoxel_cli("run", f, "--data", tmp_path / "d")
    assert r.returncode == 2
    assert r.stderr.strip() == f"knoxel: {f}: demonstration: unknown key `demonstration`; did you mean `demonstrations`?"
    assert not (tmp_path / "d").exists()
