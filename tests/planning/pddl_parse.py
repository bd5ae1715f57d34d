"""Parse written PDDL with the independent ``pddl`` package.

pddl 0.5's problem parser has two gaps for quantified goals (its domain parser has neither):
it checks goal formulas against requirements it never reads from the problem (its inner
domain transformer starts empty: "missing :disjunctive-preconditions" although the problem
declares it), and it has no rule for the variable list of ``forall``/``exists`` in a goal
("'Tree' object is not iterable"). This transformer hands both to the domain transformer
the package already uses for goals; the grammar and everything else are the package's own.
"""

from __future__ import annotations

from pathlib import Path

import pddl
from pddl.parser.problem import ProblemParser, ProblemTransformer


class _Transformer(ProblemTransformer):
    def requirements(self, args):
        self._domain_transformer.requirements(args)
        return super().requirements(args)

    def typed_list_variable(self, args):
        return self._domain_transformer.typed_list_variable(args)

    def type_def(self, args):
        return self._domain_transformer.type_def(args)


class _Parser(ProblemParser):
    transformer_cls = _Transformer


def parse(domain_text: str, problem_text: str, tmp_path: Path):
    (tmp_path / "domain.pddl").write_text(domain_text)
    (tmp_path / "problem.pddl").write_text(problem_text)
    domain = pddl.parse_domain(tmp_path / "domain.pddl")
    problem = _Parser()((tmp_path / "problem.pddl").read_text())
    return domain, problem
