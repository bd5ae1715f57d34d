"""The initial state from perception (paper 4.2: "the initial PDDL state depends on the robot's perception").

``perceive_state`` turns a perceived ``Scene`` into a ``WorldState``: every object with its
desk, its colour grounded from the *perceived* RGB (``knoxel.perception.colour.ground_colour``), its known
shape, class and capacity, and the initial ``on`` / ``in`` / ``at`` facts decided from the
perceived positions and known extents by the relation prototypes of ``knoxel.space.relations``.
``make_problem`` turns a state plus goal formulas into a unified-planning problem in either
form of the world model.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import unified_planning.shortcuts as ups
from unified_planning.model import Object

from knoxel.perception.colour import ground_colour
from knoxel.planning.domain import (PROPERTIES, RELATIONS, WorldModel, count_object, new_problem, reserved_names,
                                    with_supertypes)
from knoxel.space.relations import AT_CONTEXT, classify, relation_features

# A block holds one object on top; a named place holds one object (docs/design/planners.md).
BLOCK_CAPACITY = 1
PLACE_CAPACITY = 1
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")


def place_constant(xy: Sequence[float]) -> str:
    """The constant naming a desk place [x, y] (m, relative to the desk origin), in mm."""
    def mm(v: float) -> str:
        n = int(round(float(v) * 1000))
        return f"m{-n}" if n < 0 else str(n)

    return f"place_x{mm(xy[0])}_y{mm(xy[1])}"


@dataclass(frozen=True)
class Thing:
    """One planning object: a block (anything the robot can carry), a pallet or a named place."""

    name: str  # PDDL object name (the scene's object id, or <desk>_<place constant>)
    kind: str  # block | pallet | place
    desk: str
    properties: Mapping[str, str]  # property key (color, shape, instance_of, place) -> constant value
    capacity: int


@dataclass(frozen=True)
class WorldState:
    """What the planner starts from: desks, robot desk, things, and relation facts."""

    robot_desk: str
    desks: tuple[str, ...]
    things: tuple[Thing, ...]
    relations: frozenset[tuple[str, str, str]]  # (relation, source name, target name)
    places: tuple[tuple[float, float], ...] = ()

    def thing(self, name: str) -> Thing:
        return self._by_name[name]

    @property
    def _by_name(self) -> dict[str, Thing]:
        return {t.name: t for t in self.things}

    def amount(self, name: str) -> int:
        return sum(1 for _, _, y in self.relations if y == name)

    def supported(self, name: str) -> bool:
        """Rests on a block, in a pallet or at a place (not directly on the desk top)."""
        return any(x == name for _, x, _ in self.relations)

    def matches(self, thing: Thing, props: Mapping[str, str]) -> bool:
        return all(thing.properties.get(k) == v for k, v in props.items())


def _check_name(name: str, what: str) -> str:
    if not _NAME.match(name):
        raise ValueError(f"{what} {name!r} is not a valid PDDL name (a letter, then letters, digits, '_' or '-')")
    return name


def perceive_state(
    scene: pd.DataFrame,
    robot_desk: str,
    desk_origins: Mapping[str, Sequence[float]] | None = None,
    places: Iterable[Sequence[float]] = (),
) -> WorldState:
    """The initial state of a perceived scene.

    ``scene``: a ``schemas.objects.Scene`` table (positions in m, world frame).
    ``robot_desk``: the desk the robot starts at.
    ``desk_origins``: desk id -> (x, y) of its origin in the world frame (m); it lists every
    desk the robot may use. Without it the desks are those of the scene plus the robot's,
    and named places cannot be located (``places`` must then be empty).
    ``places``: [x, y] places relative to a desk origin (m) that ``at`` concepts refer to; each
    desk gets one place object per entry, holding one object.
    """
    places = tuple((float(p[0]), float(p[1])) for p in places)
    reserved = reserved_names()
    desks, origins = _desks(scene, robot_desk, desk_origins, places, reserved)
    ids = _object_ids(scene, reserved)
    things = _things(scene, ids)
    pos = scene[["x", "y", "z"]].to_numpy(float)
    ext = scene[["size_x", "size_y", "size_z"]].to_numpy(float)
    relations = _supports(things, pos, ext)
    things += _place_things(things, pos, origins, desks, places, relations)
    names_all = [t.name for t in things]
    if len(set(n.lower() for n in names_all)) != len(names_all):
        raise ValueError("a place object name collides with an object id")
    return WorldState(robot_desk=robot_desk, desks=desks, things=tuple(things),
                      relations=frozenset(relations), places=places)


def _desks(scene: pd.DataFrame, robot_desk: str, desk_origins: Mapping[str, Sequence[float]] | None,
           places: tuple, reserved: set[str]) -> tuple[tuple[str, ...], dict[str, np.ndarray]]:
    """(desk ids, desk id -> origin xy) of ``perceive_state``'s arguments, checked."""
    if desk_origins is None:
        if places:
            raise ValueError("named places need desk_origins (desk id -> origin x, y)")
        desks = tuple(dict.fromkeys([*scene["desk"].astype(str), robot_desk]))
        origins: dict[str, np.ndarray] = {}
    else:
        desks = tuple(desk_origins)
        origins = {d: np.asarray(xy, float)[:2] for d, xy in desk_origins.items()}
    for d in desks:
        _check_name(d, "desk id")
        if d.lower() in reserved:
            raise ValueError(f"desk id {d!r} is a name of the PDDL model")
    if robot_desk not in desks:
        raise ValueError(f"robot desk {robot_desk!r} is not one of the desks {list(desks)}")
    unknown = sorted(set(scene["desk"].astype(str)) - set(desks))
    if unknown:
        raise ValueError(f"scene objects stand at unknown desks {unknown}")
    return desks, origins


def _object_ids(scene: pd.DataFrame, reserved: set[str]) -> list[str]:
    """The scene's object ids, checked to be PDDL names distinct from the model's and each other."""
    ids = [_check_name(str(i), "object id") for i in scene["object_id"]]
    clash = sorted(i for i in ids if i.lower() in reserved or i.lower().startswith("count-"))
    if clash:
        raise ValueError(f"object ids {clash} are names of the PDDL model")
    if len(set(i.lower() for i in ids)) != len(ids):
        raise ValueError("object ids must be unique (PDDL names ignore case)")
    return ids


def _things(scene: pd.DataFrame, ids: list[str]) -> list[Thing]:
    """One block or pallet per scene row, its colour grounded from the perceived RGB."""
    colours = ground_colour(scene[["r", "g", "b"]].to_numpy(float)) if len(scene) else []
    things: list[Thing] = []
    for k, row in enumerate(scene.itertuples(index=False)):
        shape = str(row.shape)
        pallet = shape == "pallet"
        cap = row.capacity
        things.append(Thing(
            name=ids[k], kind="pallet" if pallet else "block", desk=str(row.desk),
            properties={"color": colours[k], "shape": shape, "instance_of": str(row.instance_of)},
            capacity=int(cap) if pallet and pd.notna(cap) else BLOCK_CAPACITY,
        ))
    return things


def _supports(things: list[Thing], pos: np.ndarray, ext: np.ndarray) -> set[tuple[str, str, str]]:
    """The support of each block: the nearest prototype member among same-desk targets, with "on"
    only for block targets and "in" only for pallets."""
    relations: set[tuple[str, str, str]] = set()
    n = len(things)
    if n <= 1:
        return relations
    is_pallet = [t.kind == "pallet" for t in things]
    si, ti = np.where(~np.eye(n, dtype=bool))
    feats = relation_features(pos[si], ext[si], pos[ti], ext[ti])
    names, dist = classify(feats)
    best: dict[int, tuple[float, str, int]] = {}
    for s, t, rel, dd in zip(si, ti, names, dist):
        if rel is None or is_pallet[s] or things[s].desk != things[t].desk:
            continue
        if (rel == "in") != is_pallet[t]:
            continue
        if s not in best or dd < best[s][0]:
            best[s] = (float(dd), rel, int(t))
    for s, (_, rel, t) in best.items():
        relations.add((rel, things[s].name, things[t].name))
    return relations


def _place_things(objects: list[Thing], pos: np.ndarray, origins: Mapping[str, np.ndarray], desks: tuple[str, ...],
                  places: tuple, relations: set[tuple[str, str, str]]) -> list[Thing]:
    """Named places, one per desk and place; a block standing on the desk top there is "at" it
    (added to ``relations``)."""
    axes = _semi_axes(AT_CONTEXT)[np.array([AT_CONTEXT.domain.dims.index(d) for d in ("dx", "dy")])]
    supported = {x for _, x, _ in relations}
    out: list[Thing] = []
    for d in desks:
        for xy in places:
            const = place_constant(xy)
            name = _check_name(f"{d}_{const}", "place")
            out.append(Thing(name=name, kind="place", desk=d, properties={"place": const}, capacity=PLACE_CAPACITY))
            for k, obj in enumerate(objects):
                if obj.kind == "pallet" or obj.desk != d or obj.name in supported:
                    continue
                rel_xy = pos[k, :2] - origins[d] - np.asarray(xy)
                if float(np.sqrt(np.sum((rel_xy / axes) ** 2))) <= 1.0:
                    relations.add(("at", obj.name, name))
                    supported.add(obj.name)
                    break
    return out


def _semi_axes(context) -> np.ndarray:
    """Semi-axes (m) of a context built by ``Context.from_semi_axes`` (weights = 1/a^2)."""
    return 1.0 / np.sqrt(np.asarray(context.weights, float))


@dataclass(frozen=True)
class Constants:
    """PDDL names of the property constants: (property key, value) -> object name."""

    names: Mapping[tuple[str, str], str] = field(default_factory=dict)

    def __call__(self, prop: str, value: str) -> str:
        return self.names[(prop, value)]


def constant_names(state: WorldState, extra: Iterable[tuple[str, str]] = ()) -> Constants:
    """Name every property constant: its value, or ``<value>_<property>`` on a name clash.

    Clashes are with object and desk names, with the model's own names (a shape ``pallet`` and
    the type ``pallet``), and between properties (a class named like a colour); PDDL names
    ignore case, so the comparison does too.
    """
    pairs: dict[tuple[str, str], None] = {}
    for t in state.things:
        for k, v in t.properties.items():
            pairs[(k, v)] = None
    for kv in extra:
        pairs[kv] = None
    taken = {n.lower() for n in [*(t.name for t in state.things), *state.desks]} | reserved_names()
    by_value: dict[str, set[str]] = {}
    for k, v in pairs:
        by_value.setdefault(v.lower(), set()).add(k)
    names: dict[tuple[str, str], str] = {}
    for k, v in pairs:
        clash = v.lower() in taken or len(by_value[v.lower()]) > 1 or not _NAME.match(v)
        name = f"{v}_{k}" if clash else v
        if not _NAME.match(name):
            name = "c_" + re.sub(r"[^A-Za-z0-9_-]", "_", name)
        names[(k, v)] = name
    return Constants(names)


@dataclass
class ProblemObjects:
    """The UP objects of one problem, by PDDL name, for building goal formulas."""

    model: WorldModel
    objects: dict[str, Object]
    constants: Constants

    def obj(self, name: str) -> Object:
        return self.objects[name]

    def const(self, prop: str, value: str) -> Object:
        return self.objects[self.constants(prop, value)]


def object_types(model: WorldModel, state: WorldState, constants: Constants) -> set[str]:
    """The types that ``make_problem`` gives objects, with their supertypes."""
    names = {"desk"} | {t.kind for t in state.things} | {PROPERTIES[prop][1] for prop, _ in constants.names}
    return with_supertypes(model, names | (set() if model.numeric else {"count"}))


def make_problem(model: WorldModel, state: WorldState, constants: Constants, name: str = "knoxel",
                 actions: Iterable[str] | None = None, relations: Iterable[str] = ()) -> tuple[ups.Problem, ProblemObjects]:
    """A UP problem with the state's objects and initial facts (goals are added by the caller).

    ``actions``: the names of the actions to include (default: all of the model's). Only the
    fluents and actions over types that have objects are included (``new_problem``), and the
    fluents of ``relations``, the relations of the goals to come: a goal over a relation whose
    target type has no object (an ``in`` concept in a scene without pallets) still names its
    fluent and type, although no planner will plan it.
    """
    F, T = model.fluents, model.types
    types = object_types(model, state, constants) | with_supertypes(model, {k for r in relations for k in RELATIONS[r]})
    problem = new_problem(model, name, actions, types)
    objs: dict[str, Object] = {}

    def add(obj_name: str, type_name: str) -> Object:
        o = ups.Object(obj_name, T[type_name])
        problem.add_object(o)
        objs[obj_name] = o
        return o

    for d in state.desks:
        add(d, "desk")
    for t in state.things:
        add(t.name, t.kind)
    for (prop, value), cname in sorted(constants.names.items(), key=lambda kv: kv[1]):
        add(cname, PROPERTIES[prop][1])
    levels = 0
    if not model.numeric:
        levels = max([t.capacity for t in state.things] + [state.amount(t.name) for t in state.things] + [1])
        for i in range(levels + 1):
            add(count_object(i), "count")
        for i in range(levels):
            problem.set_initial_value(F["succ"](objs[count_object(i)], objs[count_object(i + 1)]), True)

    problem.set_initial_value(F["robot-at"](objs[state.robot_desk]), True)
    problem.set_initial_value(F["hand-empty"](), True)
    for t in state.things:
        o = objs[t.name]
        problem.set_initial_value(F["at-desk"](o, objs[t.desk]), True)
        for prop, value in t.properties.items():
            problem.set_initial_value(F[PROPERTIES[prop][0]](o, objs[constants(prop, value)]), True)
        amount = state.amount(t.name)
        if model.numeric:
            problem.set_initial_value(F["capacity"](o), t.capacity)
            problem.set_initial_value(F["amount"](o), amount)
        else:
            problem.set_initial_value(F["capacity-is"](o, objs[count_object(t.capacity)]), True)
            problem.set_initial_value(F["amount-is"](o, objs[count_object(amount)]), True)
            for i in range(1, t.capacity + 1):
                problem.set_initial_value(F["within"](o, objs[count_object(i)]), True)
        if t.kind == "block":
            in_pallet = any(r == "in" and x == t.name for r, x, _ in state.relations)
            if amount == 0 and not in_pallet:
                problem.set_initial_value(F["clear"](o), True)
            if not state.supported(t.name):
                problem.set_initial_value(F["on-desk"](o), True)
    for rel, x, y in sorted(state.relations):
        problem.set_initial_value(F[rel](objs[x], objs[y]), True)
    return problem, ProblemObjects(model, objs, constants)
