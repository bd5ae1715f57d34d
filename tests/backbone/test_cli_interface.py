"""Issue 20 point 5: the sub-commands use the CLI's public interface, and one handler
(``knoxel.cli.reported``) turns a fault into one line and an exit code."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from tests.support import ROOT, knoxel_cli

CLI = ROOT / "knoxel" / "cli"


def _private_uses(path: Path) -> list[str]:
    """Private names of knoxel.cli a module imports or reads (``from knoxel.cli import _x``, ``cli._x``)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module == "knoxel.cli":
            found += [f"line {node.lineno}: {a.name}" for a in node.names if a.name.startswith("_")]
        elif (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
              and isinstance(node.value, ast.Name) and node.value.id == "cli"):
            found.append(f"line {node.lineno}: cli.{node.attr}")
    return found


def test_the_commands_use_no_private_helper_of_the_cli():
    modules = sorted((CLI / "commands").glob("*.py"))
    assert len(modules) > 5
    assert {m.name: _private_uses(m) for m in modules if _private_uses(m)} == {}


def test_the_check_sees_a_private_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from knoxel.cli import _fail, out\nimport knoxel.cli as cli\ncli._connect()\n")
    assert _private_uses(bad) == ["line 1: _fail", "line 3: cli._connect"]


def _handlers(path: Path) -> int:
    """`except` clauses that catch every Exception and end there (what only ``reported`` should
    do); one that raises another error in its place (a message made an ``InputError``) is no handler."""
    count = 0
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ExceptHandler) and node.type is not None:
            names = node.type.elts if isinstance(node.type, ast.Tuple) else [node.type]
            translates = any(isinstance(n, ast.Raise) and n.exc is not None for n in ast.walk(node))
            count += any(isinstance(n, ast.Name) and n.id == "Exception" for n in names) and not translates
    return count


def test_one_handler_ends_the_commands():
    """Besides ``reported``, catch-all handlers are left only where a fault is one scenario's
    line in `knoxel demo` and the command goes on with the next (they report it through
    ``line_and_code``, the one mapping from a fault to a line and a code)."""
    per_module = {p.relative_to(CLI).as_posix(): _handlers(p) for p in sorted(CLI.rglob("*.py"))}
    assert per_module.pop("__init__.py") == 1  # reported
    demo = per_module.pop("commands/demo.py")
    assert demo == 3 and "line_and_code" in (CLI / "commands" / "demo.py").read_text()
    assert {m: n for m, n in per_module.items() if n} == {}


def _app_raising(exc: BaseException) -> typer.Typer:
    from knoxel.cli import reported

    app = typer.Typer()

    @app.command()
    def fail(debug: bool = False) -> None:
        with reported(debug):
            raise exc

    @app.command()
    def other() -> None:  # two commands: typer then takes the command's name
        pass

    return app


@pytest.mark.parametrize("exc, code, line", [
    (ValueError("bad value"), 1, "knoxel: ValueError: bad value"),
    (__import__("knoxel.errors", fromlist=["InputError"]).InputError("no such file x.yaml"), 2,
     "knoxel: no such file x.yaml"),
])
def test_reported_makes_one_line_and_the_faults_code(exc, code, line):
    r = CliRunner().invoke(_app_raising(exc), ["fail"])
    assert (r.exit_code, r.output.strip()) == (code, line)


def test_reported_lets_the_command_lines_own_ending_through_and_debug_raise():
    r = CliRunner().invoke(_app_raising(typer.Exit(3)), ["fail"])
    assert r.exit_code == 3 and r.output == ""
    r = CliRunner().invoke(_app_raising(ValueError("bad value")), ["fail", "--debug"])
    assert isinstance(r.exception, ValueError)


def test_a_sub_commands_bad_input_is_one_line_and_exit_2(tmp_path):
    r = knoxel_cli("gc", "--data", str(tmp_path), "--keep", "0")
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.strip().splitlines() == ["knoxel: --keep 0: must be at least 1"]


def _raised_while_handling(signalled: BaseException) -> ValueError:
    """The error a signal can surface as: it lands inside a Prefect task run's set-up and the
    engine's crash handler fails in turn (seen in full `make test` runs, for SIGTERM and for SIGINT:
    "knoxel: ValueError: Task run is not set", exit 1)."""
    try:
        try:
            raise signalled
        except BaseException:
            raise ValueError("Task run is not set")
    except ValueError as e:
        return e


@pytest.mark.parametrize("signalled, code", [("SIGTERM", 128 + 15), ("SIGINT", 128 + 2)])
def test_an_error_raised_while_a_signal_ends_the_run_exits_with_the_shells_code(signalled, code):
    from prefect.exceptions import TerminationSignal

    raised = TerminationSignal(signal=15) if signalled == "SIGTERM" else KeyboardInterrupt()
    r = CliRunner().invoke(_app_raising(_raised_while_handling(raised)), ["fail"])
    assert (r.exit_code, r.output) == (code, "")


def test_the_same_error_without_a_signal_behind_it_is_a_bug():
    r = CliRunner().invoke(_app_raising(ValueError("Task run is not set")), ["fail"])
    assert (r.exit_code, r.output.strip()) == (1, "knoxel: ValueError: Task run is not set")
