"""The HTML reports are Jinja2 templates shipped in the package: every value is escaped, every template declared."""

from __future__ import annotations

from html.parser import HTMLParser
from importlib import resources

import pytest
from jinja2 import UndefinedError

from knoxel.report import templates
from knoxel.report.sweep import render


def _sweep_data(name: str) -> dict:
    rate = dict(pass_rate=0.5, passed=1, runs=2)
    return dict(
        passed=1, runs=2, version="v1", created="2026-01-01", changes={},
        history=[dict(version="v1", created="2026-01-01", passed=1, runs=2, scenarios={name: 0.5})],
        scenarios=[dict(scenario=name, family=None, **rate)], families=[], seeds=[dict(seed=1, **rate)],
        failed=[dict(scenario=name, seed=1, stage="plan", reason="a < b & c", verdict={"goal_satisfied": False})],
        rows=[dict(scenario=name, seed=1, error="", formulas=None, plan_cost=None, seconds=1.0,
                   stage_seconds='{"plan": 0.5}', data_dir="/x")],
        stage_seconds={"plan": dict(total=0.5, mean=0.5, max=0.5, runs=1)})


class _Text(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.text = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)

    def handle_data(self, data):
        self.text.append(data)


def test_values_are_escaped_not_markup():
    page = render(_sweep_data("<script>x</script>"), "/tmp/d", {}, {})
    parsed = _Text()
    parsed.feed(page)
    assert "script" not in parsed.tags
    text = "".join(parsed.text)
    assert "<script>x</script>" in text and "a < b & c" in text  # shown as text, as given
    assert "goal_satisfied" in text and "no report" in text


def test_a_name_the_renderer_did_not_pass_is_an_error():
    with pytest.raises(UndefinedError):
        templates.render("sweep.html", data=_sweep_data("a"))


def test_every_template_is_shipped_and_declared_as_package_data():
    shipped = {f"templates/{p.name}" for p in resources.files("knoxel.report").joinpath("templates").iterdir()
               if p.name.endswith(".html")}
    assert {"templates/run.html", "templates/sweep.html"} <= shipped
    assert set(templates.PACKAGE_DATA) == shipped
