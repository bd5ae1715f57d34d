"""Import pybullet without its "pybullet build time" banner, which its C code prints to stderr.

The simulator's modules take pybullet from here (``from knoxel.sim._quiet import pybullet as p``).

The banner would otherwise precede every one-line error message of the CLI.
"""

import os
import sys


def import_pybullet_quietly() -> None:
    if "pybullet" in sys.modules:
        return
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


import_pybullet_quietly()
import pybullet  # noqa: E402  (already loaded, silently: modules import pybullet from here)
