"""What the robot knows or perceives of each object: per demonstration, and in a scene."""

from typing import Optional

from pandera.typing import Series

from knoxel.schemas._base import Table, col

SHAPES = ["cube", "cylinder", "prism", "pallet"]


class _ObjectKnowledge(Table):
    """Columns shared by both tables: known properties and the perceived colour."""

    object_id: Series[str] = col("object id")
    desk: Series[str] = col("id of the desk the object stands on (in a scene: is perceived at)")
    shape: Series[str] = col("known shape", isin=SHAPES)
    instance_of: Series[str] = col("known object class (the scenario's `class`, else the id)")
    size_x: Series[float] = col("known outer extent along the object's x (m)", gt=0)
    size_y: Series[float] = col("known outer extent along the object's y (m)", gt=0)
    size_z: Series[float] = col("known outer extent along z (m)", gt=0)
    capacity: Series["Int64"] = col("how many objects a pallet holds; null for other shapes", nullable=True, ge=1)
    r: Series[float] = col("perceived colour, red channel: median of the object's own visible pixels [0, 1]; "
                           "NaN when no camera saw it", ge=0, le=1, nullable=True)
    g: Series[float] = col("perceived colour, green channel [0, 1]; NaN when unseen", ge=0, le=1, nullable=True)
    b: Series[float] = col("perceived colour, blue channel [0, 1]; NaN when unseen", ge=0, le=1, nullable=True)


class Objects(_ObjectKnowledge):
    """Per demonstration and object: known properties and the perceived colour (no position)."""

    demo: Series[int] = col("demonstration index, 0-based", ge=0)


class Scene(_ObjectKnowledge):
    """A scene as the robot perceives it (reproduction: before or after execution).

    Positions are camera measurements averaged over the frames of a look the object was
    perceived in; an object the look did not perceive is where the robot last saw it (``seen``
    false); one never seen has no row. Colours are perceived.
    """

    x: Series[float] = col("perceived centre (of a prism: of its triangle), world frame (m); where last seen when not seen")
    y: Series[float] = col("perceived centre, world frame (m)")
    z: Series[float] = col("perceived centre, world frame (m)")
    # optional: a scene without them (eq. 2, a hand-built one) has every object seen now
    seen: Optional[Series[bool]] = col("the object was perceived in this look")
    last_seen: Optional[Series[float]] = col("simulated time of the look that last perceived it (s)", ge=0)
