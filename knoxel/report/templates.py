"""The Jinja2 environment of the HTML reports: templates shipped in ``knoxel/report/templates``."""

from __future__ import annotations

import base64
import json
import re
from functools import lru_cache
from typing import Any

import jinja2

# Read by this package's renderers: part of the code version of the stages that write reports (tasks._code).
PACKAGE_DATA = ("templates/base.html", "templates/_macros.html", "templates/run.html", "templates/sweep.html")

_SCHEME_LIKE = re.compile(r"(?i)(htt)(p)")


def data_uri(mime: str, data: bytes) -> str:
    """A base64 data URI. Base64 text can spell "http" by chance; a newline is put into any
    such run so that the page holds no URL-like text at all (the URL parser removes every
    newline from a URL before decoding, so the image is the same)."""
    b64 = base64.b64encode(data).decode("ascii")
    return f"data:{mime};base64,{_SCHEME_LIKE.sub(lambda m: m.group(1) + chr(10) + m.group(2), b64)}"


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("knoxel.report", "templates"),
        autoescape=True,  # every value is text to show, never markup
        undefined=jinja2.StrictUndefined,  # a name the renderer did not pass is an error, not a blank
        finalize=lambda v: "" if v is None else v,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["json"] = json.dumps
    env.filters["g"] = lambda v: format(v, "g")
    return env


def render(template: str, **context: Any) -> str:
    return environment().get_template(template).render(**context)
