"""The learning robot executes a validated plan in the simulator and checks it by perception.

Each step runs its action's skill (``knoxel.planning.actions``) on the robot's body
(``knoxel.sim.Body``: it gives no true pose), then the robot parks, looks with the noisy camera
and checks the step's effect, and every effect established before, from what it perceives;
when one is not seen it recovers and replans from the perceived scene, up to
``ExecParams.max_replans`` times. How: docs/design/planners.md.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from knoxel.execution.params import ExecParams, frames_per_look
from knoxel.planning.actions import BY_NAME
from knoxel.planning.errors import PlanningError
from knoxel.planning.problem import place_constant
from knoxel.progress import progress
from knoxel.space.relations import AT_CONTEXT, classify, relation_features
from knoxel.execution import targets
from knoxel.scenario import Desk
from knoxel.sim import Body, derive_seed
from knoxel.sim.outcome import SkillOutcome

LOG_COLUMNS = ["attempt", "step", "action", "arguments", "t_start", "t_end", "robot_desk", "observed", "poses", "note"]
_PLACE = re.compile(r"^(?P<desk>.+)_(?P<const>place_x(?P<x>m?\d+)_y(?P<y>m?\d+))$")

Replan = Callable[[pd.DataFrame, str, "str | None"], pd.DataFrame]


def _kind(action: str) -> str:
    """move, pick or place (``knoxel.planning.actions``)."""
    return BY_NAME[action].kind


@dataclass
class ExecutionResult:
    """What execution did and what the robot saw at the end.

    ``log``: a ``schemas.execution.ExecutionLog`` table; ``final_scene``: the ``Scene`` the
    robot perceives at the end (the caller takes the simulator's exact final scene itself, for
    evaluation: the executor has no access to it); ``replans``: how many new plans were asked for and used;
    ``completed``: the last plan ran to its end with every effect observed (or the replanner
    found nothing left to do); ``failure``: why not ('' when completed); ``left_out``: objects
    the robot gave up on and left out of its replanning (on the floor, tipped over): a goal that
    speaks of them can hold for the robot's plans and still fail when the caller judges the
    final scene, which lists every object.
    """

    log: pd.DataFrame
    final_scene: pd.DataFrame
    replans: int
    completed: bool = True
    failure: str = ""
    left_out: tuple[str, ...] = ()


def parse_place(name: str) -> tuple[str, tuple[float, float]]:
    """(desk id, desk-relative xy in m) of a place object name ``<desk>_place_x<mm>_y<mm>``."""
    m = _PLACE.match(name)
    if not m:
        raise ValueError(f"{name!r} is not a place name (<desk>_place_x<mm>_y<mm>)")

    def mm(s: str) -> float:
        return -int(s[1:]) / 1000.0 if s.startswith("m") else int(s) / 1000.0

    xy = (mm(m["x"]), mm(m["y"]))
    if place_constant(xy) != m["const"]:
        raise ValueError(f"{name!r} is not a canonical place name")
    return m["desk"], xy


def on_floor(scene: pd.DataFrame, desk_top: float, margin: float) -> list[str]:
    """Ids of the objects perceived with their bottom ``margin`` m or more below the desk top."""
    bottom = scene["z"].to_numpy(float) - scene["size_z"].to_numpy(float) / 2
    return scene.loc[bottom < desk_top - margin, "object_id"].astype(str).tolist()


def not_upright(scene: pd.DataFrame, desk_top: float, tolerance: float, floor_margin: float) -> list[str]:
    """Ids of the objects whose perceived centre is lower than an upright object's resting on a desk top.

    The camera gives centres, not orientations: an object of known height whose bottom would be
    more than ``tolerance`` m below the desk top (but not ``floor_margin`` or more: on the floor)
    has tipped over. Objects
    resting on other objects or in pallets are never below the desk top, so they never count.
    Not every tipped pose is caught (a prism on one of its sides rests only a few mm low).
    """
    bottom = scene["z"].to_numpy(float) - scene["size_z"].to_numpy(float) / 2
    low = (bottom < desk_top - tolerance) & (bottom >= desk_top - floor_margin)
    return scene.loc[low, "object_id"].astype(str).tolist()


def free_spot(scene: pd.DataFrame, desks: Mapping[str, Desk], desk: str, obj: str, near: Sequence[float],
              clearance: float, margin: float) -> tuple[float, float] | None:
    """A desk-relative xy on ``desk`` where ``obj`` fits clear of every perceived object there.

    Candidates lie on a 2.5 cm grid at least ``margin`` m inside the desk edges; a candidate is
    free when its footprint keeps ``clearance`` m from every other object's perceived footprint.
    Of the free ones, the one nearest the desk centre (ties: nearest ``near``, world xy).
    """
    d = desks[desk]
    origin = np.asarray(d.xy, float)
    me = scene.set_index("object_id").loc[obj]
    half = np.array([me.size_x, me.size_y]) / 2
    others = scene[(scene.object_id != obj) & (scene.desk == desk)]
    o_xy = others[["x", "y"]].to_numpy(float) - origin
    o_half = others[["size_x", "size_y"]].to_numpy(float) / 2
    hx, hy = d.size[0] / 2 - margin, d.size[1] / 2 - margin
    best, key = None, None
    for u in np.arange(-hx, hx + 1e-9, 0.025):
        for v in np.arange(-hy, hy + 1e-9, 0.025):
            c = np.array([u, v])
            sep = np.abs(o_xy - c) - (o_half + half + clearance)
            if len(o_xy) and np.any(np.all(sep < 0, axis=1)):
                continue
            k = (round(float(np.hypot(u, v)), 3), float(np.hypot(*(origin + c - np.asarray(near[:2])))))
            if key is None or k < key:
                best, key = (float(u), float(v)), k
    return best


def _miscalibrated(scene: pd.DataFrame, offset: Sequence[float] | None) -> pd.DataFrame:
    """The scene as a camera whose calibration is off by ``offset`` (m) sees it (an injected fault)."""
    if offset is None:
        return scene
    shifted = scene.copy()
    shifted[["x", "y", "z"]] = shifted[["x", "y", "z"]].to_numpy(dtype=float) + np.asarray(offset, dtype=float)
    return shifted


class _Executor:
    def __init__(self, body: Body, replan: Replan, params: ExecParams, sigma: float, seed: int, fps: float):
        self.body, self.replan = body, replan
        self.params, self.sigma, self.seed, self.fps = params, sigma, seed, fps
        self.t0 = body.time
        self.looks = 0
        self.rows: list[dict] = []
        self.scene: pd.DataFrame | None = None
        self.left_out: set[str] = set()
        self.missed: dict[str, int] = {}  # object -> picks of it that closed on nothing since it was last held
        self.advance = lambda steps=1, *, total=None: None  # a progress bar's, while run() runs

    # ------------------------------------------------------------------ perception
    def look(self, park: bool = True, colours: bool = True) -> pd.DataFrame:
        """Park (so the robot hides nothing from the desk cameras) and perceive the scene.

        ``colours=False`` (the check after a step: positions only) keeps the last perceived colours."""
        if park:
            self.body.park()
        self.looks += 1
        seed = derive_seed(self.seed, "execute", "look", self.looks)
        frames = frames_per_look(self.params.n_frames, self.body.camera)
        self.scene = _miscalibrated(self.body.look(self.sigma, seed, frames, self.fps, colours=colours),
                                    self.params.fault_camera_offset)
        return self.scene

    def _rows(self, scene: pd.DataFrame) -> dict[str, pd.Series]:
        return {str(r.object_id): r for _, r in scene.iterrows()}

    def relation_seen(self, scene: pd.DataFrame, rel: str, src: str, tgt: str) -> tuple[bool, str]:
        rows = self._rows(scene)
        if src not in rows or tgt not in rows:
            return False, f"{src if src not in rows else tgt} not seen"
        s, t = rows[src], rows[tgt]
        feats = relation_features(np.array([s.x, s.y, s.z], float), np.array([s.size_x, s.size_y, s.size_z], float),
                                  np.array([t.x, t.y, t.z], float), np.array([t.size_x, t.size_y, t.size_z], float))
        names, _ = classify(feats)
        if names[0] == rel:
            return True, ""
        return False, (f"{src} not seen {rel} {tgt} (perceived {names[0] or 'no relation'}: "
                       f"dx {float(feats['dx']):+.3f}, dy {float(feats['dy']):+.3f}, gap_z {float(feats['gap_z']):+.3f} m)")

    def on_desk_seen(self, scene: pd.DataFrame, obj: str, desk: str, xy: Sequence[float] | None) -> tuple[bool, str]:
        """``obj`` stands on the top of ``desk`` (at desk-relative ``xy`` when given), per perception."""
        rows = self._rows(scene)
        if obj not in rows:
            return False, f"{obj} not seen"
        r = rows[obj]
        gap = float(r.z - r.size_z / 2 - self.body.desk_top)
        if r.desk != desk:
            return False, f"{obj} perceived at {r.desk}, not {desk}"
        if abs(gap) > self.params.contact_tolerance:
            where = "on the floor" if gap < -self.params.floor_margin else "not on the desk top"
            return False, f"{obj} {where} (bottom {gap:+.3f} m from the desk top)"
        if xy is not None:
            origin = np.asarray(self.body.desks[desk].xy, float)
            semi = 1.0 / np.sqrt(np.asarray(AT_CONTEXT.weights, float))[:2]
            rel = np.array([r.x, r.y]) - origin - np.asarray(xy, float)
            if float(np.sqrt(np.sum((rel / semi) ** 2))) > 1.0:
                return False, f"{obj} perceived {np.hypot(*rel):.3f} m from its place {list(xy)}"
        return True, ""

    def effect_seen(self, action: str, args: Sequence[str], scene: pd.DataFrame,
                    before: pd.DataFrame | None = None) -> tuple[bool, str]:
        """Whether the step's effect shows in the perceived ``scene`` (and the robot's own state).

        ``before``: the scene perceived before the step; a pick is seen when the gripper holds
        the object and the camera, if it sees the object now, sees it lifted by ``lift_min`` or more
        since then.
        """
        r, effect = self.body, BY_NAME[action].effect
        if effect == "robot-at":
            return (r.desk == args[1], "" if r.desk == args[1] else f"robot at {r.desk}, not {args[1]}")
        if effect == "holding":
            if r.holding != args[0]:
                return False, f"not holding {args[0]} (holding {r.holding or 'nothing'})"
            if before is not None:
                now, then = self._rows(scene).get(args[0]), self._rows(before).get(args[0])
                # held under the hand, the object is often hidden from every desk camera: then only the
                # fingers can tell (both pads touch it), and the scene's row is where it was last seen
                hidden = now is not None and "seen" in now.index and not bool(now.seen)
                if now is not None and then is not None and not hidden and float(now.z - then.z) < self.params.lift_min:
                    return False, f"{args[0]} not seen lifted (rose {float(now.z - then.z):+.3f} m)"
            return True, ""
        o = args[0]
        if effect in ("on", "in"):
            return self.relation_seen(scene, effect, o, args[1])
        if effect == "on-desk":
            return self.on_desk_seen(scene, o, args[1], None)
        desk, xy = parse_place(args[1])
        return self.on_desk_seen(scene, o, desk, xy)

    # ------------------------------------------------------------------ acting
    def target_of(self, action: str, args: Sequence[str], spots: dict[int, tuple[str, tuple[float, float]]],
                  index: int) -> str | np.ndarray | None:
        """The world xy where a place step puts its object, as perceived (None where unknown)."""
        skill = BY_NAME[action].skill
        if skill == "place_on" and (self.scene.object_id == args[1]).any():
            return targets.centre(self.scene, args[1])[:2]
        if skill == "place_in" and (self.scene.object_id == args[1]).any():
            slot = targets.pallet_slot(self.scene, args[1], self.body.pallet_wall, exclude=(args[0],))
            return slot[0] if slot is not None else targets.centre(self.scene, args[1])[:2]
        if skill == "place_at":
            desk, xy = spots[index]
            return np.asarray(self.body.desks[desk].xy, float) + np.asarray(xy, float)
        return None

    def spot_for(self, action: str, args: Sequence[str]) -> tuple[str, tuple[float, float]] | None:
        """(desk, desk-relative xy) of a place-on-desk / place-at step; None where no free spot."""
        if BY_NAME[action].effect == "at":  # at a named place; else anywhere free on the desk
            desk, xy = parse_place(args[1])
            return (args[2] if len(args) > 2 else desk), xy
        desk = args[1]
        scene = self.scene
        held = self.body.holding  # in the air, at the robot: it takes no room on a desk
        skip = set(on_floor(scene, self.body.desk_top, self.params.floor_margin)) | ({held} if held else set())
        visible = scene[~scene.object_id.isin(skip - {args[0]})]
        xy = free_spot(visible, self.body.desks, desk, args[0], self.body.base_xy, self.params.free_clearance,
                       self.params.free_margin)
        return None if xy is None else (desk, xy)

    def clear_top(self, desk: str, obj: str) -> float:
        """The highest top the carried ``obj`` must clear at ``desk``, as last perceived."""
        return targets.clear_top(self.scene, desk, self.body.desk_top, exclude=(obj,))

    def act(self, action: str, args: Sequence[str], then, spot, drop: float | None, aim_offset=None):
        """Run the step's skill, aimed by the last look; None when perception gives it no target.

        ``aim_offset`` (xy, m): an injected fault of a pick (``ExecParams.fault_aim_offset``)."""
        b, scene, skill = self.body, self.scene, BY_NAME[action].skill
        if skill == "drive_to":
            return b.drive_to(args[1])
        o = args[0]
        if skill == "pick":
            if not (scene.object_id == o).any():
                return None
            desk = str(scene.loc[scene.object_id == o, "desk"].iloc[0])
            return b.pick(o, targets.centre(scene, o), self.clear_top(desk, o),
                          targets.neighbours(scene, desk, exclude=(o,), wall=b.pallet_wall), then=then, aim_offset=aim_offset,
                          believed_yaw=self.guessed_yaw(o))
        if skill in ("place_on", "place_in") and not (scene.object_id == args[1]).any():
            return None
        if skill == "place_on":
            desk = str(scene.loc[scene.object_id == args[1], "desk"].iloc[0])
            return b.place_on(o, args[1], targets.centre(scene, args[1])[:2], targets.top(scene, args[1]),
                              self.clear_top(desk, o), drop_at_fraction=drop)
        if skill == "place_in":
            slot = targets.pallet_slot(scene, args[1], b.pallet_wall, exclude=(o,))
            if slot is None:
                return None
            desk = str(scene.loc[scene.object_id == args[1], "desk"].iloc[0])
            return b.place_in(o, args[1], slot[0], slot[1], self.clear_top(desk, o), drop_at_fraction=drop)
        if spot is None:
            return None
        return b.place_at(o, spot[0], spot[1], self.clear_top(spot[0], o), drop_at_fraction=drop)

    def guessed_yaw(self, obj: str) -> float:
        """The yaw (rad) the robot guesses ``obj`` has for its pick: square to the desk, but for a cube
        that a pick has missed ``ExecParams.repick_turn`` after every odd number of misses.

        The camera measures no yaw; a cube that fell (a drop, a knock) lies at any yaw, and turned
        near 45 degrees its corners stand where the open fingers come down. A cylinder gains
        nothing from a turn, a prism's grip is not square: they are re-aimed by the new look only."""
        rows = self.scene.loc[self.scene.object_id == obj, "shape"]
        if rows.empty or str(rows.iloc[0]) != "cube":
            return 0.0
        return float(np.radians(self.params.repick_turn)) * (self.missed.get(obj, 0) % 2)

    # ------------------------------------------------------------------ logging
    def log(self, attempt: int, step: int, action: str, args: Sequence[str], t_start: float, observed: bool,
            scene: pd.DataFrame, note: str) -> None:
        poses = {str(r.object_id): [round(float(r.x), 5), round(float(r.y), 5), round(float(r.z), 5)]
                 for r in scene.itertuples(index=False)}
        self.rows.append(dict(attempt=attempt, step=int(step), action=action, arguments=list(args),
                              t_start=float(t_start), t_end=float(self.body.time - self.t0),
                              robot_desk=str(self.body.desk), observed=bool(observed),
                              poses=json.dumps(poses, sort_keys=True), note=note))

    # ------------------------------------------------------------------ one plan
    def run_plan(self, plan: pd.DataFrame, attempt: int, first_note: str) -> tuple[bool, str]:
        """Execute one plan; (every effect seen, why not)."""
        steps = plan.sort_values("step").reset_index(drop=True)
        actions = [str(a) for a in steps["action"]]
        for act in actions:
            if act not in BY_NAME:
                return False, f"unknown action {act!r} in the plan"
        arguments = [[str(x) for x in a][: BY_NAME[act].arity] for act, a in zip(actions, steps["arguments"])]
        # the injected faults (ExecParams) hit the first plan only, once each
        self._fault_step = self.params.fault_step if attempt == 0 else None
        self._fault_aim = self.params.fault_aim_offset if attempt == 0 else None
        established: dict[str, tuple[int, str, list[str]]] = {}  # object -> (step, place action, args)
        spots: dict[int, tuple[str, tuple[float, float]] | None] = {}
        for i, (action, args) in enumerate(zip(actions, arguments)):
            step = int(steps.loc[i, "step"])
            t_start = self.body.time - self.t0
            notes = [first_note] if first_note and i == 0 else []
            then = self._next_target(actions, arguments, spots, i)
            result = self._attempt(action, args, i, spots, then, notes)
            seen, why, scene = self._check(action, args, step, result, established)
            if not seen:
                notes.append(f"effect not observed: {why}")
            self.log(attempt, step, action, args, t_start, seen, scene, "; ".join(notes))
            self.advance()
            if not seen:
                return False, f"attempt {attempt} step {step} ({action} {' '.join(args)}): {why}"
        return True, ""

    def _next_target(self, actions: list[str], arguments: list[list[str]],
                     spots: dict[int, tuple[str, tuple[float, float]] | None], i: int):
        """Where a pick followed by a place will carry its object (world xy; None: unknown or not a pick).

        A desk spot chosen here is kept in ``spots`` for the place step."""
        if _kind(actions[i]) != "pick" or i + 1 >= len(actions) or _kind(actions[i + 1]) != "place":
            return None
        nxt = i + 1
        skill = BY_NAME[actions[nxt]].skill
        if skill == "place_at":
            spots[nxt] = self.spot_for(actions[nxt], arguments[nxt])
        if spots.get(nxt) is not None or skill in ("place_on", "place_in"):
            return self.target_of(actions[nxt], arguments[nxt], spots, nxt)
        return None

    def _attempt(self, action: str, args: Sequence[str], i: int,
                 spots: dict[int, tuple[str, tuple[float, float]] | None], then, notes: list[str]):
        """Run step ``i``'s skill with any fault due; the skill's result (None: not attempted)."""
        kind, skill = _kind(action), BY_NAME[action].skill
        spot = (spots.get(i) or self.spot_for(action, args)) if skill == "place_at" else None
        drop = None
        if self._fault_step is not None and kind == "place" and i >= self._fault_step:
            drop, self._fault_step = self.params.fault_fraction, None
            notes.append(f"fault injected: grasp released at {drop:g} of the carry")
        aim = None
        if self._fault_aim is not None and kind == "pick":
            aim, self._fault_aim = (0.0, self._fault_aim), None
            notes.append(f"fault injected: pick aimed {aim[1]:+g} m along y beside the perceived object")
        if skill == "place_at" and spot is None:
            notes.append(f"no free spot on {args[1]} for {args[0]}")
            return None
        if kind == "pick" and self.guessed_yaw(args[0]) != 0.0:
            notes.append(f"hand turned {self.params.repick_turn:g} deg: a pick of {args[0]} closed on nothing")
        result = self.act(action, args, then, spot, drop, aim)
        if kind == "pick" and result is not None and result.outcome is SkillOutcome.MISSED:
            self.missed[args[0]] = self.missed.get(args[0], 0) + 1
        # the skill's truth verdict stays in the simulator: the robot knows only how the skill
        # ended by its own senses (could not start, the fingers closed on nothing, the grasp let go)
        if result is not None and result.outcome is not SkillOutcome.DONE:
            notes.append(f"skill {result.outcome.value}" + (f": {result.note}" if result.note else ""))
        return result

    def _check(self, action: str, args: list[str], step: int, result,
               established: dict[str, tuple[int, str, list[str]]]) -> tuple[bool, str, pd.DataFrame]:
        """Look and check the step's effect and every effect established before; (seen, why not, scene)."""
        kind = _kind(action)
        park = kind == "place" or (kind == "pick" and self.body.holding is None)
        before = self.scene
        scene = self.look(park=park, colours=False)
        if result is None:
            return False, "not attempted", scene
        seen, why = self.effect_seen(action, args, scene, before)
        if not seen:
            return False, why, scene
        if kind == "pick":
            established.pop(args[0], None)
            self.missed.pop(args[0], None)
        elif kind == "place":
            established[args[0]] = (step, action, args)
        for k, a, g in list(established.values()):
            still, why_k = self.effect_seen(a, g, scene)
            if not still:
                return False, f"effect of step {k} ({a} {' '.join(g)}) no longer seen: {why_k}", scene
        return True, "", scene

    # ------------------------------------------------------------------ recovery
    def recover(self) -> tuple[pd.DataFrame, list[str]]:
        """Let things come to rest, put down what is held, park and look; the scene to replan from."""
        notes: list[str] = []
        self.body.wait(self.params.settle_time)
        held = self.body.holding
        if held is not None:
            self.look(park=False)
            spot = self.spot_for("place-on-desk", [held, self.body.desk])
            if spot is not None:
                self.body.place_at(held, spot[0], spot[1], self.clear_top(spot[0], held))
                notes.append(f"put {held} down on {spot[0]} at {[round(v, 3) for v in spot[1]]}")
            self.body.wait(self.params.settle_time)
        scene = self.look(park=True)
        floor = on_floor(scene, self.body.desk_top, self.params.floor_margin)
        if floor:
            notes.append(f"out of reach on the floor, left out of the new plan: {', '.join(sorted(floor))}")
        tipped = not_upright(scene, self.body.desk_top, self.params.contact_tolerance, self.params.floor_margin)
        if tipped:
            notes.append(f"lying lower than upright (tipped over; no skill sets it up again), left out of the new plan: "
                         f"{', '.join(sorted(tipped))}")
        scene = scene[~scene.object_id.isin([*floor, *tipped])].reset_index(drop=True)
        self.left_out |= set(floor) | set(tipped)
        return scene, notes

    def mark(self, note: str) -> None:
        if self.rows:
            old = self.rows[-1]["note"]
            self.rows[-1]["note"] = f"{old}; {note}" if old else note

    # ------------------------------------------------------------------ the whole run
    def run(self, plan: pd.DataFrame) -> ExecutionResult:
        with progress(len(plan), "executing the plan") as self.advance:
            return self._run(plan)

    def _run(self, plan: pd.DataFrame) -> ExecutionResult:
        self.look(park=True)
        attempt, replans, note = 0, 0, ""
        completed, failure = False, ""
        while True:
            ok, failure = self.run_plan(plan, attempt, note)
            if ok:
                completed, failure = True, ""
                break
            if replans >= self.params.max_replans:
                failure = f"{failure}; replans exhausted ({self.params.max_replans})"
                self.mark(f"FAILED: replans exhausted ({self.params.max_replans})")
                break
            scene, notes = self.recover()
            try:
                new_plan = self.replan(scene, self.body.desk, self.body.holding)
            except PlanningError as e:  # an expected end (no plan); any other exception is a bug and propagates
                failure = f"{failure}; replan failed: {type(e).__name__}: {e}"
                self.mark(f"FAILED: replan failed: {type(e).__name__}: {e}")
                break
            replans += 1
            attempt += 1
            self.mark("; ".join([*notes, f"replanned (attempt {attempt}, {len(new_plan)} steps)"]))
            note = f"replan {replans} from the perceived scene"
            if len(new_plan) == 0:
                completed, failure = True, ""
                break
            plan = new_plan
            self.advance(0, total=len(self.rows) + len(new_plan))
        self.body.park()
        self.body.wait(self.params.settle_time)  # the final scene is a scene at rest
        final = self.look(park=False)
        log = pd.DataFrame(self.rows, columns=LOG_COLUMNS)
        return ExecutionResult(log, final, replans, completed, failure, tuple(sorted(self.left_out)))


def execute_plan(body: Body, plan: pd.DataFrame, replan: Replan, params: ExecParams | None = None,
                 sigma: float = 0.0033, seed: int = 0, fps: float = 30.0) -> ExecutionResult:
    """Execute ``plan`` (a ``schemas.planning.Plan`` table) with the learning robot's ``body``.

    ``replan(scene, robot_desk, holding)`` returns a new ``Plan`` table from a perceived
    ``Scene`` (objects out of reach left out), the robot's desk and what it holds (normally
    None: the robot puts down what it holds first); an empty table means nothing is left to
    do. ``sigma`` (m) and ``fps`` (Hz) are the camera's noise and frame rate; every look
    uses a seed derived from ``seed``. Never raises for a failed execution: the result's log,
    ``completed`` and ``failure`` say what happened, and the caller judges the outcome.
    """
    return _Executor(body, replan, params or ExecParams(), sigma, seed, fps).run(plan)
