"""Design with exact gradients: optimise the banana seedpod shell on the ``grad=True`` API (issue 15).

A :class:`DesignProblem` (frozen, checked when built) names the free coordinates among
``R1, alpha1, alpha2, b, c, d, v0, h`` with bounds, an objective (a quantity of
:data:`QUANTITIES` or a ratio of two, minimised or maximised) and constraints; :func:`solve`
runs SciPy's SLSQP (or trust-constr) on the exact Jacobians and returns a
:class:`DesignResult` with its KKT report (:func:`kkt_check`, usable on any point).  A scene's
``[design]`` table builds the problem (:mod:`goursat_sym.app.scene.design_table`),
``goursat-sym optimize SCENE`` solves it.

Modules: :mod:`.problem` (the dataclasses), :mod:`.evaluate` (quantities and gradients at a
point, cached), :mod:`.nlp` (the generic minimisation, scaled, with a restoration step),
:mod:`.kkt` (the optimality check), :mod:`.accuracy` (the gradient's accuracy, the tolerance it
certifies), :mod:`.polish` (a Newton step on the active set from gradients alone), :mod:`.solve`
(problem -> NLP), :mod:`.result`,
:mod:`.fig4d` (the paper's Fig. 4d solve on exact Jacobians), :mod:`.studies` (the study of docs/paper.md:
the banana of maximal opening per unit energy at fixed volume).
"""

from __future__ import annotations

from . import evaluate
from .evaluate import ShellEvaluator
from .kkt import KKTReport, constraint_residual, kkt_check
from .nlp import NLP, NLPSolution, minimise
from .problem import (
    COORDINATES,
    METHODS,
    PAPER_SHELL,
    PARAMETERS,
    QUANTITIES,
    Constraint,
    DesignProblem,
    Expr,
    Objective,
    Variable,
    h_max_of,
)
from .result import DesignResult, write_result
from .solve import solve

__all__ = [
    "COORDINATES", "METHODS", "PAPER_SHELL", "PARAMETERS", "QUANTITIES", "Constraint", "DesignProblem", "Expr",
    "Objective", "Variable", "h_max_of", "ShellEvaluator", "KKTReport", "constraint_residual", "kkt_check", "NLP",
    "NLPSolution", "minimise", "DesignResult", "write_result", "solve", "evaluate",
]
