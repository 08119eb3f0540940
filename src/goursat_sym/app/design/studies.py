"""Design studies the paper does not make, as problems: the banana of maximal opening per unit energy.

:func:`opening_per_energy_problem` is the study of docs/paper.md ("Design: maximal opening per unit
energy at fixed volume"): over (R1, alpha1, alpha2, b, d) within :data:`BOUNDS`, maximise the
normalised opening Delta S(h) / Vol^(2/3) per unit total energy E(h), at the volume of the
paper's three-arc shell (:data:`PAPER_SHELL`, tangent fold), c and v0 fixed, and the
deformation fixed at h = 0.5 h_max of the start (an absolute h: a shell with a larger d has a
larger h_max, so the same h is a smaller share of it).  The built-in scene
``opening_per_energy`` is the same problem (``goursat-sym optimize opening_per_energy``).

>>> p = opening_per_energy_problem()
>>> p.variable_names, str(p.objective), str(p.constraints[0]), round(p.h, 6)
(('R1', 'alpha1', 'alpha2', 'b', 'd'), 'maximize opening_normalised / energy', 'volume == start', 0.266695)
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from .problem import Constraint, DesignProblem, Expr, Objective, Variable, start_h_max

__all__ = ["PAPER_SHELL", "BOUNDS", "H_FRACTION", "opening_per_energy_problem"]

#: The paper's three-arc shell (section 3), the start of the studies (a banana; the fold is the study's).
PAPER_SHELL: Mapping[str, float] = MappingProxyType(
    {"R1": 1.0, "alpha1": 0.7752, "alpha2": 0.5, "b": 1.0, "c": 10.0, "d": 10.0, "v0": 0.94}
)

#: Bounds of the study: about the paper's shell (R1 = 1, alpha = (0.7752, 0.5), b = 1, d = 10).
BOUNDS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"R1": (0.7, 1.5), "alpha1": (0.6, 1.0), "alpha2": (0.3, 0.7), "b": (0.5, 2.0), "d": (7.0, 14.0)}
)
#: The fixed deformation, as a share of the start's h_max.
H_FRACTION = 0.5


def opening_per_energy_problem(
    bounds: Mapping[str, tuple[float, float]] = BOUNDS,
    h_fraction: float = H_FRACTION,
    rtol: float = 1e-10,
    method: str = "SLSQP",
    gradient_tol: float = 1e-8,
) -> DesignProblem:
    """The study's problem: max (Delta S / Vol^(2/3)) / E at Vol = Vol(start), h = h_fraction h_max(start).

    ``gradient_tol`` 1e-8 (the default of a problem is 1e-6) is what the gradients resolve with room to
    spare: at rtol 1e-10 their estimated error is 4e-11 (:mod:`.accuracy`), 250 times smaller.  SLSQP
    alone stops between 8e-12 and 6e-8 depending on the last bits of the start (or of the CPU); the
    Newton polish of :func:`~.nlp.minimise` takes the rest from the gradients.
    """
    start = {**PAPER_SHELL, "fold": "tangent"}
    return DesignProblem(
        family="banana",
        start=start,
        h=h_fraction * start_h_max("banana", start),
        variables=tuple(Variable(n, *bounds[n]) for n in bounds),
        objective=Objective(Expr("opening_normalised", "energy"), "maximize"),
        constraints=(Constraint(Expr("volume")),),
        rtol=rtol,
        method=method,
        gradient_tol=gradient_tol,
    )
