"""``python -m knoxel.learn.sealed``: the sealed learner's process (``serve``)."""

from knoxel.learn.sealed.serve import main

main()
