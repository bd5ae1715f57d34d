"""The Panda as the simulator loads it: pybullet_data's URDF, drawn with its collision meshes.

pybullet_data's Panda draws each link with a detailed visual mesh (9 MB of OBJ, about 25 times
the triangles of its collision meshes). The desk cameras render the robot in every frame it
overlaps an object, and TinyRenderer's cost is mostly those triangles; loading them took 3.8 s
per world against 0.4 s. So the robot is drawn with its collision meshes, which are its
physical outline: the camera sees the robot as the physics has it, the joints, links,
inertias and collision shapes are those of pybullet_data's file unchanged.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from functools import lru_cache
from pathlib import Path

import pybullet_data

SOURCE = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"


def plain_urdf_text(source: str, meshes: Path) -> str:
    """``source`` (panda.urdf) with every visual mesh replaced by the link's collision mesh, paths absolute."""
    text = re.sub(r"package://meshes/visual/(\w+)\.obj", r"package://meshes/collision/\1.obj", source)
    return text.replace("package://meshes/", f"{meshes.as_posix()}/")


@lru_cache(maxsize=1)
def panda_urdf() -> str:
    """Path of the plain Panda URDF, written once per pybullet_data install (atomically: workers race)."""
    text = plain_urdf_text(SOURCE.read_text(), SOURCE.parent / "meshes")
    folder = Path(tempfile.gettempdir()) / f"knoxel-panda-{hashlib.sha256(text.encode()).hexdigest()[:12]}"
    path = folder / "panda.urdf"
    if path.exists() and path.read_text() == text:
        return str(path)
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".urdf")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return str(path)
