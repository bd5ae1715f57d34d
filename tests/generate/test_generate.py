"""The scenario generator: deterministic, every family, and checks that catch bad expects (pure, fast)."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from knoxel.perception.colour import ground_colour
from knoxel.evaluation.generate import FAMILIES, check_scenario, draw_scenario, dump, formulas, generate_suite, parse_families
from knoxel.scenario import load_scenario, parse_scenario

ALL = list(FAMILIES)


@pytest.fixture(scope="module")
def suite():
    return generate_suite(ALL, 2 * len(ALL), seed=11)


def test_every_family_of_the_issue_exists():
    assert set(ALL) == {"stack_colour", "stack_shape", "stack_class", "tower", "sort_colour", "sort_shape",
                        "sort_class", "two_concepts", "three_concepts", "stack_and_sort", "place", "distractor"}


def test_same_seed_same_files_other_seed_other_files():
    a = [dump(d) for d in generate_suite(ALL, len(ALL), seed=5)]
    b = [dump(d) for d in generate_suite(ALL, len(ALL), seed=5)]
    c = [dump(d) for d in generate_suite(ALL, len(ALL), seed=6)]
    assert a == b
    assert all(x != y for x, y in zip(a, c))


def test_every_generated_file_follows_the_contract_and_passes_its_checks(suite):
    for doc in suite:
        sc = parse_scenario(yaml.safe_load(dump(doc)), doc["name"])
        assert sc.family == doc["family"]
        assert check_scenario(doc) == []
        assert 1 <= len(sc.desks) <= 4 and len(sc.demonstrations) >= 2


def _events(doc, concept):
    """Independent reading of a file: (source props, target props) of the steps of a concept."""
    rel_of = {"stack": "on", "put": "in", "move": "at"}
    out = []
    for demo in doc["demonstrations"]:
        objs = {o["id"]: o for o in demo["objects"]}
        props = {i: {"color": ground_colour(np.array(o["rgb"]))[0], "shape": o["shape"],
                     "instance_of": o.get("class", i)} for i, o in objs.items()}
        for step in demo["steps"]:
            kind = next(k for k in ("stack", "put", "move") if k in step)
            if rel_of[kind] != concept["relation"]:
                continue
            src = props[step[kind]]
            if any(src[k] != v for k, v in concept["source"].items()):
                continue
            if kind == "move":
                if all(abs(a - b) <= 0.01 for a, b in zip(step["to"], concept["target"]["place"])):
                    out.append((src, None))
                continue
            tgt = props[step["onto" if kind == "stack" else "in"]]
            if all(tgt[k] == v for k, v in concept["target"].items()):
                out.append((src, tgt))
    return out


def test_expected_concepts_have_two_events_and_differ_outside_them(suite):
    """Read back from the YAML alone: each concept has >= 2 key events, and each source
    property it does not name takes a different value in every one of them."""
    for doc in suite:
        for c in doc["reproduction"]["expect"]["concepts"]:
            evs = _events(doc, c)
            assert len(evs) >= 2, (doc["name"], c)
            for p in {"color", "shape", "instance_of"} - set(c["source"]):
                values = [s[p] for s, _ in evs]
                assert len(set(values)) == len(values), (doc["name"], c, p, values)


def test_suite_covers_both_formulas_of_sorting():
    docs = [draw_scenario(f, 3, i) for f in ("sort_colour", "sort_shape", "sort_class") for i in range(6)]
    seen = {formulas(d)[0] for d in docs}
    assert seen == {"F3", "F4"}
    for d in docs:  # independently: sources against the pallet's capacity in the new scene
        rep = d["reproduction"]["objects"]
        cap = sum(o["capacity"] for o in rep if o["shape"] == "pallet")
        src = d["reproduction"]["expect"]["concepts"][0]["source"]
        n = sum(1 for o in rep if o["shape"] != "pallet" and all(
            {"color": ground_colour(np.array(o["rgb"]))[0], "shape": o["shape"],
             "instance_of": o.get("class", o["id"])}[k] == v for k, v in src.items()))
        assert formulas(d)[0] == ("F3" if n <= cap else "F4")


def test_towers_have_three_to_five_levels_and_some_share_a_spot():
    docs = [draw_scenario("tower", 2, i) for i in range(12)]
    levels = {len(d["reproduction"]["expect"]["concepts"]) + 1 for d in docs}
    assert levels <= {3, 4, 5} and len(levels) >= 2
    same = [d for d in docs if d["demonstrations"][0]["objects"][0]["xy"] == d["demonstrations"][1]["objects"][0]["xy"]]
    assert same and len(same) < len(docs)


# ---- the checks catch what they must

def _stack_doc():
    return copy.deepcopy(draw_scenario("stack_colour", 1, 0))


def test_check_catches_a_shared_source_property():
    doc = _stack_doc()
    a, b = (next(o for o in demo["objects"] if o["id"] == demo["steps"][0]["stack"]) for demo in doc["demonstrations"])
    b["shape"] = a["shape"]
    assert any("source shape" in p and "repeats" in p for p in check_scenario(doc))


def test_check_catches_too_few_key_events():
    doc = _stack_doc()
    del doc["demonstrations"][1]
    assert any("1 key event(s), needs 2" in p for p in check_scenario(doc))


def test_check_catches_a_taken_top_and_a_full_pallet():
    doc = _stack_doc()
    demo = doc["demonstrations"][0]
    step = demo["steps"][0]
    other = next(o for o in demo["objects"] if o["id"] not in (step["stack"], step["onto"])) if len(demo["objects"]) > 2 else None
    if other is None:
        other = {"id": "extra_1", "shape": "cube", "size": 0.05, "rgb": [0.1, 0.2, 0.85], "xy": [0.3, 0.22]}
        demo["objects"].append(other)
    demo["steps"].append({"stack": other["id"], "onto": step["onto"]})
    assert any("top of" in p and "is taken" in p for p in check_scenario(doc))
    sort = copy.deepcopy(draw_scenario("sort_shape", 1, 0))
    demo = sort["demonstrations"][0]
    pallet = next(o for o in demo["objects"] if o["shape"] == "pallet")
    pallet["capacity"] = 1
    demo["steps"].append(dict(demo["steps"][0]))  # a second object's worth: the same put again
    assert any("is full" in p for p in check_scenario(sort))


def test_check_catches_an_occupied_spot_and_close_unrelated_put_downs():
    doc = copy.deepcopy(draw_scenario("distractor", 1, 1))
    demo = doc["demonstrations"][0]
    mover = next(s for s in demo["steps"] if "move" in s)
    still = next(o for o in demo["objects"] if o["id"] != mover["move"] and o["shape"] != "pallet"
                 and all(o["id"] not in s.values() for s in demo["steps"]))
    mover["to"] = list(still["xy"])
    assert any("is not free" in p for p in check_scenario(doc))
    doc = copy.deepcopy(draw_scenario("distractor", 1, 1))
    a = next(s for s in doc["demonstrations"][0]["steps"] if "move" in s)
    b = next(s for s in doc["demonstrations"][1]["steps"] if "move" in s)
    b["to"] = [a["to"][0] + 0.02, a["to"][1]]
    problems = check_scenario(doc)
    assert any("closer than" in p for p in problems) or any("not free" in p for p in problems)


def test_check_catches_an_event_of_two_concepts_and_a_reproduction_without_sources():
    doc = _stack_doc()
    c = doc["reproduction"]["expect"]["concepts"][0]
    doc["reproduction"]["expect"]["concepts"].append({"source": dict(c["source"]), "target": {}, "relation": "on"})
    assert any("is a key event of concepts [0, 1]" in p for p in check_scenario(doc))
    doc = _stack_doc()
    src = doc["reproduction"]["expect"]["concepts"][0]["source"]
    doc["reproduction"]["objects"] = [o for o in doc["reproduction"]["objects"]
                                      if ground_colour(np.array(o["rgb"]))[0] != src["color"]]
    assert any("has no source" in p for p in check_scenario(doc))


def test_check_catches_a_broken_contract():
    doc = _stack_doc()
    doc["demonstrations"][0]["objects"][0]["shape"] = "sphere"
    assert check_scenario(doc)[0].startswith("contract:")


def test_family_option_parsing():
    assert parse_families(None) == ALL and parse_families("tower, place") == ["tower", "place"]
    with pytest.raises(ValueError, match="unknown"):
        parse_families("tower,pyramid")


def test_cli_writes_a_suite_that_loads_and_sweep_takes_the_folder(tmp_path):
    from knoxel.cli.commands.sweep import expand_scenarios

    knoxel = [str(Path(sys.executable).parent / "knoxel")]
    r = subprocess.run([*knoxel, "generate", "--out", str(tmp_path / "s"), "--count", "5", "--seed", "4",
                        "--families", "tower,place"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    files = sorted((tmp_path / "s").glob("*.yaml"))
    assert len(files) == 5
    assert [load_scenario(f).family for f in files].count("tower") == 3
    assert expand_scenarios([tmp_path / "s"]) == files
    bad = subprocess.run([*knoxel, "generate", "--out", str(tmp_path / "t"), "--families", "pyramid"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "pyramid" in bad.stderr and not (tmp_path / "t").exists()


def test_generated_files_name_a_schema_editors_can_open_and_that_validates_them(tmp_path):
    """Like the shipped scenarios, a generated file's first line is the YAML language server's
    schema comment; its path, taken relative to the file as the language server does, is a file,
    it is the schema the models give now, and every generated file validates against it."""
    import re

    import jsonschema

    from knoxel.scenario import Scenario

    knoxel = [str(Path(sys.executable).parent / "knoxel")]
    out = tmp_path / "deep" / "s"
    r = subprocess.run([*knoxel, "generate", "--out", str(out), "--count", "3", "--seed", "2"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    files = sorted(out.glob("*.yaml"))
    assert len(files) == 3
    for f in files:
        first = f.read_text().splitlines()[0]
        m = re.fullmatch(r"# yaml-language-server: \$schema=(\S+)", first)
        assert m, first
        schema_path = (f.parent / m.group(1)).resolve()
        assert schema_path.is_file(), schema_path
        schema = json.loads(schema_path.read_text())
        assert schema["$defs"] == Scenario.model_json_schema(by_alias=True)["$defs"]
        jsonschema.Draft202012Validator(schema).validate(yaml.safe_load(f.read_text()))


def test_sweep_refuses_a_folder_without_scenarios(tmp_path):
    from knoxel.cli.commands.sweep import expand_scenarios
    from knoxel.errors import InputError

    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no \\*.yaml"):
        expand_scenarios([tmp_path / "empty"])
    f = tmp_path / "a.yaml"
    f.write_text("x: 1\n")
    assert expand_scenarios([f, tmp_path / "empty" / ".." / "a.yaml"])[0] == f
