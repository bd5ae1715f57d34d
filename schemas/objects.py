"""What the robot knows or perceives of each object: per demonstration, and in a scene."""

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
    r: Series[float] = col("perceived colour, red channel as the camera sees it [0, 1]", ge=0, le=1)
    g: Series[float] = col("perceived colour, green channel [0, 1]", ge=0, le=1)
    b: Series[float] = col("perceived colour, blue channel [0, 1]", ge=0, le=1)


class Objects(_ObjectKnowledge):
    """Per demonstration and object: known properties and the perceived colour (no position)."""

    demo: Series[int] = col("demonstration index, 0-based", ge=0)


class Scene(_ObjectKnowledge):
    """A scene as the robot perceives it (reproduction: before or after execution).

    Positions are camera measurements averaged over several frames; colours are perceived.
    """

    x: Series[float] = col("perceived centre, world frame (m)")
    y: Series[float] = col("perceived centre, world frame (m)")
    z: Series[float] = col("perceived centre, world frame (m)")
