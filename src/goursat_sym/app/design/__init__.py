"""Design with exact gradients: optimise any family of shells on its exact gradients.

A :class:`DesignProblem` (frozen, checked when built) names a family (a registered name, the default one, a parametric
``GoursatSurface`` or a :class:`~goursat_sym.model.families.Family`), the free coordinates among
its differentiable parameters and h with bounds, an objective (one of the family's quantities with
an exact gradient, or a ratio of two, minimised or maximised) and constraints; :func:`solve` runs
SciPy's SLSQP (or trust-constr) on the exact Jacobians and returns a :class:`DesignResult` with its
KKT report (:func:`kkt_check`, usable on any point).  A scene's ``[design]`` table builds the
problem (:mod:`goursat_sym.app.scene.design_table`), ``goursat-sym optimize SCENE`` solves it.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)",
...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
>>> r = solve(DesignProblem(family=s, h=Variable("h", 1.0, 1.5), objective=Objective(Expr.parse("energy")),
...                         gradient_tol=1e-10))
>>> r.status, round(r.x["h"], 9)                     # where dE/dh = 0: the README surface's energy minimum
('optimal', 1.251613455)

Modules: :mod:`.problem` (the dataclasses), :mod:`.evaluate` (quantities and gradients at a
point, cached), :mod:`.nlp` (the generic minimisation, scaled, with a restoration step),
:mod:`.kkt` (the optimality check), :mod:`.accuracy` (the gradient's accuracy, the tolerance it
certifies), :mod:`.polish` (a Newton step on the active set from gradients alone), :mod:`.solve`
(problem -> NLP), :mod:`.result`; the paper's studies: :mod:`.fig4d` (Fig. 4d's solve on exact
Jacobians), :mod:`.studies` (the shell of maximal opening per unit energy at fixed volume).
"""

from __future__ import annotations

from . import evaluate
from .evaluate import ShellEvaluator
from .kkt import KKTReport, constraint_residual, kkt_check
from .nlp import NLP, NLPSolution, minimise
from .problem import METHODS, Constraint, DesignProblem, Expr, Objective, Variable, start_h_max
from .result import DesignResult, write_result
from .solve import solve
from .studies import PAPER_SHELL

__all__ = [
    "METHODS",
    "PAPER_SHELL",
    "Constraint",
    "DesignProblem",
    "Expr",
    "Objective",
    "Variable",
    "start_h_max",
    "ShellEvaluator",
    "KKTReport",
    "constraint_residual",
    "kkt_check",
    "NLP",
    "NLPSolution",
    "minimise",
    "DesignResult",
    "write_result",
    "solve",
    "evaluate",
]
