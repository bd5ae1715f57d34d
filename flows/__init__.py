"""Prefect flows: learn (demonstrations -> concepts), reproduce (concepts + new scene ->
outcome), run (both), stage (one stage alone)."""
