"""Shared pieces of the table schemas: every table is strict (no unknown columns) and coerced."""

import pandera.pandas as pa


class Table(pa.DataFrameModel):
    class Config:
        strict = True
        coerce = True


def col(description: str, **checks):
    """A column: its meaning and unit in words, plus pandera checks (ge=..., isin=..., nullable=...)."""
    return pa.Field(description=description, **checks)
