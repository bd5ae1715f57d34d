"""Conceptual spaces (Gärdenfors; paper section 3.2): domains, contexts, distance, prototypes.

A *domain* is a named subspace: an ordered tuple of quality dimensions, some of which may
be circular (an angle such as hue, given by its period). A *context* is a weight vector
over a domain's dimensions. The distance in a context is eq. (1) of the paper:

    dist(p1, p2, k) = sqrt( sum_i w_k[i] * d_i(p1[i], p2[i])**2 )

where ``d_i`` is the plain difference on a linear dimension, the shorter way round on a
circular one, and, on a *discrete* dimension (a grounded symbol such as a colour constant),
0 when the two constants are equal and 1 when they differ.

A *prototype* is a point of a domain with a context and a radius: a point is a member when
its distance to the prototype is at most the radius, which makes the region a hyper-sphere,
or a hyper-ellipsoid when the weights differ. Nearest-prototype classification instead
gives a Voronoi tessellation of the domain (used for focal colours).

Everything here works on numpy arrays: points have shape (d,) or (m, d) for m points.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np


@dataclass(frozen=True)
class Domain:
    """A subspace: named dimensions in order; ``periods`` marks circular ones (dim -> period)."""

    name: str
    dims: tuple[str, ...]
    periods: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = set(self.periods) - set(self.dims)
        if unknown:
            raise ValueError(f"periods given for dimensions not in domain {self.name}: {sorted(unknown)}")

    def period_vector(self) -> np.ndarray:
        """Shape (d,): the period of each dimension, 0 for linear ones."""
        return np.array([float(self.periods.get(d, 0.0)) for d in self.dims])

    def point(self, values: Mapping[str, float]) -> np.ndarray:
        """A point of this domain from a mapping dimension -> value, shape (d,)."""
        return np.array([float(values[d]) for d in self.dims])


@dataclass(frozen=True)
class Context:
    """Weights over a domain's dimensions (one non-negative weight per dimension)."""

    domain: Domain
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.weights) != len(self.domain.dims):
            raise ValueError(f"context for {self.domain.name}: {len(self.weights)} weights for {len(self.domain.dims)} dims")
        if any(w < 0 for w in self.weights):
            raise ValueError("context weights must be non-negative")

    @classmethod
    def from_semi_axes(cls, domain: Domain, semi_axes: Sequence[float]) -> "Context":
        """The context whose unit ball is the ellipsoid with these semi-axes (w = 1/a^2)."""
        return cls(domain, tuple(1.0 / float(a) ** 2 for a in semi_axes))

    def vector(self) -> np.ndarray:
        return np.asarray(self.weights, dtype=float)


def differences(p1: np.ndarray, p2: np.ndarray, periods: np.ndarray | None = None) -> np.ndarray:
    """Per-dimension differences, taking the shorter way round on circular dimensions.

    ``p1`` and ``p2`` broadcast against each other (shapes (..., d)); ``periods`` has shape
    (d,) with 0 for linear dimensions.
    """
    d = np.asarray(p1, dtype=float) - np.asarray(p2, dtype=float)
    if periods is None or not np.any(periods):
        return d
    circ = periods > 0
    wrapped = np.where(circ, np.mod(d + periods / 2, np.where(circ, periods, 1.0)) - periods / 2, d)
    return wrapped


def distance(p1: np.ndarray, p2: np.ndarray, context: Context) -> np.ndarray:
    """Eq. (1): weighted Euclidean distance in ``context``; shape is the broadcast shape minus d."""
    d = differences(p1, p2, context.domain.period_vector())
    return np.sqrt(np.sum(context.vector() * d * d, axis=-1))


def discrete_mismatch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance contribution of discrete dimensions: 0 where the constants agree, 1 where not.

    ``a`` and ``b`` are arrays of symbols of shapes (..., k) that broadcast together.
    """
    return (np.asarray(a, dtype=object) != np.asarray(b, dtype=object)).astype(float)


@dataclass(frozen=True)
class Prototype:
    """A named point of a domain with a context and a radius (membership: distance <= radius)."""

    name: str
    context: Context
    centre: tuple[float, ...]
    radius: float = 1.0

    @property
    def domain(self) -> Domain:
        return self.context.domain

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of points (shape (d,) or (m, d)) to the prototype, in this context."""
        return distance(np.asarray(points, dtype=float), np.asarray(self.centre), self.context)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Membership of each point: distance <= radius (a hyper-sphere/ellipsoid)."""
        return self.distance(points) <= self.radius


def nearest_prototype(points: np.ndarray, prototypes: Iterable[Prototype]) -> tuple[list[str], np.ndarray]:
    """Nearest-prototype classification (a Voronoi tessellation of the domain).

    ``points`` has shape (m, d) in the prototypes' shared domain. Returns the name of the
    nearest prototype per point and the distances to it (shape (m,)). All prototypes must
    share one domain; each is measured in its own context.
    """
    protos = list(prototypes)
    if not protos:
        raise ValueError("nearest_prototype needs at least one prototype")
    if any(p.domain.dims != protos[0].domain.dims for p in protos):
        raise ValueError("prototypes for nearest-prototype classification must share a domain")
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    dists = np.stack([p.distance(pts) for p in protos], axis=1)  # (m, n_protos)
    best = np.argmin(dists, axis=1)
    return [protos[i].name for i in best], dists[np.arange(len(pts)), best]
