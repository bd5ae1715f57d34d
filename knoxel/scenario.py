"""Scenario files: typed models and loading (the format is described in docs/scenarios.md).

A scenario is checked completely before anything is written. Every fault is reported as
one ``ScenarioError`` naming the file, the key path (``demonstrations[0].objects[2].shape``)
and what is wrong; the CLI turns it into one line and exit code 2.

The learner must never read ``Demonstration.steps`` or ``Reproduction.expect``: those are
for the demonstrating robot, the simulator and evaluation only.
"""

from __future__ import annotations

import difflib
import math
import re
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Callable, Literal, Union

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from knoxel.errors import ScenarioError

Shape = Literal["cube", "cylinder", "prism", "pallet"]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Unit = Annotated[float, Field(ge=0.0, le=1.0)]

DEFAULT_DESK_SIZE = (1.0, 0.7)
# Footprints closer than this are treated as overlapping: the physics would push them apart.
OVERLAP_TOLERANCE = 0.002
# How alike an unknown key and a known one must be (difflib ratio) to be offered as "did you mean".
CLOSE = 0.6


class _Strict(BaseModel):
    # Unknown keys are errors: a misspelt optional key would otherwise be silently ignored.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Vision(_Strict):
    fps: float = Field(30.0, gt=0, le=1000, description="rate the demonstrations are recorded at, and the paper's "
                       "camera's frame rate (Hz); the measured camera renders every few of those frames "
                       "(parameter vision.fps)")
    sigma: float = Field(0.0033, ge=0, le=0.1, description="position noise std dev per axis (m) of the paper's camera, "
                         "eq. (2) (parameter vision.model=eq2); the measured camera's noise is its depth noise")
    # An extension of the contract (optional): frames the camera loses, at random.
    drop_rate: float = Field(0.0, ge=0, lt=1, description="fraction of camera frames lost at random")


class Desk(_Strict):
    id: str = Field(pattern=r"^[A-Za-z0-9_-]+$", description="the desk's name, unique in the scenario")
    xy: Vec2 = Field(description="centre of the desk top in the world frame (m)")
    size: Annotated[list[float], Field(min_length=2, max_length=2)] = Field(
        list(DEFAULT_DESK_SIZE), description="x and y extent of the desk top (m)")

    @field_validator("size")
    @classmethod
    def _positive(cls, v: list[float]) -> list[float]:
        if any(s <= 0 for s in v):
            raise ValueError("desk size must be positive")
        return v


class ObjectKnowledge(_Strict):
    """What the robot knows of an object beforehand (shape, size, class, capacity) and the colour
    it is given; shared by scenario files and imported recordings (``knoxel.store.recordings``)."""

    id: str = Field(pattern=r"^[A-Za-z0-9_-]+$", description="the object's name, unique in its layout")
    shape: Shape = Field(description="cube, cylinder, prism (upright equilateral triangle) or pallet")
    size: Union[float, Vec3] = Field(
        description="edge of a cube, diameter and height of a cylinder, side and height of a prism (m); "
        "a pallet's [x, y, z] outer extent (m)")
    rgb: Annotated[list[Unit], Field(min_length=3, max_length=3)] = Field(
        description="colour the object is rendered in, red, green, blue each 0 to 1; the robot perceives its own")
    class_: str | None = Field(None, alias="class", description="the object's instance_of property (default: its id)")
    capacity: int | None = Field(None, ge=1, description="how many objects a pallet holds (required for a pallet)")

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, allow_inf_nan=False)

    @model_validator(mode="after")
    def _shape_rules(self) -> "ObjectKnowledge":
        if self.shape == "pallet":
            if not isinstance(self.size, list):
                raise ValueError("a pallet's size is its [x, y, z] outer extent")
            if self.capacity is None:
                raise ValueError("a pallet needs a capacity")
        elif isinstance(self.size, list):
            raise ValueError(f"a {self.shape}'s size is one number (m)")
        sizes = self.size if isinstance(self.size, list) else [self.size]
        if any(s <= 0 or s > 2.0 for s in sizes):
            raise ValueError("size must be positive and at most 2 m")
        return self

    @property
    def instance_of(self) -> str:
        return self.class_ or self.id

    @property
    def extent(self) -> tuple[float, float, float]:
        """Axis-aligned outer extent (x, y, z) in the object's own frame (m)."""
        if isinstance(self.size, list):
            return (float(self.size[0]), float(self.size[1]), float(self.size[2]))
        s = float(self.size)
        if self.shape == "prism":  # upright equilateral triangle of side s, height s
            return (s, s * math.sqrt(3) / 2, s)
        return (s, s, s)


class SceneObject(ObjectKnowledge):
    xy: Vec2 = Field(description="position relative to the centre of the desk it stands on (m)")
    yaw: float = Field(0.0, description="turn about the vertical axis (rad)")

    def footprint_half(self) -> tuple[float, float]:
        """Half extents of the yaw-rotated footprint's bounding box on the desk (m)."""
        ex, ey, _ = self.extent
        c, s = abs(math.cos(self.yaw)), abs(math.sin(self.yaw))
        return (0.5 * (ex * c + ey * s), 0.5 * (ex * s + ey * c))


class PlacedObject(SceneObject):
    desk: str = Field(description="the desk the object stands on")


class Stack(_Strict):
    stack: str = Field(description="step: the object the demonstrator puts on top of another")
    onto: str = Field(description="the object it is put on")


class Put(_Strict):
    put: str = Field(description="step: the object the demonstrator puts into a pallet")
    in_: str = Field(alias="in", description="the pallet it is put into")
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class Move(_Strict):
    move: str = Field(description="step: the object the demonstrator puts down at a place of the desk")
    to: Vec2 = Field(description="the place, relative to the desk's centre (m)")


def _step_kind(raw: Any) -> str | None:
    if isinstance(raw, BaseModel):
        return type(raw).__name__
    if isinstance(raw, dict):
        for key, tag in (("stack", "Stack"), ("put", "Put"), ("move", "Move")):
            if key in raw:
                return tag
    return None


Step = Annotated[
    Union[Annotated[Stack, Tag("Stack")], Annotated[Put, Tag("Put")], Annotated[Move, Tag("Move")]],
    Discriminator(
        _step_kind,
        custom_error_type="step_kind",
        custom_error_message="a step is {stack: A, onto: B}, {put: A, in: P} or {move: A, to: [x, y]}",
    ),
]


class Demonstration(_Strict):
    desk: str = Field(description="the desk where the demonstration happens")
    objects: Annotated[list[SceneObject], Field(min_length=1)] = Field(
        description="the layout at the start of this demonstration (at least one object)")
    steps: Annotated[list[Step], Field(min_length=1)] = Field(
        description="what the demonstrating robot does, in order (at least one step); never read by the learner")


class ExpectedConcept(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    source: dict[str, str] = Field(description="properties of the objects the concept moves, e.g. {color: yellow}")
    # an "at" concept's target is {place: [x, y]}
    target: dict[str, Union[str, Vec2]] = Field(
        description="properties of what they are put on or in, or {place: [x, y]} for a place of the desk (m)")
    relation: str = Field(description='the relation: "on", "in" or "at" (quote "on": YAML 1.1 reads it as true)')

    @field_validator("relation", mode="before")
    @classmethod
    def _yaml11_on(cls, v: Any) -> Any:
        # PyYAML reads a bare `on` as True; the intent is unambiguous, so accept it.
        return "on" if v is True else v


class Expect(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    concepts: list[ExpectedConcept] = Field([], description="the concepts the learner should find, one to one")
    relations: int | None = Field(None, ge=0, description="relations of the learned kinds in the final scene (unchecked if absent)")


class RobotStart(_Strict):
    desk: str = Field(description="the desk the learning robot starts at")


class Reproduction(_Strict):
    robot: RobotStart = Field(description="where the learning robot starts")
    objects: Annotated[list[PlacedObject], Field(min_length=1)] = Field(
        description="the new scene: objects, each with the desk it stands on (at least one)")
    expect: Expect = Field(Expect(), description="for evaluation only, never read by the learner: what a passing run shows")


class Scenario(_Strict):
    name: str = Field(pattern=r"^[a-z0-9_-]+$", description="the scenario's name: lower case letters, digits, _ and -")
    description: str | None = Field(None, description="free text")
    # Optional: the concept family a generated scenario was drawn from (`knoxel generate`);
    # sweeps tabulate pass rates by it. Never read by the learner.
    family: str | None = Field(None, pattern=r"^[a-z0-9_+-]+$",
                               description="the concept family a generated scenario was drawn from")
    seed: int = Field(description="every random draw of a run (noise, jitter) derives from it; `sweep --seeds` replaces it")
    vision: Vision = Field(Vision(), description="the camera; the defaults are the paper's")
    desks: Annotated[list[Desk], Field(min_length=1)] = Field(description="the workdesks (at least one)")
    demonstrations: Annotated[list[Demonstration], Field(min_length=1)] = Field(
        description="what the demonstrating robot shows, each from its own layout (at least one)")
    reproduction: Reproduction = Field(description="the new situation the learning robot must handle")

    def desk(self, desk_id: str) -> Desk:
        return next(d for d in self.desks if d.id == desk_id)

    @model_validator(mode="after")
    def _references(self) -> "Scenario":
        _unique([d.id for d in self.desks], "desks", "desk id")
        desks = {d.id: d for d in self.desks}
        for i, demo in enumerate(self.demonstrations):
            where = f"demonstrations[{i}]"
            if demo.desk not in desks:
                raise _KeyFault(f"{where}.desk", f"unknown desk {demo.desk!r}")
            _unique([o.id for o in demo.objects], f"{where}.objects", "object id")
            _check_layout(demo.objects, {o.id: desks[demo.desk] for o in demo.objects}, f"{where}.objects")
            _check_steps(demo, desks[demo.desk], where)
        rep = self.reproduction
        if rep.robot.desk not in desks:
            raise _KeyFault("reproduction.robot.desk", f"unknown desk {rep.robot.desk!r}")
        _unique([o.id for o in rep.objects], "reproduction.objects", "object id")
        for j, o in enumerate(rep.objects):
            if o.desk not in desks:
                raise _KeyFault(f"reproduction.objects[{j}].desk", f"unknown desk {o.desk!r}")
        _check_layout(rep.objects, {o.id: desks[o.desk] for o in rep.objects}, "reproduction.objects")
        return self


class _KeyFault(ValueError):
    """A fault found by a cross-field check, carrying its own key path."""

    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path
        self.message = message


def _unique(ids: list[str], where: str, what: str) -> None:
    seen: set[str] = set()
    for k, i in enumerate(ids):
        if i in seen:
            raise _KeyFault(f"{where}[{k}].id", f"duplicate {what} {i!r}")
        seen.add(i)


def _check_layout(objects: list[SceneObject], desk_of: dict[str, Desk], where: str) -> None:
    for k, o in enumerate(objects):
        desk = desk_of[o.id]
        hx, hy = o.footprint_half()
        if abs(o.xy[0]) + hx > desk.size[0] / 2 + 1e-9 or abs(o.xy[1]) + hy > desk.size[1] / 2 + 1e-9:
            raise _KeyFault(f"{where}[{k}].xy", f"object {o.id!r} is placed off desk {desk.id!r} (size {desk.size})")
    for k, a in enumerate(objects):
        for b in objects[:k]:
            if desk_of[a.id].id != desk_of[b.id].id:
                continue
            (ax, ay), (bx, by) = a.footprint_half(), b.footprint_half()
            if (abs(a.xy[0] - b.xy[0]) < ax + bx - OVERLAP_TOLERANCE
                    and abs(a.xy[1] - b.xy[1]) < ay + by - OVERLAP_TOLERANCE):
                raise _KeyFault(f"{where}[{k}].xy", f"object {a.id!r} overlaps {b.id!r}")


def _check_steps(demo: Demonstration, desk: Desk, where: str) -> None:
    by_id = {o.id: o for o in demo.objects}
    for k, step in enumerate(demo.steps):
        path = f"{where}.steps[{k}]"
        if isinstance(step, Stack):
            names = [("stack", step.stack), ("onto", step.onto)]
        elif isinstance(step, Put):
            names = [("put", step.put), ("in", step.in_)]
        else:
            names = [("move", step.move)]
        for key, name in names:
            if name not in by_id:
                raise _KeyFault(f"{path}.{key}", f"unknown object {name!r}")
        if by_id[names[0][1]].shape == "pallet":
            raise _KeyFault(f"{path}.{names[0][0]}", f"the robot does not carry pallets ({names[0][1]!r})")
        if len(names) == 2 and names[0][1] == names[1][1]:
            raise _KeyFault(path, f"an object cannot be placed relative to itself ({names[0][1]!r})")
        if isinstance(step, Put) and by_id[step.in_].shape != "pallet":
            raise _KeyFault(f"{path}.in", f"{step.in_!r} is a {by_id[step.in_].shape}, not a pallet")
        if isinstance(step, Stack) and by_id[step.onto].shape == "pallet":
            raise _KeyFault(f"{path}.onto", f"{step.onto!r} is a pallet: use put/in")
        if isinstance(step, Move):
            hx, hy = by_id[step.move].footprint_half()
            if abs(step.to[0]) + hx > desk.size[0] / 2 or abs(step.to[1]) + hy > desk.size[1] / 2:
                raise _KeyFault(f"{path}.to", f"position {step.to} is off desk {desk.id!r}")


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    previous = None
    for part in loc:
        # pydantic's own loc parts: a step's union tag right after the step's index, and
        # validator wrappers; a user's key that happens to read "Move" elsewhere is a key
        is_tag = part in ("Stack", "Put", "Move") and isinstance(previous, int) and not isinstance(previous, bool)
        previous = part
        if is_tag or (isinstance(part, str) and part.startswith("function-after[")):
            continue
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        elif isinstance(part, str) and re.fullmatch(r"[A-Za-z0-9_-]+", part):
            out += ("." if out else "") + part
        else:  # a key the user wrote with odd characters: quoted, so the error stays one line
            out += ("." if out else "") + repr(part)
    return out or "(top level)"


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation stands for (a model, or a union's model members)."""
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    if typing.get_origin(annotation) in (Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _models(a)]
    return []


def _keys(model: type[BaseModel]) -> dict[str, Any]:
    """A model's keys as a file writes them (aliases: `class`, `in`) and their annotations."""
    return {(f.alias or name): f.annotation for name, f in model.model_fields.items()}


def _inner(annotation: Any, part: Any) -> Any:
    """The annotation one key path part (a key, a list index, a union tag) further in."""
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    if isinstance(part, int):
        args = typing.get_args(annotation)
        return args[0] if typing.get_origin(annotation) is list and args else None
    models = _models(annotation)
    tagged = [m for m in models if m.__name__ == part]
    if tagged:
        return tagged[0]
    return next((_keys(m)[part] for m in models if part in _keys(m)), None)


def known_keys(loc: tuple[Any, ...]) -> list[str]:
    """Every key a scenario may have at the mapping that key path ``loc`` leads to."""
    annotation: Any = Scenario
    for part in loc:
        annotation = _inner(annotation, part)
        if annotation is None:
            return []
    return sorted({k for m in _models(annotation) for k in _keys(m)})


def _unknown_key(loc: tuple[Any, ...]) -> str:
    """"unknown key `x`", and the closest known key at that place when one is close (difflib)."""
    key = loc[-1]
    close = difflib.get_close_matches(str(key), known_keys(loc[:-1]), n=1, cutoff=CLOSE)
    # a key with odd characters (a line break) is quoted, as in the key path: the error stays one line
    shown = key if isinstance(key, str) and re.fullmatch(r"[A-Za-z0-9_-]+", key) else repr(key)
    return f"unknown key `{shown}`" + (f"; did you mean `{close[0]}`?" if close else "")


def _first_error(err: ValidationError) -> tuple[str, str]:
    errors = err.errors()
    # A misspelt key is both an unknown key and a missing one: the unknown key names the typo.
    e = next((x for x in errors if x["type"] == "extra_forbidden"), errors[0])
    ctx_err = (e.get("ctx") or {}).get("error")
    if isinstance(ctx_err, _KeyFault):
        return ctx_err.path, ctx_err.message
    # pydantic's own loc parts (union members such as "float" or "list[float]") are not keys,
    # but a key the user wrote is: drop the union members only where the error is not about a key
    internal = e["type"] not in ("extra_forbidden", "missing")
    loc = tuple(p for p in e["loc"] if not (internal and isinstance(p, str) and ("[" in p or p in ("float", "list[float]", "int"))))
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "missing":
        msg = "required key is missing"
    elif e["type"] == "extra_forbidden":
        msg = _unknown_key(tuple(e["loc"]))
    elif e["type"] == "literal_error":
        msg = f"{e.get('input')!r} is not one of {e['ctx']['expected']}"
    return _format_loc(loc), msg


def _unexplained(errors: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The errors less each missing key that an unknown key beside it is a misspelling of."""
    typos = {(tuple(e["loc"][:-1]), m) for e in errors if e["type"] == "extra_forbidden"
             for m in difflib.get_close_matches(str(e["loc"][-1]), known_keys(tuple(e["loc"][:-1])), n=1, cutoff=CLOSE)}
    return [e for e in errors if not (e["type"] == "missing" and (tuple(e["loc"][:-1]), e["loc"][-1]) in typos)]


def _non_string_key(node: Any, path: tuple = ()) -> tuple | None:
    """The key path of the first mapping key that is not a string, if any."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        if isinstance(node, dict) and not isinstance(k, str):
            return path + (k,)
        found = _non_string_key(v, path + (k,))
        if found is not None:
            return found
    return None


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    if not isinstance(data, dict):
        raise ScenarioError(source, "(top level)", "a scenario is a YAML mapping")
    bad = _non_string_key(data)
    if bad is not None:
        raise ScenarioError(source, _format_loc(bad), f"key {bad[-1]!r} is not a string "
                            "(YAML reads unquoted yes/no/on/off as booleans: quote the key)")
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        path, msg = _first_error(err)
        unexplained = _unexplained(err.errors())
        # every unknown key is named with its suggestion: two typos are not one and "1 more"
        unknown = [e for e in unexplained if e["type"] == "extra_forbidden"]
        also = [f"{_format_loc(tuple(e['loc']))}: {_unknown_key(tuple(e['loc']))}" for e in unknown[1:]]
        more = len(unexplained) - 1 - len(also)
        msg += f" (also {'; '.join(also)})" if also else ""
        raise ScenarioError(source, path, msg + (f" (and {more} more)" if more > 0 else "")) from None


def read_yaml_file(path: Path, fault: Callable[[str, str], Exception]) -> Any:
    """The YAML data of a file; an unreadable file or a syntax error becomes ``fault(where, message)``
    (where: "(file)" or "line L, column C"), so every YAML input reports faults the same way."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise fault("(file)", getattr(e, "strerror", None) or str(e)) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "(file)"
        raise fault(where, f"YAML syntax error: {getattr(e, 'problem', None) or e}") from None


def load_scenario(path: str | Path) -> Scenario:
    path = Path(path)
    data = read_yaml_file(path, lambda where, msg: ScenarioError(str(path), where, msg))
    return parse_scenario(data, str(path))


def scenario_fingerprint(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain data (aliases as in the file), for cache keys and manifests."""
    return scenario.model_dump(mode="json", by_alias=True)

