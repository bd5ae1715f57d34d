"""Knoxels: one point in the conceptual space per key event (paper sections 4.6-4.7).

A key event is a (source, target) pair at a key frame; the workdesk origin is a virtual
target (``target_kind == "origin"``, its property columns hold ``ORIGIN``).

Property dimensions are discrete constants (grounded symbols). In distances a property
dimension contributes 0 when the two constants are equal and 1 (times its weight) when they
differ; see ``knoxel.space``.
"""

from pandera.typing import Series

from knoxel.schemas._base import Table, col

PROPERTIES = ["color", "shape", "instance_of"]
RELATION_DIMENSIONS = ["dx", "dy", "dz", "gap_z", "ix", "iy", "iz"]
ORIGIN = "origin"


class Knoxels(Table):
    knoxel_id: Series[int] = col("row id, unique in the table", ge=0)
    demo: Series[int] = col("demonstration index", ge=0)
    keyframe: Series[int] = col("key frame index within the demonstration", ge=0)
    source_id: Series[str] = col("the manipulated object")
    target_id: Series[str] = col("the other object, or 'origin:<desk>' for the workdesk origin")
    target_kind: Series[str] = col("object | origin", isin=["object", ORIGIN])
    src_color: Series[str] = col("source colour constant (nearest HSV prototype)")
    src_shape: Series[str] = col("source shape constant")
    src_instance_of: Series[str] = col("source class constant")
    tgt_color: Series[str] = col("target colour constant; 'origin' for the desk origin")
    tgt_shape: Series[str] = col("target shape constant; 'origin' for the desk origin")
    tgt_instance_of: Series[str] = col("target class constant; 'origin' for the desk origin")
    dx: Series[float] = col("source centre minus target centre, world x (m)")
    dy: Series[float] = col("source centre minus target centre, world y (m)")
    dz: Series[float] = col("source centre minus target centre, world z (m)")
    gap_z: Series[float] = col("source bottom minus target top (m); 0 when resting on it, negative when inside")
    ix: Series[float] = col("fraction of the source's x extent that overlaps the target's x extent [0, 1]", ge=0, le=1.000001)
    iy: Series[float] = col("fraction of the source's y extent overlapping the target's [0, 1]", ge=0, le=1.000001)
    iz: Series[float] = col("fraction of the source's z extent overlapping the target's [0, 1]", ge=0, le=1.000001)
