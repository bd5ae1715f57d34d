"""A stronger goal of positive literals for the satisficing fallback: each source given its target.

A plan for the committed goal is a plan for the concept's formula; None where no assignment is
obvious. Why and how: docs/design/goals.md.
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
