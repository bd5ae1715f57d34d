"""Evaluation: whether a run did what its scenario asked, over one run and over many.

``outcome`` and ``judge`` judge a run, ``generate`` makes scenario families, ``sweep`` and
``sweep_history`` run and compare regression sweeps.
"""
