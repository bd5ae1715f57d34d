"""A tracker's frames file as delivered to ``knoxel import``: what each column and row must hold.

``RecordedFrames`` checks the raw table (as read from CSV or Parquet, nothing coerced), ``Tracks``
the typed table before it is sorted; ``knoxel.store.recordings`` turns a failure into the file's row
(CSV line) and column. A column's meaning and unit are ``Frames``'s.
"""

import numpy as np
import pandas as pd
import pandera.pandas as pa

from knoxel.schemas.frames import Frames

# check name -> what the value must be (the error message says "<value> is not <this>")
NEEDS = {
    "whole number": "a whole number >= 0",
    "seconds": "a number of seconds >= 0",
    "finite": "a finite number (m)",
}


def _number(s: pd.Series) -> np.ndarray:
    return pd.to_numeric(s, errors="coerce").astype(float).to_numpy()


def _named(s: pd.Series) -> pd.Series:
    return s.astype(str).str.strip() != ""


def _whole(s: pd.Series) -> pd.Series:
    v = _number(s)
    return pd.Series(np.isfinite(v) & (v % 1 == 0) & (v >= 0), index=s.index)


def _seconds(s: pd.Series) -> pd.Series:
    v = _number(s)
    return pd.Series(np.isfinite(v) & (v >= 0), index=s.index)


def _finite(s: pd.Series) -> pd.Series:
    return pd.Series(np.isfinite(_number(s)), index=s.index)


def _increases(column: str):
    def check(df: pd.DataFrame) -> pd.Series:
        return ~(df.groupby(["demo", "object_id"], sort=False)[column].diff() <= 0)  # NaN (first row) passes
    return pa.Check(check, name=f"{column} increases")


_RULE = {"demo": ("whole number", _whole), "frame": ("whole number", _whole), "time": ("seconds", _seconds),
         "object_id": ("not empty", _named), "x": ("finite", _finite), "y": ("finite", _finite), "z": ("finite", _finite)}

# The raw frames file: exactly the Frames columns, no empty cell, numbers where numbers belong.
# No dtype is required (a CSV column with a typo in one cell reads as text): the checks read values.
RecordedFrames = pa.DataFrameSchema(
    {c: pa.Column(None, pa.Check(rule, name=name), description=f"as Frames.{c}") for c, (name, rule) in _RULE.items()},
    strict=True, coerce=False, name="RecordedFrames",
)

# The typed frames in file order: one row per object and frame; per object, frame and time increase.
Tracks = pa.DataFrameSchema(
    Frames.to_schema().columns, checks=[_increases("frame"), _increases("time")], strict=True, coerce=True,
    unique=["demo", "frame", "object_id"], report_duplicates="exclude_first", name="Tracks",
)
