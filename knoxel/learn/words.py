"""Concepts in words: each concept as a natural English instruction.

Wording scheme. An object description is built from its property constants:
- when the class (``instance_of``) is known it names the object ("bright pallet", from
  ``bright_pallet``) and its colour and shape are not said: they are implied by the class
  (docs/design/projection-search.md, "Redundant target properties": one pallet of a class has a constant colour and
  shape too, and "a yellow pallet bright pallet" would not read naturally);
- otherwise the shape is the noun ("cube", "pallet"), or "object" when the shape is not a
  concept property, and the colour is its adjective ("yellow object", "blue cube").
Sentences: ``on`` "Put every S on a T.", ``in`` "Put every S into a T.", ``at`` "Put every S
at (x, y) on its desk." with the place in metres relative to the desk origin.
"""

from __future__ import annotations

from typing import Mapping

_VOWELS = "aeiou"


def describe(props: Mapping[str, str]) -> str:
    """Noun phrase (without article) of an object with these property constants."""
    cls = props.get("instance_of")
    if cls:
        return str(cls).replace("_", " ")
    noun = str(props["shape"]).replace("_", " ") if props.get("shape") else "object"
    colour = props.get("color")
    return f"{colour} {noun}" if colour else noun


def article(phrase: str) -> str:
    return "an" if phrase[:1].lower() in _VOWELS else "a"


def concept_words(relation: str, source: Mapping[str, str], target: Mapping) -> str:
    """The instruction for a concept (``source``/``target`` as in the ``Concepts`` table)."""
    s = describe(source)
    if relation == "at":
        x, y = target["place"]
        height = float(target.get("height", 0.0))
        if abs(height) >= 0.005:  # said in cm; below half a cm it is standing on the desk
            return f"Put every {s} at ({x:.2f}, {y:.2f}), {height * 100:.0f} cm above its desk top."
        return f"Put every {s} at ({x:.2f}, {y:.2f}) on its desk."
    t = describe(target)
    preposition = {"on": "on", "in": "into"}.get(relation, relation)
    return f"Put every {s} {preposition} {article(t)} {t}."
