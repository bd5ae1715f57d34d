"""Key frames and object manipulation units (paper section 4.5)."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class Omus(Table):
    """One row per object manipulation unit: a run of motion frames of one source object."""

    demo: Series[int] = col("demonstration index", ge=0)
    omu: Series[int] = col("OMU index within the demonstration, in time order", ge=0)
    source_id: Series[str] = col("the object that moved (largest travelled distance in the OMU)")
    t_start: Series[float] = col("first motion frame (s)", ge=0)
    t_end: Series[float] = col("last motion frame (s)", ge=0)
    key_time: Series[float] = col("time of the key frame: the first frame after the OMU (s)", ge=0)


class Keyframes(Table):
    """Per demonstration, key frame and object: the position averaged over n frames after it."""

    demo: Series[int] = col("demonstration index", ge=0)
    keyframe: Series[int] = col("key frame index within the demonstration (= its OMU index)", ge=0)
    frame: Series[int] = col("camera frame index of the key frame", ge=0)
    time: Series[float] = col("time of the key frame (s)", ge=0)
    object_id: Series[str] = col("object id")
    x: Series[float] = col("position averaged over the n frames from the key frame, world (m)")
    y: Series[float] = col("averaged position, world (m)")
    z: Series[float] = col("averaged position of the centre, world (m)")
    is_source: Series[bool] = col("this object is the OMU's source (the one that moved)")
