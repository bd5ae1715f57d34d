"""Perception: what the camera's recording says happened, before any concept is learned.

``keyframes`` finds the moments an object's motion changes (with ``keyframe_params``), ``knoxels``
turns each into a point of the conceptual space, and ``colour`` grounds pixels in the focal
colours of ``focal_colours.csv``.
"""
