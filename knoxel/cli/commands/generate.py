"""`knoxel generate`: a suite of scenario files drawn from concept families (``knoxel.evaluation.generate``).

    knoxel generate --out scenarios/generated --count 24 --seed 1 [--families tower,sort_colour]

Deterministic: the same options write the same files, and ``scenario.schema.json`` beside them
(what `knoxel schema scenario` prints), which their first line names for editors. Every file's
``expect`` is checked before it is written; ``knoxel sweep DIR --seeds 1`` runs the folder as a suite.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from knoxel.cli.commands import flag

# Beside the files, named on their first line for the YAML language server: a path relative to
# the file works in any editor wherever the folder is (moved, copied, outside any checkout, from an
# installed knoxel that ships no docs/), and it is the schema of the knoxel that checked the files.
SCHEMA_FILE = "scenario.schema.json"


def register(app: typer.Typer) -> None:
    @app.command()
    def generate(out: Optional[Path] = typer.Option(None, "--out", help="the folder to write the scenario files into "
                                                    "(required unless --list)"),
                 count: int = typer.Option(12, "--count", help="how many scenarios (families taken in turn)"),
                 seed: int = typer.Option(1, "--seed", help="the seed every draw derives from"),
                 families: Optional[str] = typer.Option(None, "--families",
                                                        help="comma list of families (default: all; see --list)"),
                 list_: bool = flag("--list", "list the families and exit"),
                 debug: bool = flag("--debug", "show tracebacks")) -> None:
        """Write COUNT generated scenarios (the format of docs/scenarios.md, with `family:`) into OUT."""
        from knoxel.cli import out as console, reported

        with reported(debug):
            from knoxel.evaluation import generate as g
            from knoxel.errors import InputError

            if list_:
                for name, fn in g.FAMILIES.items():
                    console.print(name, highlight=False)
                return
            if out is None:
                raise InputError("--out: the folder to write the scenarios into is required (only --list needs none)")
            if count < 1:
                raise InputError(f"--count {count}: must be at least 1")
            try:
                names = g.parse_families(families)
            except ValueError as e:
                raise InputError(str(e)) from None
            if out.exists() and not out.is_dir():
                raise InputError(f"--out {out}: exists and is not a folder")
            docs = g.generate_suite(names, count, seed)
            paths = g.write_suite(docs, out, header=f"# yaml-language-server: $schema={SCHEMA_FILE}\n")
            from knoxel.cli.commands.schema import schema_text

            (out / SCHEMA_FILE).write_text(schema_text(), encoding="utf-8")
            by_family: dict[str, int] = {}
            for d in docs:
                by_family[d["family"]] = by_family.get(d["family"], 0) + 1
            console.print(f"wrote {len(paths)} scenarios to {out}: "
                          + ", ".join(f"{k} {v}" for k, v in by_family.items()), highlight=False, soft_wrap=True)
