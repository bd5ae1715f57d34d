"""Parse written PDDL with the independent ``pddl`` package.

pddl 0.5's problem parser has two gaps for quantified goals (its domain parser has neither):
it checks goal formulas against requirements it reads only from the problem file (its inner
domain transformer starts empty), although by PDDL a problem's requirements are those of the
domain it names; and it has no rule for the variable list of ``forall``/``exists`` in a goal
("'Tree' object is not iterable"). This transformer starts from the named domain's
requirements and hands the variable lists to the domain transformer the package already
uses for goals; the grammar and everything else are the package's own.
"""

from __future__ import annotations

from pathlib import Path

import pddl
from pddl.parser.problem import ProblemParser, ProblemTransformer
from pddl.requirements import _extend_domain_requirements


class _Transformer(ProblemTransformer):
    domain_requirements: frozenset = frozenset()

    def __init__(self) -> None:
        super().__init__()
        self._domain_transformer._requirements = set(self.domain_requirements)
        self._domain_transformer._extended_requirements = _extend_domain_requirements(set(self.domain_requirements))

    def requirements(self, args):
        self._domain_transformer.requirements(args)
        return super().requirements(args)

    def typed_list_variable(self, args):
        return self._domain_transformer.typed_list_variable(args)

    def type_def(self, args):
        return self._domain_transformer.type_def(args)


def parse(domain_text: str, problem_text: str, tmp_path: Path):
    (tmp_path / "domain.pddl").write_text(domain_text)
    (tmp_path / "problem.pddl").write_text(problem_text)
    domain = pddl.parse_domain(tmp_path / "domain.pddl")
    transformer = type("_ForDomain", (_Transformer,), {"domain_requirements": frozenset(domain.requirements)})
    parser = type("_Parser", (ProblemParser,), {"transformer_cls": transformer})
    problem = parser()((tmp_path / "problem.pddl").read_text())
    return domain, problem
