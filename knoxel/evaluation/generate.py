"""Scenario suites drawn at random from concept families (``knoxel generate``).

Each family is a way of demonstrating concepts (stack by colour, sort into pallets by shape,
towers, places, ...). A file is drawn deterministically from ``(seed, index)``: objects,
colours (jittered around a focal colour and grounded to check they keep its name), shapes,
layouts, how many desks (1 to 4), the camera's sigma and fps. Its ``expect`` block says what
the paper's method must learn, and ``check_scenario`` verifies that before the file is
written (a draw that fails is redrawn; the checks are pure functions of the scenario):

- the file follows the contract (``knoxel.scenario.parse_scenario``);
- every step is reachable and every position free: a stacked or moved object has nothing
  on it, a stack target has a free top, a pallet has room, a put-down spot overlaps nothing
  and lies inside the robot's working area of the desk;
- each expected concept has at least ``LearnParams.min_events`` key events, its properties
  are constant over them, and every *source* property outside the concept differs between
  every two of its key events (a shared one would be learned too: the judging rule wants the
  source exactly), while a target property outside it is constant (learned too, allowed by
  the judging rule's inclusion) or differs between every two events;
- no accidental regularity forms another cluster: each key event belongs to one concept at
  most; the events of no concept are put-downs at desk spots at least ``SPOT_SEPARATION``
  apart (and from every expected place), and at most one such event per relation stacks or
  puts into something;
- the new scene can be done: every concept has a source there, no object is the source of
  two concepts, stack targets are at least as many as their sources, a place is free on every
  desk and no desk holds two sources of one place concept. Whether the pallets' capacity
  is exceeded (formula 4) or not (formula 3) is the family's choice and is checked.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import yaml

from knoxel.perception.colour import ground_colour
from knoxel.learn.params import LearnParams
from knoxel.scenario import parse_scenario

COLOURS = {  # an rgb of each focal colour; drawn with jitter and grounded again
    "red": (0.85, 0.10, 0.10), "yellow": (0.95, 0.85, 0.10), "green": (0.10, 0.70, 0.20),
    "blue": (0.10, 0.20, 0.85), "white": (0.92, 0.92, 0.90), "grey": (0.50, 0.50, 0.52),
    "black": (0.12, 0.12, 0.14),
}
SHAPES = ("cube", "cylinder", "prism")
BLOCK_CLASSES = ("bolt", "nut", "gear", "washer", "spacer", "bracket")
PALLET_CLASSES = ("parts_tray", "parts_bin", "crate", "tote")
BLOCK_SIZE = 0.05
PALLET_SIZE = (0.30, 0.22, 0.05)
RGB_JITTER = 0.04
# The robot's working area of a desk (m from its centre): objects and spots stay inside.
WORK_X, WORK_Y = 0.36, 0.27
MARGIN = 0.03  # free space between footprints
SPOT_SEPARATION = 0.10  # unrelated put-downs this far apart never form an ``at`` cluster
DESK_XY = ((0.0, 0.0), (2.5, 0.0), (0.0, 2.5), (2.5, 2.5))
PLACE_TOLERANCE = 0.01  # the judging rule's tolerance on a place (docs/scenarios.md)


class GenerationError(ValueError):
    """A family could not be drawn so that its checks hold."""


# ---------------------------------------------------------------------------- drawing helpers

class _Draw:
    """One scenario being drawn: the random generator and fresh ids."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.n = itertools.count(1)

    def pick(self, seq: Iterable, k: int | None = None, exclude: Iterable = ()):
        pool = [x for x in seq if x not in set(exclude)]
        if k is None:
            return pool[int(self.rng.integers(len(pool)))]
        if k > len(pool):
            raise GenerationError(f"cannot pick {k} distinct of {pool}")
        return [pool[i] for i in self.rng.permutation(len(pool))[:k]]

    def rgb(self, colour: str) -> list[float]:
        for _ in range(50):
            rgb = np.clip(np.asarray(COLOURS[colour]) + self.rng.uniform(-RGB_JITTER, RGB_JITTER, 3), 0, 1)
            if ground_colour(rgb) == [colour]:
                return [round(float(v), 3) for v in rgb]
        raise GenerationError(f"no jittered rgb grounds to {colour}")

    def block(self, colour: str, shape: str, cls: str | None = None, tag: str = "") -> dict:
        o = {"id": f"{tag or colour}_{shape}_{next(self.n)}", "shape": shape, "size": BLOCK_SIZE, "rgb": self.rgb(colour)}
        if cls:
            o["class"] = cls
        return o

    def pallet(self, colour: str, capacity: int, cls: str | None) -> dict:
        o = {"id": f"{colour}_pallet_{next(self.n)}", "shape": "pallet", "size": list(PALLET_SIZE),
             "rgb": self.rgb(colour), "capacity": capacity}
        if cls:
            o["class"] = cls
        return o

    def layout(self, objects: list[dict], fixed: dict[str, tuple[float, float]] | None = None) -> None:
        """Give every object an ``xy`` on its desk (pallets first), free of the others."""
        fixed = fixed or {}
        placed: dict[str, list[tuple[tuple[float, float], tuple[float, float]]]] = {}
        order = sorted(objects, key=lambda o: (o["id"] not in fixed, o["shape"] != "pallet"))
        for o in order:
            desk = o.get("desk", "_")
            half = _half(o)
            taken = placed.setdefault(desk, [])
            if o["id"] in fixed:
                xy = fixed[o["id"]]
            else:
                xy = self.spot(half, taken)
            o["xy"] = [round(float(xy[0]), 3), round(float(xy[1]), 3)]
            taken.append((tuple(o["xy"]), half))

    def spot(self, half: tuple[float, float], taken, away_from: Iterable[tuple[float, float]] = ()) -> tuple[float, float]:
        away = list(away_from)
        for _ in range(400):
            xy = (self.rng.uniform(-WORK_X + half[0], WORK_X - half[0]), self.rng.uniform(-WORK_Y + half[1], WORK_Y - half[1]))
            if all(not _overlap(xy, half, t, th) for t, th in taken) and \
                    all(math.dist(xy, a) >= SPOT_SEPARATION for a in away):
                return (round(xy[0], 3), round(xy[1], 3))
        raise GenerationError("no free spot on the desk")


def _half(o: dict) -> tuple[float, float]:
    if o["shape"] == "pallet":
        return (o["size"][0] / 2, o["size"][1] / 2)
    s = float(o["size"])
    return (s / 2, s * math.sqrt(3) / 4) if o["shape"] == "prism" else (s / 2, s / 2)


def _overlap(a, ha, b, hb) -> bool:
    return abs(a[0] - b[0]) < ha[0] + hb[0] + MARGIN and abs(a[1] - b[1]) < ha[1] + hb[1] + MARGIN


# ---------------------------------------------------------------------------- families

@dataclass
class Drawn:
    """What a family draws: demonstrations, the new scene, the expected concepts, and words."""

    demos: list[dict]
    objects: list[dict]  # the reproduction's objects, each with a desk
    concepts: list[dict]
    note: str
    fixed: dict | None = None  # object id -> xy decided by the family (the same spot in every demo)


def _extra_blocks(d: _Draw, n: int, colours: Iterable[str], shapes: Iterable[str] = SHAPES) -> list[dict]:
    """Unmoved distractors: blocks that take part in no step."""
    return [d.block(d.pick(list(colours)), d.pick(list(shapes)), tag="other") for _ in range(n)]


def _stack(d: _Draw, by: str) -> Drawn:
    """Two demonstrations, each stacking one source on one target; the concept is ``by``."""
    if by == "color":
        cs, ct = d.pick(COLOURS, 2)
        src_shapes = d.pick(SHAPES, 2)
        tgt_shapes = [d.pick(SHAPES) for _ in range(2)]
        srcs = [d.block(cs, s) for s in src_shapes]
        tgts = [d.block(ct, s) for s in tgt_shapes]
        concept = {"source": {"color": cs}, "target": {"color": ct}, "relation": "on"}
        make_src = lambda: d.block(cs, d.pick(SHAPES))  # noqa: E731
        make_tgt = lambda: d.block(ct, d.pick(SHAPES))  # noqa: E731
        others = [c for c in COLOURS if c not in (cs, ct)]
    elif by == "shape":
        ss, st = d.pick(SHAPES, 2)
        srcs = [d.block(c, ss) for c in d.pick(COLOURS, 2)]
        tgts = [d.block(d.pick(COLOURS), st) for _ in range(2)]
        concept = {"source": {"shape": ss}, "target": {"shape": st}, "relation": "on"}
        make_src = lambda: d.block(d.pick(COLOURS), ss)  # noqa: E731
        make_tgt = lambda: d.block(d.pick(COLOURS), st)  # noqa: E731
        others = list(COLOURS)
    else:
        ks, kt = d.pick(BLOCK_CLASSES, 2)
        colours, shapes = d.pick(COLOURS, 2), d.pick(SHAPES, 2)
        srcs = [d.block(c, s, ks, tag=ks) for c, s in zip(colours, shapes)]
        tgts = [d.block(d.pick(COLOURS), d.pick(SHAPES), kt, tag=kt) for _ in range(2)]
        concept = {"source": {"instance_of": ks}, "target": {"instance_of": kt}, "relation": "on"}
        make_src = lambda: d.block(d.pick(COLOURS), d.pick(SHAPES), ks, tag=ks)  # noqa: E731
        make_tgt = lambda: d.block(d.pick(COLOURS), d.pick(SHAPES), kt, tag=kt)  # noqa: E731
        others = list(COLOURS)
    demos = []
    for s, t in zip(srcs, tgts):
        objs = [s, t] + _extra_blocks(d, int(d.rng.integers(0, 2)), others)
        demos.append({"objects": objs, "steps": [{"stack": s["id"], "onto": t["id"]}]})
    n = int(d.rng.integers(1, 3))
    rep = [make_src() for _ in range(n)] + [make_tgt() for _ in range(n)] + _extra_blocks(d, int(d.rng.integers(0, 2)), others)
    return Drawn(demos, rep, [concept], f"stack by {by}")


def _tower(d: _Draw, levels: int | None = None) -> Drawn:
    """A tower of 3 to 5 levels by colour; each layer's colour on the one below is a concept."""
    levels = levels or int(d.rng.integers(3, 6))
    colours = d.pick(COLOURS, levels)
    shapes1 = [d.pick(SHAPES) for _ in range(levels)]
    shapes2 = [d.pick(SHAPES, exclude=[s]) for s in shapes1]
    same_spot = bool(d.rng.random() < 0.5)  # both towers at one desk spot (the paper's 4.8 example)
    demos, fixed = [], {}
    for shapes in (shapes1, shapes2):
        objs = [d.block(c, s) for c, s in zip(colours, shapes)]
        steps = [{"stack": objs[i + 1]["id"], "onto": objs[i]["id"]} for i in range(levels - 1)]
        demos.append({"objects": objs, "steps": steps})
    if same_spot:
        xy = (round(float(d.rng.uniform(-0.2, 0.2)), 3), round(float(d.rng.uniform(-0.15, 0.15)), 3))
        fixed = {demo["objects"][0]["id"]: xy for demo in demos}
    concepts = [{"source": {"color": colours[i + 1]}, "target": {"color": colours[i]}, "relation": "on"}
                for i in range(levels - 1)]
    rep = [d.block(c, d.pick(SHAPES)) for c in colours]
    drawn = Drawn(demos, rep, concepts, f"tower of {levels}" + (", both at one desk spot" if same_spot else ""))
    drawn.fixed = fixed
    return drawn


def _sort_concept(d: _Draw, by: str, pallet_colour: str, exclude_colours=(), exclude_shapes=(), n_events: int = 2,
                  key=None):
    """Sources of one sort concept (one per event) and the concept's source constraint."""
    if by == "color":
        c = key or d.pick(COLOURS, exclude=[pallet_colour, *exclude_colours])
        srcs = [d.block(c, s) for s in d.pick([s for s in SHAPES if s not in exclude_shapes], n_events)]
        return srcs, {"color": c}, lambda: d.block(c, d.pick([s for s in SHAPES if s not in exclude_shapes]))
    if by == "shape":
        s = key or d.pick(SHAPES, exclude=exclude_shapes)
        srcs = [d.block(c, s) for c in d.pick(COLOURS, n_events, exclude=exclude_colours)]
        return srcs, {"shape": s}, lambda: d.block(d.pick(COLOURS, exclude=exclude_colours), s)
    k = key or d.pick(BLOCK_CLASSES)
    cs = d.pick(COLOURS, n_events, exclude=exclude_colours)
    ss = d.pick([s for s in SHAPES if s not in exclude_shapes], n_events)
    srcs = [d.block(c, s, k, tag=k) for c, s in zip(cs, ss)]
    return srcs, {"instance_of": k}, lambda: d.block(d.pick(COLOURS, exclude=exclude_colours), d.pick(SHAPES), k, tag=k)


def _sort(d: _Draw, by: str, over: bool | None = None) -> Drawn:
    """Sources into one pallet; the new scene has more sources than room (F4) or not (F3)."""
    over = bool(d.rng.random() < 0.5) if over is None else over
    pc = d.pick(COLOURS)
    cls = d.pick(PALLET_CLASSES) if d.rng.random() < 0.5 else None  # without a class: named by colour
    srcs, source, make_src = _sort_concept(d, by, pc)
    target = {"instance_of": cls} if cls else {"color": pc}
    others = [c for c in COLOURS if source.get("color") != c]
    demos = []
    for s in srcs:
        p = d.pallet(pc, 4, cls)
        demos.append({"objects": [p, s] + _extra_blocks(d, int(d.rng.integers(0, 2)), others,
                                                        [x for x in SHAPES if source.get("shape") != x]),
                      "steps": [{"put": s["id"], "in": p["id"]}]})
    cap = int(d.rng.integers(1, 3))
    n_src = cap + 1 if over else cap
    rep = [d.pallet(pc, cap, cls)] + [make_src() for _ in range(n_src)]
    concept = {"source": source, "target": target, "relation": "in"}
    return Drawn(demos, rep, [concept], f"sort by {by} into a {'classed' if cls else pc} pallet, "
                                        f"{n_src} sources for {cap} places ({'F4' if over else 'F3'})")


def _multi(d: _Draw, n_sort: int, stack: bool) -> Drawn:
    """``n_sort`` sort concepts (one pallet class each) and optionally a stack concept, in the
    same two demonstrations. Sort sources by colour when stacking (stack sources by shape) so
    that no object is the source of two concepts; by shape otherwise (the paper's 5.2)."""
    sort_by = "color" if stack else d.pick(["shape", "color"])
    pallet_colours = d.pick(COLOURS, n_sort)
    classes = d.pick(PALLET_CLASSES, n_sort)
    stack_shape = d.pick(SHAPES) if stack else None
    used_colours: list[str] = []
    used_shapes: list[str] = []
    sorts = []
    for pc, cls in zip(pallet_colours, classes):
        ex_c = list(pallet_colours) + used_colours
        srcs, source, make_src = _sort_concept(d, sort_by, pc, exclude_colours=ex_c if sort_by == "color" else (),
                                               exclude_shapes=[stack_shape] if stack_shape else used_shapes)
        used_colours += [source["color"]] if "color" in source else []
        used_shapes += [source["shape"]] if "shape" in source else []
        sorts.append((pc, cls, srcs, source, make_src))
    concepts = [{"source": s, "target": {"instance_of": cls}, "relation": "in"} for _, cls, _, s, _ in sorts]
    stack_srcs = stack_tgts = None
    if stack:
        st = d.pick(SHAPES)
        free_colours = [c for c in COLOURS if c not in used_colours]
        stack_srcs = [d.block(c, stack_shape) for c in d.pick(free_colours, 2)]
        stack_tgts = [d.block(d.pick(free_colours), st) for _ in range(2)]
        concepts.append({"source": {"shape": stack_shape}, "target": {"shape": st}, "relation": "on"})
    demos = []
    for e in range(2):
        objs, steps = [], []
        for pc, cls, srcs, _, _ in sorts:
            p = d.pallet(pc, 4, cls)
            objs += [p, srcs[e]]
            steps.append({"put": srcs[e]["id"], "in": p["id"]})
        if stack:
            objs += [stack_srcs[e], stack_tgts[e]]
            steps.insert(int(d.rng.integers(0, len(steps) + 1)), {"stack": stack_srcs[e]["id"], "onto": stack_tgts[e]["id"]})
        demos.append({"objects": objs, "steps": steps})
    rep = []
    for pc, cls, _, _, make_src in sorts:
        cap = int(d.rng.integers(1, 3))
        rep += [d.pallet(pc, cap, cls)] + [make_src() for _ in range(cap)]
    if stack:
        rep += [d.block(d.pick(free_colours), stack_shape), d.block(d.pick(free_colours), st)]
    what = f"{n_sort} sort concept(s) by {sort_by}" + (" and a stack concept by shape" if stack else "")
    return Drawn(demos, rep, concepts, what)


def _place(d: _Draw, by: str | None = None) -> Drawn:
    """Sources put down at one desk spot with nothing under them (an ``at`` concept)."""
    by = by or d.pick(["color", "shape"])
    place = (round(float(d.rng.uniform(-0.25, 0.25)), 2), round(float(d.rng.uniform(-0.18, 0.18)), 2))
    if by == "color":
        c = d.pick(COLOURS)
        srcs = [d.block(c, s) for s in d.pick(SHAPES, 2)]
        source, make_src = {"color": c}, (lambda: d.block(c, d.pick(SHAPES)))
        others = [x for x in COLOURS if x != c]
        other_shapes = SHAPES
    else:
        s = d.pick(SHAPES)
        srcs = [d.block(c, s) for c in d.pick(COLOURS, 2)]
        source, make_src = {"shape": s}, (lambda: d.block(d.pick(COLOURS), s))
        others, other_shapes = list(COLOURS), [x for x in SHAPES if x != s]
    demos = [{"objects": [s] + _extra_blocks(d, int(d.rng.integers(1, 3)), others, other_shapes),
              "steps": [{"move": s["id"], "to": list(place)}], "_keep_free": [place]} for s in srcs]
    rep = [make_src()] + _extra_blocks(d, int(d.rng.integers(0, 2)), others, other_shapes)
    concept = {"source": source, "target": {"place": list(place)}, "relation": "at"}
    return Drawn(demos, rep, [concept], f"put at a desk place, by {by}")


def _distractor(d: _Draw) -> Drawn:
    """A stack or sort concept while a distractor is moved to an unrelated spot in each demo."""
    base = _sort(d, d.pick(["color", "shape"])) if d.rng.random() < 0.5 else _stack(d, "color")
    src = base.concepts[0]["source"]
    colours = [c for c in COLOURS if src.get("color") != c]
    shapes = [s for s in SHAPES if src.get("shape") != s]
    for demo in base.demos:
        x = d.block(d.pick(colours), d.pick(shapes), tag="distractor")
        demo["objects"].append(x)
        demo["steps"].insert(int(d.rng.integers(0, len(demo["steps"]) + 1)), {"move": x["id"], "to": None})
    base.note += ", a distractor moved to unrelated spots"
    return base


FAMILIES: dict[str, Callable[[_Draw], Drawn]] = {
    "stack_colour": lambda d: _stack(d, "color"),
    "stack_shape": lambda d: _stack(d, "shape"),
    "stack_class": lambda d: _stack(d, "class"),
    "tower": _tower,
    "sort_colour": lambda d: _sort(d, "color"),
    "sort_shape": lambda d: _sort(d, "shape"),
    "sort_class": lambda d: _sort(d, "class"),
    "two_concepts": lambda d: _multi(d, 2, stack=False),
    "three_concepts": lambda d: _multi(d, 2, stack=True),
    "stack_and_sort": lambda d: _multi(d, 1, stack=True),
    "place": _place,
    "distractor": _distractor,
}


# ---------------------------------------------------------------------------- assembling a file

def _assemble(d: _Draw, family: str, name: str, drawn: Drawn) -> dict:
    n_desks = int(d.rng.integers(1, 5))
    desks = [{"id": f"desk{i + 1}", "xy": list(DESK_XY[i])} for i in range(n_desks)]
    demo_desk = desks[int(d.rng.integers(n_desks))]["id"]
    fixed = drawn.fixed or {}
    demos = []
    for demo in drawn.demos:
        objs = demo["objects"]
        d.layout(objs, fixed)
        taken = [(tuple(o["xy"]), _half(o)) for o in objs]
        keep_free = demo.pop("_keep_free", [])
        for xy in keep_free:  # an expected place must be free in the demonstration
            for o in objs:
                if _overlap(xy, (BLOCK_SIZE / 2, BLOCK_SIZE / 2), tuple(o["xy"]), _half(o)):
                    raise GenerationError("an object stands on the place")
        for step in demo["steps"]:
            if "move" in step and step["to"] is None:  # a distractor: a spot away from everything
                mover = next(o for o in objs if o["id"] == step["move"])
                spot = d.spot(_half(mover), taken, away_from=[tuple(o["xy"]) for o in objs] + keep_free)
                step["to"] = list(spot)
                taken.append((spot, _half(mover)))
        demos.append({"desk": demo_desk, "objects": objs, "steps": demo["steps"]})
    for o in drawn.objects:
        o["desk"] = desks[int(d.rng.integers(n_desks))]["id"]
    if any(c["relation"] == "at" for c in drawn.concepts):  # one place per desk: a source per desk at most
        srcs = [o for o in drawn.objects if _matches(_props(o), drawn.concepts[0]["source"])]
        for i, o in enumerate(srcs):
            o["desk"] = desks[i % n_desks]["id"]
    d.layout(drawn.objects)
    fps = float(d.pick([15.0, 20.0, 30.0]))
    sigma = round(float(d.rng.uniform(0.001, 0.008)), 4)
    return {
        "name": name, "family": family,
        "description": f"Generated ({family}): {drawn.note}; {n_desks} desk(s), camera sigma {sigma} m at {fps:g} fps.",
        "seed": int(d.rng.integers(1, 10_000)),
        "vision": {"fps": fps, "sigma": sigma},
        "desks": desks,
        "demonstrations": demos,
        "reproduction": {"robot": {"desk": desks[int(d.rng.integers(n_desks))]["id"]}, "objects": drawn.objects,
                         "expect": {"concepts": drawn.concepts}},
    }


def draw_scenario(family: str, seed: int, index: int, tries: int = 50) -> dict:
    """One scenario of ``family`` as a dict (the YAML's content), checked; deterministic."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (one of {', '.join(FAMILIES)})")
    name = f"{family.replace('_', '-')}-{seed}-{index:03d}"
    problems: list[str] = []
    for attempt in range(tries):
        d = _Draw(np.random.default_rng([seed, index, attempt]))
        try:
            doc = _assemble(d, family, name, FAMILIES[family](d))
        except GenerationError as e:
            problems = [str(e)]
            continue
        problems = check_scenario(doc)
        if not problems:
            return doc
    raise GenerationError(f"{family}: no valid draw in {tries} tries (last: {'; '.join(problems)})")


def generate_suite(families: list[str], count: int, seed: int) -> list[dict]:
    """``count`` scenarios, cycling through ``families`` in the given order."""
    if count < 1:
        raise ValueError("count must be at least 1")
    unknown = [f for f in families if f not in FAMILIES]
    if unknown or not families:
        raise ValueError(f"unknown families {unknown} (choose from {', '.join(FAMILIES)})")
    return [draw_scenario(families[i % len(families)], seed, i) for i in range(count)]


def dump(doc: dict) -> str:
    """The YAML text of a scenario (``"on"`` quoted, as the contract asks)."""
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=140)


def write_suite(docs: list[dict], out: Path, header: str = "") -> list[Path]:
    """Each scenario as ``out/<name>.yaml``, ``header`` (comment lines) on top."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for doc in docs:
        p = out / f"{doc['name']}.yaml"
        p.write_text(header + dump(doc), encoding="utf-8")
        paths.append(p)
    return paths


# ---------------------------------------------------------------------------- the checks

def _props(o: dict) -> dict[str, str]:
    """The properties the learner will see: the grounded colour, the shape, the class."""
    return {"color": ground_colour(np.asarray(o["rgb"], float))[0], "shape": o["shape"],
            "instance_of": o.get("class") or o["id"]}


def _matches(props: dict, want: dict) -> bool:
    return all(props.get(k) == v for k, v in want.items())


@dataclass(frozen=True)
class Event:
    demo: int
    step: int
    relation: str  # on | in | at
    source: dict
    target: dict  # the target's properties, or {"place": [x, y]}


def _inside(xy, half) -> bool:
    return abs(xy[0]) + half[0] <= WORK_X + 1e-9 and abs(xy[1]) + half[1] <= WORK_Y + 1e-9


def demo_events(demo: dict, where: str) -> tuple[list[Event], list[str]]:
    """The key events of a demonstration and the problems of its steps (reachability, free spots)."""
    objs = {o["id"]: o for o in demo["objects"]}
    under: dict[str, str | None] = {i: None for i in objs}  # what an object rests on or in (None: the desk)
    xy = {i: tuple(o["xy"]) for i, o in objs.items()}
    problems, events = [], []
    for i, o in objs.items():
        if not _inside(xy[i], _half(o)):
            problems.append(f"{where}: {i} stands outside the working area")

    def on_top(i):
        return [k for k, v in under.items() if v == i]

    for k, step in enumerate(demo["steps"]):
        at = f"{where}.steps[{k}]"
        src = step.get("stack") or step.get("put") or step.get("move")
        if on_top(src):
            problems.append(f"{at}: {src} has {on_top(src)} on it")
        if "stack" in step:
            tgt = step["onto"]
            if on_top(tgt):
                problems.append(f"{at}: the top of {tgt} is taken")
            under[src] = tgt
            events.append(Event(0, k, "on", _props(objs[src]), _props(objs[tgt])))
        elif "put" in step:
            tgt = step["in"]
            if len(on_top(tgt)) >= int(objs[tgt]["capacity"]):
                problems.append(f"{at}: {tgt} is full")
            under[src] = tgt
            events.append(Event(0, k, "in", _props(objs[src]), _props(objs[tgt])))
        else:
            to = tuple(step["to"])
            half = _half(objs[src])
            if not _inside(to, half):
                problems.append(f"{at}: {to} is outside the working area")
            for j, o in objs.items():
                if j != src and under[j] is None and _overlap(to, half, xy[j], _half(o)):
                    problems.append(f"{at}: {to} is not free ({j} stands there)")
            under[src], xy[src] = None, to
            events.append(Event(0, k, "at", _props(objs[src]), {"place": list(to)}))
    return events, problems


def _event_matches(e: Event, c: dict) -> bool:
    if e.relation != c["relation"] or not _matches(e.source, c["source"]):
        return False
    if c["relation"] == "at":
        return all(abs(a - b) <= PLACE_TOLERANCE for a, b in zip(e.target["place"], c["target"]["place"]))
    return _matches(e.target, c["target"])


def check_scenario(doc: dict, min_events: int | None = None) -> list[str]:
    """Every reason this scenario's ``expect`` is not what the method must find (empty: fine)."""
    min_events = LearnParams().min_events if min_events is None else min_events
    try:
        parse_scenario(yaml.safe_load(dump(doc)), doc.get("name", "<generated>"))
    except Exception as e:  # noqa: BLE001 - the contract's own message
        return [f"contract: {e}"]
    problems: list[str] = []
    events: list[Event] = []
    for i, demo in enumerate(doc["demonstrations"]):
        evs, probs = demo_events(demo, f"demonstrations[{i}]")
        events += [Event(i, e.step, e.relation, e.source, e.target) for e in evs]
        problems += probs
    concepts = doc["reproduction"]["expect"]["concepts"]
    learned_targets = []
    owner: dict[tuple[int, int], list[int]] = {}
    for ci, c in enumerate(concepts):
        evs = [e for e in events if _event_matches(e, c)]
        for e in evs:
            owner.setdefault((e.demo, e.step), []).append(ci)
        if len({(e.demo, e.step) for e in evs}) < min_events:
            problems.append(f"concept {ci}: {len(evs)} key event(s), needs {min_events}")
            learned_targets.append(dict(c["target"]))
            continue
        for p in ("color", "shape", "instance_of"):
            if p in c["source"]:
                continue
            values = [e.source[p] for e in evs]
            if len(set(values)) != len(values):
                problems.append(f"concept {ci}: source {p} {values} repeats between key events: it would be learned")
        target = dict(c["target"])
        if c["relation"] != "at":
            for p in ("color", "shape", "instance_of"):
                if p in c["target"]:
                    continue
                values = [e.target[p] for e in evs]
                if len(set(values)) == 1:
                    target[p] = values[0]  # constant: learned too, and allowed by inclusion
                elif len(set(values)) != len(values):
                    problems.append(f"concept {ci}: target {p} {values} is neither constant nor different everywhere")
        learned_targets.append(target)
    for key, cs in owner.items():
        if len(cs) > 1:
            problems.append(f"demonstrations[{key[0]}].steps[{key[1]}] is a key event of concepts {cs}")
    loose = [e for e in events if (e.demo, e.step) not in owner]
    for rel in ("on", "in"):
        if sum(e.relation == rel for e in loose) > 1:
            problems.append(f"several '{rel}' key events belong to no concept: they could form one")
    spots = [tuple(e.target["place"]) for e in loose if e.relation == "at"]
    places = [tuple(c["target"]["place"]) for c in concepts if c["relation"] == "at"]
    for a, b in itertools.combinations(spots, 2):
        if math.dist(a, b) < SPOT_SEPARATION:
            problems.append(f"unrelated put-downs at {a} and {b} are closer than {SPOT_SEPARATION} m")
    for a in spots:
        if any(math.dist(a, p) < SPOT_SEPARATION for p in places):
            problems.append(f"an unrelated put-down at {a} is near an expected place")
    problems += _check_reproduction(doc, concepts, learned_targets)
    return problems


def _check_reproduction(doc: dict, concepts: list[dict], targets: list[dict]) -> list[str]:
    rep = doc["reproduction"]["objects"]
    problems = []
    props = {o["id"]: _props(o) for o in rep}
    for o in rep:
        if not _inside(o["xy"], _half(o)):
            problems.append(f"reproduction: {o['id']} stands outside the working area")
    blocks = [o for o in rep if o["shape"] != "pallet"]
    for o in blocks:
        n = sum(_matches(props[o["id"]], c["source"]) for c in concepts)
        if n > 1:
            problems.append(f"reproduction: {o['id']} is the source of {n} concepts")
    desks = [d["id"] for d in doc["desks"]]
    for ci, (c, t) in enumerate(zip(concepts, targets)):
        srcs = [o for o in blocks if _matches(props[o["id"]], c["source"])]
        if not srcs:
            problems.append(f"reproduction: concept {ci} has no source")
        if c["relation"] == "on":
            tgts = [o for o in blocks if _matches(props[o["id"]], t) and o not in srcs]
            if len(tgts) < len(srcs):
                problems.append(f"reproduction: concept {ci} has {len(srcs)} sources for {len(tgts)} targets")
        elif c["relation"] == "in":
            if not [o for o in rep if o["shape"] == "pallet" and _matches(props[o["id"]], t)]:
                problems.append(f"reproduction: concept {ci} has no pallet")
        else:
            place = tuple(c["target"]["place"])
            for desk in desks:
                on_desk = [o for o in rep if o["desk"] == desk]
                if sum(o in srcs for o in on_desk) > 1:
                    problems.append(f"reproduction: {desk} holds two sources of the place concept {ci}")
                for o in on_desk:
                    if o not in srcs and _overlap(place, (BLOCK_SIZE / 2, BLOCK_SIZE / 2), tuple(o["xy"]), _half(o)):
                        problems.append(f"reproduction: the place {place} of {desk} is taken by {o['id']}")
    return problems


def formulas(doc: dict) -> dict[int, str]:
    """Which formula each expected concept takes in the new scene (F3 when the sources fit)."""
    rep = doc["reproduction"]["objects"]
    out = {}
    for ci, c in enumerate(doc["reproduction"]["expect"]["concepts"]):
        srcs = [o for o in rep if o["shape"] != "pallet" and _matches(_props(o), c["source"])]
        if c["relation"] == "in":
            cap = sum(int(o["capacity"]) for o in rep if o["shape"] == "pallet" and _matches(_props(o), c["target"]))
            out[ci] = "F3" if len(srcs) <= cap else "F4"
        else:
            out[ci] = "F3"
    return out


def family_names() -> list[str]:
    return list(FAMILIES)


def parse_families(text: str | None) -> list[str]:
    """``--families`` (comma list, or empty for all) as a list of known family names."""
    if not text:
        return family_names()
    names = [t.strip() for t in text.split(",") if t.strip()]
    unknown = [n for n in names if n not in FAMILIES]
    if unknown:
        raise ValueError(f"--families: unknown {unknown} (one of {', '.join(FAMILIES)})")
    return names


__all__ = ["FAMILIES", "GenerationError", "check_scenario", "draw_scenario", "generate_suite", "write_suite",
           "dump", "formulas", "parse_families", "family_names"]
