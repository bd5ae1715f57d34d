"""A stronger goal of positive literals for the satisficing fallback: each source given its target.

The quantified goals make LAMA's heuristic weak (derived predicates) and the grounded F4 goals
carry a negated literal per non-source object, which Fast Downward's translator multiplies out
(a negated value of a multi-valued variable is a disjunction): at 40 objects neither finishes.
This module commits to one assignment instead, pure and greedy:

- F3: every source gets one target with room left (a source already related to a fitting
  target keeps it; else a target on the source's own desk, else the first with room).
- F4: every target is filled with sources (those already inside first, then those on the
  target's desk, then the rest); a non-source already inside is to be put on the desk.

Capacities are shared across concepts. Every state satisfying the committed goal satisfies the
concept's formula (a filled target has no room for anything else), so a plan for it is a plan
for the task; ``planners.solve`` still validates it against the real problem. The assignment is
a choice, so the plan is not proven optimal. Returns None where no such assignment is obvious
(symmetric ``on`` concepts, or a source without a target with room): the caller then plans the
real goal.
"""

from __future__ import annotations

from knoxel.planning.goals import ConceptGoal
from knoxel.planning.problem import WorldState

Literal = tuple[str, str, str]  # (predicate, object, object-or-"") -- "on-desk" has one argument


def commit(goals: tuple[ConceptGoal, ...], state: WorldState) -> list[Literal] | None:
    """The committed goal literals for all concepts, or None (see the module docstring)."""
    if any(g.symmetric for g in goals):
        return None
    room = {t.name: t.capacity - state.amount(t.name) for t in state.things}
    placed: dict[str, tuple[str, str]] = {}  # source -> (relation, target)
    out: list[Literal] = []
    now = {(r, x): y for r, x, y in state.relations}
    desk = {t.name: t.desk for t in state.things}

    def take(rel: str, x: str, y: str) -> None:
        if now.get((rel, x)) != y:
            room[y] -= 1
        placed[x] = (rel, y)
        out.append((rel, x, y))

    for g in goals:
        if g.formula == "F3":
            for x in g.sources:
                if x in placed:
                    if placed[x][1] not in g.targets or placed[x][0] != g.relation:
                        return None
                    continue
                options = [y for y in g.targets if y != x and placed.get(y, ("", ""))[1] != x]
                kept = [y for y in options if now.get((g.relation, x)) == y]
                free = [y for y in options if room[y] > 0]
                if kept:
                    take(g.relation, x, kept[0])
                elif free:
                    take(g.relation, x, sorted(free, key=lambda y: desk[y] != desk[x])[0])
                else:
                    return None
        else:
            for y in g.targets:
                inside = [x for (r, x), t in now.items() if t == y]
                for x in inside:
                    if x in g.sources and x not in placed:
                        placed[x] = (g.relation, y)
                        out.append((g.relation, x, y))
                    elif x not in g.sources:
                        room[y] += 1
                        out.append(("on-desk", x, ""))
                candidates = sorted((x for x in g.sources if x not in placed and x != y),
                                    key=lambda x: desk[x] != desk[y])
                need = room[y]
                if need > len(candidates):
                    return None
                for x in candidates[:need]:
                    take(g.relation, x, y)
    return out
