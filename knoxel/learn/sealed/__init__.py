"""The sealed learner: the learning stages (keyframes to concepts) run in a spawned process
that is handed their declared input tables and parameters, and nothing else.

``runner`` is the pipeline's side (one child process per flow run, reused by the stages);
``child`` and ``guard`` are the child's side: a clean ``sys.argv``, a fresh working directory,
an environment without knoxel's or Prefect's paths, and imports of the simulator, the scenario
loader, the store, planning, execution and Prefect refused. The stages' code is one module
each here (``keyframes``, ``knoxels``, ``projections``, ``clusters``, ``concepts``): a function
of a ``BlindContext`` (``knoxel.blindfold``) that returns its output tables, which the parent
writes to the store. ``tests/guarantees/test_sealed_learner.py`` checks all of it.
"""
