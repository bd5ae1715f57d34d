"""Spatial relations between a source and a target object (sections 4.7, 4.8, 5.2).

The one place that computes the relation dimensions of a (source, target) pair and holds the
relation prototypes (``on``, ``in``; ``at`` has none), so "on" means the same thing to the
learner, the planner's initial state and the outcome check. The method: docs/design/relations.md.
"""

from __future__ import annotations

import numpy as np

from knoxel.space import Context, Domain, Prototype

ON_DOMAIN = Domain("on", ("dx", "dy", "gap_z"))
IN_DOMAIN = Domain("in", ("ix", "iy", "iz"))
AT_DOMAIN = Domain("at", ("dx", "dy", "dz"))
RELATION_DOMAINS = {d.name: d for d in (ON_DOMAIN, IN_DOMAIN, AT_DOMAIN)}

# Semi-axes of the prototype regions. The gap in z is tight (a block one layer higher has a
# gap of a whole block height, ~0.05 m); x/y tolerate a sloppy placement of ~3 cm.
ON = Prototype("on", Context.from_semi_axes(ON_DOMAIN, (0.03, 0.03, 0.012)), (0.0, 0.0, 0.0))
IN = Prototype("in", Context.from_semi_axes(IN_DOMAIN, (0.3, 0.3, 0.6)), (1.0, 1.0, 1.0))
PROTOTYPES = {"on": ON, "in": IN}

# The context in which absolute positions are compared: 3 cm counts as one unit.
AT_CONTEXT = Context.from_semi_axes(AT_DOMAIN, (0.03, 0.03, 0.03))
CONTEXTS = {"on": ON.context, "in": IN.context, "at": AT_CONTEXT}


def _overlap_fraction(c_s: np.ndarray, e_s: np.ndarray, c_t: np.ndarray, e_t: np.ndarray) -> np.ndarray:
    lo = np.maximum(c_s - e_s / 2, c_t - e_t / 2)
    hi = np.minimum(c_s + e_s / 2, c_t + e_t / 2)
    return np.clip(hi - lo, 0.0, None) / e_s


def relation_features(src_pos: np.ndarray, src_ext: np.ndarray, tgt_pos: np.ndarray, tgt_ext: np.ndarray) -> dict[str, np.ndarray]:
    """Relation dimensions of source/target pairs.

    Positions are object centres (m), extents full axis-aligned sizes (m); all arrays have
    shape (3,) or (m, 3) and broadcast. A point target (the workdesk origin) has extent 0.
    Returns a mapping dimension name -> array of shape () or (m,).
    """
    sp, se = np.asarray(src_pos, float), np.asarray(src_ext, float)
    tp, te = np.asarray(tgt_pos, float), np.asarray(tgt_ext, float)
    d = sp - tp
    gap = (sp[..., 2] - se[..., 2] / 2) - (tp[..., 2] + te[..., 2] / 2)
    inter = _overlap_fraction(sp, se, tp, te)
    return {
        "dx": d[..., 0], "dy": d[..., 1], "dz": d[..., 2], "gap_z": gap,
        "ix": inter[..., 0], "iy": inter[..., 1], "iz": inter[..., 2],
    }


def classify(features: dict[str, np.ndarray]) -> tuple[list[str | None], np.ndarray]:
    """The relation prototype each pair is a member of (nearest if several), else None.

    Returns the names (length m) and the distance to that prototype in radii (shape (m,),
    inf where there is none).
    """
    names = list(PROTOTYPES)
    dists = np.stack([
        np.atleast_1d(PROTOTYPES[n].distance(np.stack([np.atleast_1d(features[d]) for d in PROTOTYPES[n].domain.dims], axis=-1)))
        / PROTOTYPES[n].radius
        for n in names
    ], axis=1)
    best = np.argmin(dists, axis=1)
    best_d = dists[np.arange(len(best)), best]
    return [names[b] if dd <= 1.0 else None for b, dd in zip(best, best_d)], np.where(best_d <= 1.0, best_d, np.inf)
