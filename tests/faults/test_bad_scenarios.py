"""Broken scenarios, property-based: one clear ScenarioError, never anything else.

Starting from the two paper scenarios, hypothesis applies random edits (delete a key or a
list item anywhere, replace any value by one of another type, duplicate an item, rename an
id or a reference, insert an unknown key, swap two values) and checks that
``parse_scenario`` either returns a ``Scenario`` or raises ``ScenarioError`` whose text is
one line ``f.yaml: <key path>: <what is wrong>``. A smaller number of the failing files goes
through the real console script: exit 2, exactly one line on stderr, no traceback, and the
data dir is not created. Those CLI runs point Prefect at a port where nothing listens, so
they also prove that the scenario is rejected before any flow (or server contact) starts.
"""

from __future__ import annotations

import copy
import math
import socket
import subprocess
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from knoxel.errors import ScenarioError
from knoxel.scenario import Scenario, parse_scenario
from tests.support import BIN, ROOT, SCENARIOS

BASES = {name: yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text()) for name in ("experiment1", "experiment2")}


def _with_optional_keys(d: dict) -> dict:
    """experiment 1 with every optional key of the contract written out (same meaning)."""
    d = copy.deepcopy(d)
    for desk in d["desks"]:
        desk.setdefault("size", [1.0, 0.7])
    for obj in [o for demo in d["demonstrations"] for o in demo["objects"]] + d["reproduction"]["objects"]:
        obj.setdefault("yaw", 0.0)
        obj.setdefault("class", obj["id"])
    d["demonstrations"][0]["steps"].append({"move": "blue_cube_1", "to": [0.30, -0.25]})
    return d


BASES["experiment1_full"] = _with_optional_keys(BASES["experiment1"])

# -- values of every type, including hostile ones --------------------------------------
scalars = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["", "on", "cube", "pallet", "desk1", "green_cube_1", "a\nb", "x: y", "[", "-1", "1e999"]),
    st.integers(min_value=-10**6, max_value=10**6),
    st.sampled_from([-1, 0, 10**18, -10**18, 10**400, 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([-0.5, 1e308, -1e308, 1e-320]),
    st.booleans(),
    st.none(),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)
# keys a YAML file can have: strings of any kind, and the scalars YAML turns keys into
keys = st.one_of(st.text(max_size=10), st.sampled_from(["id", "class", "in", "steps", "float", "int",
                                                        "list[float]", "a[0]", "x.y", "on", "",
                                                        "sigma\nx", "a\rb", "\u2028", "\x85"]),
                 st.integers(-3, 3), st.booleans(), st.none())


def paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return out
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(paths(v, prefix + (k,)))
    return out


def containers(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if isinstance(node, (dict, list)) else []
    if isinstance(node, dict):
        for k, v in node.items():
            out.extend(containers(v, prefix + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.extend(containers(v, prefix + (i,)))
    return out


def get(node: Any, path: tuple) -> Any:
    for p in path:
        node = node[p]
    return node


def fmt(path: tuple) -> str:
    """A key path as ScenarioError writes it: demonstrations[0].objects[2].shape."""
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else str(p)) for i, p in enumerate(path))


def same_type(a: Any, b: Any) -> bool:
    kinds = ((bool,), (int, float), (str,), (list,), (dict,), (type(None),))
    return any(isinstance(a, k) and isinstance(b, k) for k in kinds)


@st.composite
def edit(draw, data: Any) -> str:
    """Apply one random edit to ``data`` in place; returns what was done (for the report)."""
    all_paths = paths(data)
    kind = draw(st.sampled_from(["delete", "retype", "hostile_number", "duplicate", "rename", "unknown_key",
                                 "swap"]))
    if kind == "delete" and all_paths:
        p = draw(st.sampled_from(all_paths))
        del get(data, p[:-1])[p[-1]]
        return f"delete {p}"
    if kind == "retype" and all_paths:
        p = draw(st.sampled_from(all_paths))
        old = get(data, p)
        new = draw(values.filter(lambda v: not same_type(v, old)))
        get(data, p[:-1])[p[-1]] = new
        return f"retype {p} = {new!r}"
    if kind == "hostile_number":
        numbers = [p for p in all_paths if isinstance(get(data, p), (int, float)) and not isinstance(get(data, p), bool)]
        if numbers:
            p = draw(st.sampled_from(numbers))
            new = draw(st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 10**400, -1, 0, 1e-300]))
            get(data, p[:-1])[p[-1]] = new
            return f"number {p} = {new!r}"
    if kind == "duplicate":
        lists = [c for c in containers(data) if isinstance(get(data, c), list) and get(data, c)]
        if lists:
            c = draw(st.sampled_from(lists))
            lst = get(data, c)
            i = draw(st.integers(0, len(lst) - 1))
            lst.insert(draw(st.integers(0, len(lst))), copy.deepcopy(lst[i]))
            return f"duplicate {c}[{i}]"
    if kind == "rename":
        named = [p for p in all_paths if p[-1] in ("id", "desk", "stack", "onto", "put", "in", "move", "class")]
        if named:
            p = draw(st.sampled_from(named))
            strings = sorted({str(get(data, q)) for q in named} | {"desk9", "Green Cube", ""})
            new = draw(st.one_of(st.sampled_from(strings), st.text(max_size=8)))
            get(data, p[:-1])[p[-1]] = new
            return f"rename {p} = {new!r}"
    if kind == "unknown_key":
        dicts = [c for c in containers(data) if isinstance(get(data, c), dict)]
        c = draw(st.sampled_from(dicts))
        k = draw(keys)
        get(data, c)[k] = draw(values)
        return f"insert {c}[{k!r}]"
    if kind == "swap" and len(all_paths) >= 2:
        a, b = draw(st.lists(st.sampled_from(all_paths), min_size=2, max_size=2, unique=True))
        if a[: len(b)] != b and b[: len(a)] != a:  # neither contains the other
            va, vb = get(data, a), get(data, b)
            get(data, a[:-1])[a[-1]], get(data, b[:-1])[b[-1]] = copy.deepcopy(vb), copy.deepcopy(va)
            return f"swap {a} <-> {b}"
    return "no-op"


@st.composite
def broken_scenarios(draw) -> tuple[dict, list[str]]:
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    done = [name] + [draw(edit(data)) for _ in range(draw(st.integers(1, 3)))]
    return data, done


def check_parse(data: Any, done: list[str]) -> Scenario | ScenarioError:
    try:
        return parse_scenario(data, "f.yaml")
    except ScenarioError as e:
        text = str(e)
        assert text.startswith("f.yaml: "), (done, text)
        assert len(text.splitlines()) == 1 and "\n" not in text, f"{done}: not one line: {text!r}"
        assert e.exit_code == 2 and e.file == "f.yaml" and e.path and e.message, (done, text)
        return e
    except Exception as e:  # noqa: BLE001
        pytest.fail(f"{done}: {type(e).__name__} instead of ScenarioError: {e}")


def finite_numbers(node: Any) -> bool:
    if isinstance(node, float):
        return math.isfinite(node)
    if isinstance(node, dict):
        return all(finite_numbers(v) for v in node.values())
    if isinstance(node, list):
        return all(finite_numbers(v) for v in node)
    return True


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(broken_scenarios())
def test_parse_scenario_returns_a_scenario_or_one_scenario_error(case):
    data, done = case
    check_parse(data, done)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(broken_scenarios())
def test_an_accepted_scenario_has_only_finite_numbers(case):
    """Metres and radians are finite: a scenario that loads never holds NaN or infinity."""
    data, done = case
    result = check_parse(data, done)
    if isinstance(result, Scenario):
        assert finite_numbers(result.model_dump(mode="python")), f"{done}: accepted with a non-finite number"


NUMBER_PATHS = sorted({(name, p) for name, d in BASES.items() for p in paths(d)
                       if isinstance(get(d, p), (int, float)) and not isinstance(get(d, p), bool)}, key=repr)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(NUMBER_PATHS), st.sampled_from([math.nan, math.inf, -math.inf]))
def test_a_non_finite_number_is_rejected_at_its_key(where, bad):
    """NaN or infinity for any number of the contract (metres, radians, counts, RGB) is one
    error naming that key, not a crash in a later check ("(top level): math domain error")."""
    name, p = where
    data = copy.deepcopy(BASES[name])
    get(data, p[:-1])[p[-1]] = bad
    done = [name, f"number {p} = {bad!r}"]
    e = check_parse(data, done)
    assert isinstance(e, ScenarioError), f"{done}: accepted"
    key = fmt(p[:-1]) if isinstance(p[-1], int) else fmt(p)
    field = next(q for q in reversed(p) if isinstance(q, str))
    at_key = e.path.startswith(key)
    # a check of the enclosing object may report it there, if its message names the key
    at_owner = e.path != "(top level)" and key.startswith(e.path) and field in e.message
    assert at_key or at_owner, f"{done}: error names {e.path!r}, not {key!r}: {e}"


_STRICT_DICTS = [("vision",), ("desks", 0), ("demonstrations", 0), ("demonstrations", 0, "objects", 1),
                 ("demonstrations", 0, "steps", 0), ("reproduction",), ("reproduction", "robot"),
                 ("reproduction", "objects", 0)]


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(BASES)), st.sampled_from(_STRICT_DICTS), keys.filter(lambda k: k is not None))
def test_an_unknown_key_error_names_that_key(name, where, key):
    data = copy.deepcopy(BASES[name])
    target = get(data, where)
    if key in target or str(key) in target:
        return
    target[key] = 1
    e = check_parse(data, [name, f"insert {where}[{key!r}]"])
    assert isinstance(e, ScenarioError)
    base = fmt(where)
    assert e.path != base and e.path.startswith(base), f"key {key!r} in {base}: path {e.path!r}"
    assert str(key) in e.path or repr(key) in e.path or repr(str(key)) in e.path, (key, e.path)


# -- the real CLI on broken files --------------------------------------------------------
def _dead_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed again: nothing listens there


_CLI_SEEN: list[int] = []


def _unknown_key_with_a_line_break() -> tuple[dict, list[str]]:
    d = copy.deepcopy(BASES["experiment1"])
    d["vision"]["sigma\nx"] = 0.01  # a YAML file can say "sigma\nx": 0.01
    return d, ["experiment1", "insert ('vision',)['sigma\\nx']"]


# the property and the check that it ran share _CLI_SEEN: one xdist group, one worker
@pytest.mark.slow
@pytest.mark.xdist_group("bad_scenarios_cli")
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(broken_scenarios())
def test_cli_rejects_a_broken_file_with_one_line_and_writes_nothing(tmp_path_factory, case):
    data, done = case
    if _check_cli(data, done, tmp_path_factory.mktemp("badcli")):
        _CLI_SEEN.append(1)


@pytest.mark.slow
def test_cli_unknown_key_with_a_line_break_is_still_one_line(tmp_path):
    assert _check_cli(*_unknown_key_with_a_line_break(), tmp_path)


def _check_cli(data: dict, done: list[str], root: Path) -> bool:
    """Run the real CLI on ``data`` if it fails to parse; False if it parses (not run)."""
    f = root / "scenario.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    reloaded = yaml.safe_load(f.read_text())
    try:
        parse_scenario(reloaded, str(f))
    except ScenarioError as e:
        expected = e
    else:
        return False  # it loads: running it is the pipeline tests' job; parsing it is enough here
    out = root / "data"
    env = {"PREFECT_API_URL": f"http://127.0.0.1:{_dead_port()}/api", "PREFECT_HOME": str(root / "prefect"),
           "PATH": "/usr/bin:/bin", "HOME": str(root)}
    r = subprocess.run([str(BIN / "knoxel"), "run", str(f), "--data", str(out)], capture_output=True, text=True,
                       cwd=ROOT, env=env, timeout=120)
    assert r.returncode == 2, (done, r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, (done, r.stderr)
    lines = r.stderr.rstrip("\n").split("\n")
    assert len(lines) == 1, f"{done}: {len(lines)} stderr lines: {r.stderr!r}"
    assert lines[0] == f"knoxel: {expected}", (done, lines[0])
    assert not out.exists(), f"{done}: the data dir was created"
    assert r.stdout == ""
    return True


@pytest.mark.xdist_group("bad_scenarios_cli")
def test_the_cli_property_really_ran_the_cli():
    """Hypothesis must have sent some failing files through the CLI (not only loadable ones)."""
    if not _CLI_SEEN:
        pytest.skip("the CLI property did not run in this session (deselected?)")
    assert len(_CLI_SEEN) >= 4
