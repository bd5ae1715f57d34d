"""The Prefect service knoxel's flows run on.

``prefect_env`` sets Prefect's settings before Prefect is imported, ``prefect_server`` starts or
connects to the shared background server, ``prefect_supervisor`` stops it when idle, and
``orchestrator`` ends a command cleanly when the server is lost.
"""
