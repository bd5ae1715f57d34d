"""Shared pieces of the table schemas: every table is strict (no unknown columns) and coerced."""

import pandera.pandas as pa
from pandera.api.pandas import model as _pandas_model
from pandera.typing import Index, Series

# Building a model's schema, pandera asks every installed dataframe library for its Series and
# Index types (``pandera.typing.get_index_types``): dask is installed for the sweeps, and importing
# dask.dataframe for that answer took 1.4 s in every process that checks a table. These models are
# pandas models, so the answer is pandas' types (tests/guarantees/test_cheap_imports.py checks that
# no dask is imported and that a bad table is still refused).
_pandas_model.get_index_types = lambda: {Index}
_pandas_model.get_series_types = lambda: {Series}


class Table(pa.DataFrameModel):
    class Config:
        strict = True
        coerce = True


def col(description: str, **checks):
    """A column: its meaning and unit in words, plus pandera checks (ge=..., isin=..., nullable=...)."""
    return pa.Field(description=description, **checks)
