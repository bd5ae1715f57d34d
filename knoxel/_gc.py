"""The garbage collector and the objects that live as long as a process: imports, Prefect's server.

A full collection walks every tracked object. Importing Prefect (or its server), pandas and
pydantic makes ~10^6 of them, none of them garbage: collections during those imports took a
quarter of their CPU, and later full passes over them 6-13 % of the simulator's stages (execute
the most). ``gc.freeze`` moves them out of every later pass; frozen objects are still freed by their
reference counts, and cyclic garbage among them waits until they are unfrozen.
"""

from __future__ import annotations

import gc
from contextlib import contextmanager


@contextmanager
def paused_for_imports():
    """No collection while the block imports: what it makes is modules, classes and models, not garbage.
    (Not frozen after: a stage's ``older_objects_frozen`` would unfreeze them anyway.)"""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


@contextmanager
def older_objects_frozen():
    """While the block runs (a stage), full collections skip every object made before it; unfrozen after,
    so what became cyclic garbage meanwhile is collected. (Nested or in two threads at once, the first
    to end unfreezes all: the others only lose the saving.)"""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
