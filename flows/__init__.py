"""Prefect flows: run (the whole chain for one scenario), stage (one stage alone),
learn-recording (the learning stages on a stored recording), sweep."""
