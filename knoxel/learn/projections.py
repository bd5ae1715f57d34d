"""Projection search over the knoxel table (paper section 4.7).

A projection keeps some source and target property dimensions and one relation domain (``on``,
``in``, ``at``); the search clusters the knoxels under each, level by level from concrete to
general, with exact pruning. The method: docs/design/projection-search.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import combinations
from typing import Callable, Iterable

import numpy as np
import pandas as pd
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import pdist

from knoxel.learn.clusters import cluster_mean, relation_membership
from knoxel.learn.params import LearnParams
from knoxel.space.relations import CONTEXTS, RELATION_DOMAINS, classify
from knoxel.schemas.knoxels import ORIGIN, PROPERTIES, RELATION_DIMENSIONS
from knoxel.schemas.learning import Projections

DOMAIN_ORDER = ("on", "in", "at")


@dataclass(frozen=True)
class Projection:
    """Kept source/target property dimensions (in ``PROPERTIES`` order) and a relation domain."""

    projection_id: int
    domain: str
    src: tuple[str, ...]
    tgt: tuple[str, ...]

    @property
    def level(self) -> int:
        """Number of property dimensions dropped (0 = identity projection).

        For ``at`` the origin's target properties count as dropped: they are the same constant
        (``ORIGIN``) in every origin knoxel and say nothing about the key events, so keeping
        them does not make a place more concrete than a relation to an object's properties."""
        return projection_level(self.domain, self.src, self.tgt)

    @property
    def columns(self) -> list[str]:
        """The knoxel table's columns of the kept property dimensions."""
        return [f"src_{p}" for p in self.src] + [f"tgt_{p}" for p in self.tgt]

    def describe(self) -> str:
        return f"[{self.domain}] src({', '.join(self.src) or '-'}) tgt({', '.join(self.tgt) or '-'})"


@dataclass(frozen=True)
class FoundCluster:
    """A cluster found under a projection: the knoxel ids of its members (sorted)."""

    projection_id: int
    domain: str
    knoxel_ids: tuple[int, ...]
    n_events: int


@dataclass
class SearchResult:
    """What the search considered and found.

    ``projections``: the ``Projections`` table of every projection considered (``chosen`` is
    still false everywhere; ``knoxel.learn.clusters`` sets it). ``clusters``: every cluster
    found at the levels with a surviving cluster (``levels``, from concrete to general; empty
    when there is none). ``level``: the most concrete of them, or None. ``n_clusterings``: linkage computations performed;
    ``n_pairs``: the pairwise distances those linkages ran over (their work).
    """

    projections: pd.DataFrame
    clusters: list[FoundCluster]
    level: int | None
    n_clusterings: int
    n_pairs: int
    by_id: dict[int, Projection] = field(default_factory=dict)
    levels: tuple[int, ...] = ()


def projection_level(domain: str, src: tuple[str, ...], tgt: tuple[str, ...]) -> int:
    """The search level of a projection (see ``Projection.level``)."""
    kept_tgt = 0 if domain == "at" else len(tgt)
    return 2 * len(PROPERTIES) - len(src) - kept_tgt


def _subsets(props: Iterable[str]) -> list[tuple[str, ...]]:
    props = list(props)
    return [c for k in range(len(props), -1, -1) for c in combinations(props, k)]


def enumerate_projections() -> list[Projection]:
    """All projections in search order (from concrete to general), ids = position."""
    items = []
    for dom in DOMAIN_ORDER:
        for src in _subsets(PROPERTIES):
            tgt_choices = [tuple(PROPERTIES)] if dom == "at" else _subsets(PROPERTIES)
            for tgt in tgt_choices:
                items.append((dom, src, tgt))
    order = {p: i for i, p in enumerate(PROPERTIES)}

    def key(item):
        dom, src, tgt = item
        level = projection_level(dom, src, tgt)
        return (level, -len(src), DOMAIN_ORDER.index(dom),
                [order[p] for p in src], [order[p] for p in tgt])

    items.sort(key=key)
    return [Projection(i, dom, src, tgt) for i, (dom, src, tgt) in enumerate(items)]


class _Domain:
    """The knoxels taking part in one relation domain, as arrays."""

    def __init__(self, knoxels: pd.DataFrame, domain: str, supported: np.ndarray):
        kind = knoxels["target_kind"].to_numpy()
        # ``at``: only key events where the source was put down with nothing under it
        mask = (kind == ORIGIN) & ~supported if domain == "at" else kind != ORIGIN
        sub = knoxels.loc[mask]
        self.name = domain
        self.ids = sub["knoxel_id"].to_numpy(dtype=np.int64)
        dims = RELATION_DOMAINS[domain].dims
        context = CONTEXTS[domain]
        if context.domain.periods:
            raise ValueError(f"relation domain {domain} has circular dimensions; pdist cannot measure them")
        # Scaling by sqrt(w) turns eq. (1) into a plain Euclidean distance.
        self.x = sub[list(dims)].to_numpy(dtype=float) * np.sqrt(context.vector())
        self.codes = {c: pd.factorize(sub[c].astype(str))[0].astype(np.int64)
                      for c in [f"src_{p}" for p in PROPERTIES] + [f"tgt_{p}" for p in PROPERTIES]}
        self.events = pd.factorize(pd.MultiIndex.from_arrays([sub["demo"].to_numpy(), sub["keyframe"].to_numpy()]))[0]
        self.n_events_total = int(self.events.max()) + 1 if len(self.events) else 0

    def __len__(self) -> int:
        return len(self.ids)

    def groups(self, columns: list[str]) -> np.ndarray:
        """Group index per knoxel: knoxels agreeing on all ``columns`` share it."""
        if not columns:
            return np.zeros(len(self), dtype=np.int64)
        key = np.zeros(len(self), dtype=np.int64)
        for c in columns:  # combine column by column, re-coding to 0..k-1 (no int64 overflow)
            key = np.unique(key * (len(self) + 1) + self.codes[c], return_inverse=True)[1].reshape(-1)
        return key

    def n_events(self, rows: np.ndarray) -> int:
        return int(np.unique(self.events[rows]).size)


def supported_events(knoxels: pd.DataFrame) -> np.ndarray:
    """Per knoxel: whether its key event put the source on or into another object.

    True when some object knoxel of the same (demo, keyframe) is a member of a relation
    prototype (``knoxel.space.relations.classify``: ``on`` a non-pallet, ``in`` a pallet, the rule
    the planner's initial state uses). Those key events are explained by a relation to an
    object; their origin knoxels do not take part in ``at`` (an absolute place is what an
    object is put down at with nothing under it)."""
    if knoxels.empty:
        return np.zeros(0, dtype=bool)
    feats = {d: knoxels[d].to_numpy(dtype=float) for d in RELATION_DIMENSIONS}
    names, _ = classify(feats)
    pallet = knoxels["tgt_shape"].astype(str).to_numpy() == "pallet"
    obj = knoxels["target_kind"].to_numpy() != ORIGIN
    rel = np.array([n if n is not None else "" for n in names], dtype=object)
    member = obj & (((rel == "on") & ~pallet) | ((rel == "in") & pallet))
    event = pd.MultiIndex.from_arrays([knoxels["demo"].to_numpy(), knoxels["keyframe"].to_numpy()])
    codes = pd.factorize(event)[0]
    hit = np.zeros(int(codes.max()) + 1, dtype=bool)
    hit[codes[member]] = True
    return hit[codes]


def _distances(x: np.ndarray, mismatch_sq: np.ndarray | None = None) -> np.ndarray:
    """Condensed distances: sqrt(relation part + discrete part); one code path for both searches."""
    d2 = pdist(x, "sqeuclidean")
    if mismatch_sq is not None:
        d2 = d2 + mismatch_sq
    else:
        d2 = d2 + 0.0
    return np.sqrt(d2)


def _flat_clusters(dist: np.ndarray, n: int, params: LearnParams) -> np.ndarray:
    """Flat cluster labels of n points from their condensed distances (cut at the threshold)."""
    if n == 1:
        return np.ones(1, dtype=np.int64)
    if n == 2:  # every linkage merges two points at their distance
        return np.array([1, 1 if dist[0] <= params.distance_threshold else 2], dtype=np.int64)
    z = linkage(dist, method=params.linkage)
    return fcluster(z, t=params.distance_threshold, criterion="distance")


def _qualifying(dom: _Domain, rows: np.ndarray, labels: np.ndarray, params: LearnParams) -> list[tuple[tuple[int, ...], int]]:
    """Clusters (sorted knoxel ids, n_events) among ``rows`` spanning >= min_events key frames."""
    labels = np.asarray(labels, dtype=np.int64)
    events = dom.events[rows]
    # distinct key frames per label: unique (label, event) pairs, counted per label
    span = dom.n_events_total + 1
    pairs = np.unique(labels * span + events)
    lab_of_pair, counts = np.unique(pairs // span, return_counts=True)
    out = []
    for lab, ne in zip(lab_of_pair, counts):
        if ne >= params.min_events:
            out.append((tuple(sorted(int(i) for i in dom.ids[rows[labels == lab]])), int(ne)))
    return out


class _Evaluator:
    """Evaluates one projection; returns (evaluated, clusters as (ids, n_events))."""

    def __init__(self, domains: dict[str, _Domain], params: LearnParams):
        self.domains, self.params = domains, params
        self.n_clusterings = 0  # linkage computations
        self.n_pairs = 0  # pairwise distances clustered over (the work of the linkages)

    def __call__(self, proj: Projection) -> tuple[bool, list[tuple[tuple[int, ...], int]]]:
        raise NotImplementedError


class _PrunedEvaluator(_Evaluator):
    def __init__(self, domains, params):
        super().__init__(domains, params)
        self._cache: dict[tuple[str, bytes], list[tuple[tuple[int, ...], int]]] = {}

    def __call__(self, proj):
        dom, p = self.domains[proj.domain], self.params
        if len(dom) == 0 or dom.n_events_total < p.min_events:
            return False, []
        g = dom.groups(proj.columns)
        n_groups = int(g.max()) + 1
        # distinct key frames per group: unique (group, event) pairs counted per group
        pairs = np.unique(g * (dom.n_events_total + 1) + dom.events)
        ev_per_group = np.bincount(pairs // (dom.n_events_total + 1), minlength=n_groups)
        live = np.flatnonzero(ev_per_group >= p.min_events)
        if live.size == 0:
            return False, []
        order = np.argsort(g, kind="stable")
        bounds = np.searchsorted(g[order], np.arange(n_groups + 1))
        found = []
        for gi in live:
            rows = order[bounds[gi]:bounds[gi + 1]]  # ascending row order (stable sort)
            key = (proj.domain, rows.tobytes())
            hit = self._cache.get(key)
            if hit is None:
                if len(rows) > 1:
                    self.n_clusterings += 1
                    self.n_pairs += len(rows) * (len(rows) - 1) // 2
                labels = _flat_clusters(_distances(dom.x[rows]), len(rows), p)
                hit = _qualifying(dom, rows, labels, p)
                self._cache[key] = hit
            found.extend(hit)
        return True, found


class _ExhaustiveEvaluator(_Evaluator):
    def __call__(self, proj):
        dom, p = self.domains[proj.domain], self.params
        n = len(dom)
        if n == 0:
            return True, []
        if n == 1:
            labels = np.ones(1, dtype=np.int64)
        else:
            mismatch = np.zeros(n * (n - 1) // 2)
            for c in proj.columns:
                # 'hamming' on one column is the 0/1 discrete mismatch of knoxel.space
                mismatch += pdist(dom.codes[c].reshape(-1, 1).astype(float), "hamming")
            self.n_clusterings += 1
            self.n_pairs += n * (n - 1) // 2
            labels = _flat_clusters(_distances(dom.x, p.discrete_weight * mismatch), n, p)
        return True, _qualifying(dom, np.arange(n), labels, p)


def _search(knoxels: pd.DataFrame, params: LearnParams, make: Callable[..., _Evaluator], stop: bool) -> SearchResult:
    knoxels = knoxels.sort_values("knoxel_id", kind="stable").reset_index(drop=True)
    supported = supported_events(knoxels)
    domains = {d: _Domain(knoxels, d, supported) for d in DOMAIN_ORDER}
    evaluate = make(domains, params)
    ids = knoxels["knoxel_id"].to_numpy(dtype=np.int64)
    rel = knoxels[RELATION_DIMENSIONS].to_numpy(dtype=float)
    event_of = dict(zip(ids.tolist(), pd.factorize(pd.MultiIndex.from_arrays(
        [knoxels["demo"].to_numpy(), knoxels["keyframe"].to_numpy()]))[0].tolist()))
    n_events = len(set(event_of.values()))
    projections = enumerate_projections()
    rows, found_levels, all_found = [], [], []
    explained: set[int] = set()
    for level in sorted({pr.level for pr in projections}):
        level_found = []
        for proj in (pr for pr in projections if pr.level == level):
            t0 = time.perf_counter()
            evaluated, found = evaluate(proj)
            found = sorted(found)  # clusters of a projection ordered by their member ids
            seconds = time.perf_counter() - t0
            rows.append({
                "projection_id": proj.projection_id, "level": proj.level,
                "src_properties": ",".join(proj.src), "tgt_properties": ",".join(proj.tgt),
                "relation_domain": proj.domain, "evaluated": evaluated, "n_clusters": len(found),
                "seconds": seconds, "chosen": False,
            })
            level_found.extend(FoundCluster(proj.projection_id, proj.domain, ids, ne) for ids, ne in found)
        if not stop:
            all_found.extend(level_found)
            continue
        # Candidates as ``knoxel.learn.clusters.keep_across_levels`` takes them: prototype
        # members none of whose key events a more concrete level explains (the disjointness
        # test first: it is cheap and rules out most clusters of the general levels).
        fresh = [c for c in level_found if explained.isdisjoint(event_of[k] for k in c.knoxel_ids)]
        surviving = [c for c in fresh if _survives(ids, rel, c)]
        if surviving:
            found_levels.append(level)
            all_found.extend(level_found)
            explained.update(event_of[k] for c in surviving for k in c.knoxel_ids)
            # A more general level can only add concepts for key events no concrete one explains.
            if len(explained) == n_events:
                break
    table = Projections.validate(pd.DataFrame(rows, columns=list(Projections.to_schema().columns)))
    return SearchResult(table, all_found, found_levels[0] if found_levels else None, evaluate.n_clusterings,
                        evaluate.n_pairs, {pr.projection_id: pr for pr in projections}, tuple(found_levels))


def _survives(ids: np.ndarray, rel: np.ndarray, cluster: FoundCluster) -> bool:
    """The cluster knoxel is a member of its domain's relation prototype, or an ``at`` cluster."""
    relation, _ = relation_membership(cluster.domain, cluster_mean(ids, rel, cluster.knoxel_ids))
    return relation is not None


def search_projections(knoxels: pd.DataFrame, params: LearnParams | None = None, *, stop: bool = True) -> SearchResult:
    """Pruned projection search (see the module docstring).

    ``knoxels``: a table valid under ``schemas.knoxels.Knoxels``. ``stop=False`` evaluates
    every projection and returns all clusters found (for benchmarks).
    """
    return _search(knoxels, params or LearnParams(), _PrunedEvaluator, stop)


def exhaustive_search(knoxels: pd.DataFrame, params: LearnParams | None = None, *, stop: bool = True) -> SearchResult:
    """The naive search: every projection clusters all knoxels of its domain in the full
    weighted space (relation dims + discrete mismatches), no pruning, no reuse. Same
    projections, order and stopping rule as ``search_projections``; the reference it must
    equal."""
    return _search(knoxels, params or LearnParams(), _ExhaustiveEvaluator, stop)
