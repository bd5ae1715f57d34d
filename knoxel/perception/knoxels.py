"""Key events as knoxels: one point in the conceptual space per (source, target) pair (4.6-4.7).

At each key frame the OMU's source is paired with every other object at the same workdesk and
with the workdesk origin as a virtual target, so a desk with n objects gives n - 1 object
knoxels plus one origin knoxel per key frame. A knoxel's dimensions are the source's and the
target's properties (``schemas.knoxels.PROPERTIES``: colour, shape, class) and the relation
dimensions of ``knoxel.space.relations.relation_features`` (dx, dy, dz, gap_z, ix, iy, iz), computed
from the positions averaged at the key frame and the objects' known extents. The origin
target is a point (extent 0) whose property columns all hold ``ORIGIN``.

Colour is perceived: the camera's RGB is turned into HSV and grounded to the nearest focal
colour prototype (``knoxel.perception.colour.ground_colour``); shape and class are known constants.

How discrete property values take part in distances: a property dimension holds a grounded
constant (a symbol), not a number. Comparing two knoxels on it contributes 0 when the two
constants are equal and 1 when they differ, times the dimension's context weight, inside the
weighted Euclidean distance of eq. (1): ``dist**2 = sum_props w_p * [a_p != b_p] +
sum_rel w_r * (a_r - b_r)**2`` (``knoxel.space.discrete_mismatch`` gives the 0/1 terms). So
knoxels that agree on a property are not pulled apart by it at all, and any two different
constants (red vs. yellow as much as red vs. blue) are equally far apart: the constants carry
no order, the numeric HSV values behind a colour constant do not enter the knoxel space.
"""

from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from knoxel.perception.colour import ground_colour, rgb_to_hsv
from knoxel.space.relations import relation_features
from knoxel.schemas import Keyframes, Knoxels, Objects
from knoxel.schemas.knoxels import ORIGIN, RELATION_DIMENSIONS

DEFAULT_DESK_TOP_Z = 0.75


def ground_objects(objects: pd.DataFrame) -> pd.DataFrame:
    """The objects (an ``Objects`` or ``Scene`` table, anything with r, g, b columns) with the
    perceived colour's ``hue`` (turns), ``saturation``, ``value`` and grounded ``color``
    constant added. Rows and the other columns are unchanged."""
    missing = [c for c in ("r", "g", "b") if c not in objects.columns]
    if missing:
        raise ValueError(f"ground_objects needs columns r, g, b; missing {missing}")
    out = objects.copy()
    if out.empty:
        for c in ("hue", "saturation", "value"):
            out[c] = pd.Series(dtype=float)
        out["color"] = pd.Series(dtype=str)
        return out
    rgb = out[["r", "g", "b"]].to_numpy(float)
    hsv = np.atleast_2d(rgb_to_hsv(rgb))
    out["hue"], out["saturation"], out["value"] = hsv[:, 0], hsv[:, 1], hsv[:, 2]
    out["color"] = ground_colour(rgb)
    return out


def desk_origins(desks: Iterable, desk_top_z: float = DEFAULT_DESK_TOP_Z) -> dict[str, tuple[float, float, float]]:
    """desk id -> origin (x, y, z): the desk's xy centre on its top surface.

    ``desks`` are objects with ``id`` and ``xy`` (``knoxel.scenario.Desk``); the desk top height
    is a simulator parameter (``SimParams.desk_height``), so the caller passes it."""
    return {d.id: (float(d.xy[0]), float(d.xy[1]), float(desk_top_z)) for d in desks}


def build_knoxels(keyframes: pd.DataFrame, objects: pd.DataFrame,
                  desk_origins: Mapping[str, tuple[float, float, float]]) -> pd.DataFrame:
    """One knoxel per key event (schema ``Knoxels``).

    ``keyframes``: ``Keyframes`` (averaged positions, ``is_source`` marks the source);
    ``objects``: ``Objects`` (desk, known properties and extents, perceived RGB per demo);
    ``desk_origins``: desk id -> (x, y, z) of the desk's origin, the virtual target.
    Per key frame: the source paired with each other object of the same demonstration at the
    source's desk (ordered by id), then with that desk's origin.
    """
    keyframes = Keyframes.validate(keyframes)
    objs = ground_objects(Objects.validate(objects)).set_index(["demo", "object_id"])
    rows = []
    for (demo, kf), kd in keyframes.groupby(["demo", "keyframe"], sort=True):
        src_rows = kd[kd["is_source"]]
        if len(src_rows) != 1:
            raise ValueError(f"demo {demo} key frame {kf}: expected one source, found {len(src_rows)}")
        src = src_rows.iloc[0]
        if (demo, src["object_id"]) not in objs.index:
            raise ValueError(f"demo {demo}: source {src['object_id']!r} is not in the objects table")
        so = objs.loc[(demo, src["object_id"])]
        desk = so["desk"]
        if desk not in desk_origins:
            raise ValueError(f"demo {demo}: no origin given for desk {desk!r}")
        others = kd[~kd["is_source"]].sort_values("object_id")
        targets = []
        for t in others.itertuples(index=False):
            if (demo, t.object_id) not in objs.index:
                continue
            to = objs.loc[(demo, t.object_id)]
            if to["desk"] != desk:
                continue
            targets.append(dict(target_id=t.object_id, target_kind="object", tgt_color=to["color"],
                                tgt_shape=to["shape"], tgt_instance_of=to["instance_of"],
                                pos=(t.x, t.y, t.z), ext=(to["size_x"], to["size_y"], to["size_z"])))
        targets.append(dict(target_id=f"origin:{desk}", target_kind=ORIGIN, tgt_color=ORIGIN, tgt_shape=ORIGIN,
                            tgt_instance_of=ORIGIN, pos=tuple(desk_origins[desk]), ext=(0.0, 0.0, 0.0)))
        feats = relation_features(
            np.array([src["x"], src["y"], src["z"]], float), np.array([so["size_x"], so["size_y"], so["size_z"]], float),
            np.array([t["pos"] for t in targets], float), np.array([t["ext"] for t in targets], float))
        for i, t in enumerate(targets):
            rows.append({
                "demo": int(demo), "keyframe": int(kf), "source_id": src["object_id"],
                "target_id": t["target_id"], "target_kind": t["target_kind"],
                "src_color": so["color"], "src_shape": so["shape"], "src_instance_of": so["instance_of"],
                "tgt_color": t["tgt_color"], "tgt_shape": t["tgt_shape"], "tgt_instance_of": t["tgt_instance_of"],
                **{d: float(np.atleast_1d(feats[d])[i]) for d in RELATION_DIMENSIONS},
            })
    cols = list(Knoxels.to_schema().columns)
    df = pd.DataFrame(rows, columns=[c for c in cols if c != "knoxel_id"])
    df.insert(0, "knoxel_id", np.arange(len(df), dtype=int))
    return Knoxels.validate(df[cols])
