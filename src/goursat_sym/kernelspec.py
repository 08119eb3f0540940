"""The kernel families, each declared once (:data:`FAMILIES`): names, arguments, outputs, who needs them.

No SymPy, no Numba.  Every list of families (grid, gradient, shape, what an
output needs) is computed from the declarations; the expressions of a family
come from the builder of its group (``@builder`` in
:mod:`goursat_sym.symbolic.expressions`).

This is the contract between :mod:`goursat_sym.codegen` (which writes one
scalar function per piece and a driver loop for each family) and
:mod:`goursat_sym.runtime` (which calls the drivers and reads their output
columns by name).  Every generated module also records the outputs it was
written with (``OUTPUTS``), so the runtime never needs the generator.

Outputs (columns of the driver's ``out`` array):

* ``profile``: U1, U2, U1', U2', w = U1 U2' - U2 U1', P = U1^2 + U2^2,
  c2 = U1'^2 + U2'^2, U3.
* ``theta``: ``dtheta_u`` = |theta_u(h)| - |theta_u(0)| (cancellation-free),
  f = sqrt(P + h), f_u, ``f_theta_u_abs`` = f |theta_u(h)|, U3.
* ``meridian``: V1, V2, V1', V2', ``dz_v`` = sqrt(V2'^2 - h V1'^2) - V2'.
* ``forms`` / ``forms_rest``: E, F, G, L, M, N, W = sqrt(EG - F^2).
* ``curvature`` / ``curvature_rest``: K, H, k1, k2.
* ``normal`` / ``normal_rest``: the unit normal in the moving frame (e_r, e_theta, e_z).
* ``bending``: ``dH_sq_W`` = (Delta H)^2 W, ``ds_sq_W`` = (Delta s)^2 W with
  s = sqrt(H^2 - K), ``tr_AA_W`` = tr(A A) W and ``trA_sq_W`` = (tr A)^2 W
  with A = g^-1 Delta II (Koiter).
* ``normal_delta``: the rest normal n0 and n(h) - n0 (cancellation-free), moving frame.
* ``bending_dh`` (a gradient family): the h-derivatives of the four ``bending`` outputs,
  ``d_dH_sq_W`` = d(DH^2 W)/dh, ... (W is h-free): the density of the actuation force dE_b/dh.
* ``normal_dh`` (a gradient family): dn/dh of the frame components of the unit normal
  (the frame turns with theta(u, h); dot products at one u are unaffected).
* ``fold``: what the fold energy reads at a fold line, the ``normal_delta`` outputs and
  the (h-free) G; only the base of the sensitivity families below.
* Sensitivity families (``base`` and ``wrt`` set): the derivatives of every output of
  ``base`` with respect to ``wrt``, named ``<output>__<x>``: ``wrt="params"`` gives one
  column per output and free parameter p of the surface (``<output>__<p>``, parameter
  order of the module, so the columns depend on the surface: read them from the
  module's ``OUTPUTS``; ``bending_dp`` holds the outputs of the paper's density,
  ``koiter_dp`` those of Koiter's, so a gradient computes only what its model needs),
  ``"h"`` the h-derivatives and ``"u"`` the u-derivatives along one piece.  SymPy
  differentiates the base outputs in the jets, and the jets of each piece in p
  (:mod:`goursat_sym.symbolic.sensitivity`).

Gradient families (:data:`GRADIENT_FAMILIES`) are not part of a full model
(:data:`ALL_FAMILIES`, what ``families=None`` generates): they are derived and
compiled on the first call that asks for a derivative.

``*_rest`` families take tau = eps sign(w) instead of (h, eps) and contain
no sqrt(w^2), so they stay finite on tangency lines.

>>> FAMILIES["meridian"].outputs
('V1', 'V2', 'V1_1', 'V2_1', 'dz_v')
>>> normalise_families(["curvature", "curvature_rest"])
('profile', 'theta', 'meridian', 'curvature', 'curvature_rest')
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .errors import KernelError

__all__ = [
    "Family",
    "FAMILIES",
    "ALL_FAMILIES",
    "GRADIENT_FAMILIES",
    "GRID_FAMILIES",
    "SHAPE_FAMILIES",
    "USED_BY",
    "SENSITIVITY_FAMILIES",
    "NEEDS",
    "families_for",
    "family_outputs",
    "normalise_families",
    "STATUS_LIBM",
    "STATUS_MAYBE_NONFINITE",
    "JET_ORDER",
    "U_JETS",
    "V_JETS",
    "CHAINED_FAMILIES",
    "JET_FAMILIES",
    "chain_jets_of",
]


#: What a scene output (or any caller) can ask the kernels for: the keys of :attr:`Family.serves`.
NEEDS: dict[str, str] = {
    "curvatures": "K, H, k1, k2 at h > 0 and at h = 0",
    "energy": "the bending energy and the forms of the fold lines",
    "fold_energy": "the fold energy (surfaces with folds)",
    "fold_angles": "the one-sided normals at a fold (surfaces with folds)",
}

_AXES = ("u", "v", "uv")
_STATES = ("deformed", "rest")
_WRT = ("params", "h", "u")


@dataclass(frozen=True)
class Family:
    """A kernel family: one scalar function per piece plus a driver loop, declared once in :data:`FAMILIES`.

    Parameters
    ----------
    name, args, outputs : str, tuple of str, tuple of str
        The driver's name, its scalar arguments, its output columns (in order).
    axis : str
        ``"u"`` (piecewise, the driver takes the piece index ``pid``), ``"v"``
        (meridian only, no ``pid``) or ``"uv"`` (piecewise, ``pid``).
    used_by : str
        What asks for it (named in the error of a module that lacks it).
    group : str
        The expression builder in :mod:`goursat_sym.symbolic.expressions` that
        derives its outputs (``@builder(group)``; default: ``name``; families of
        one group share one derivation). Unused by sensitivity families.
    state : str
        ``"deformed"`` (arguments h, eps) or ``"rest"`` (tau = eps sign(w), no
        sqrt(w^2): finite on tangency lines).
    vectorised : bool
        The driver runs SIMD block loops (:mod:`goursat_sym.codegen.pointwise`);
        the others run point by point with libm, which compiles in a third of
        the time: they serve the structure of a surface, the rest state and the
        fold energy, called on few points, where start-up matters more than
        throughput.
    grid : bool
        Also a tensor-grid driver ``<name>_grid`` (energies).
    gradient : bool
        Not part of a full model: derived and compiled on the first call that
        asks for it (derivatives in h, u, the parameters, and their bases).
    shape : bool
        Every surface needs it (structure, theta, z, points): always generated.
    serves : tuple of str
        The :data:`NEEDS` it serves (:func:`families_for`: what a scene output asks for).
    base, wrt : str, optional
        A sensitivity family: the derivatives of the outputs of ``base`` with
        respect to ``wrt`` (``"params"``, ``"h"`` or ``"u"``).

    Raises
    ------
    KernelError
        For an unknown axis, state, need or ``wrt``, or ``base`` without ``wrt``.
    """

    name: str
    args: tuple[str, ...]
    outputs: tuple[str, ...]
    axis: str
    used_by: str = ""
    group: str = ""
    state: str = "deformed"
    vectorised: bool = False
    grid: bool = False
    gradient: bool = False
    shape: bool = False
    serves: tuple[str, ...] = ()
    base: str | None = None
    wrt: str | None = None

    def __post_init__(self) -> None:
        bad = [
            (what, got, allowed)
            for what, got, allowed in (
                ("axis", self.axis, _AXES),
                ("state", self.state, _STATES),
                ("wrt", self.wrt, (None, *_WRT) if self.base is None else _WRT),
                *(("serves", need, tuple(NEEDS)) for need in self.serves),
            )
            if got not in allowed
        ]
        if bad:
            what, got, allowed = bad[0]
            raise KernelError(
                f"kernel family {self.name!r}: expected {what} among {list(allowed)}, got {got!r}. "
                "Fix the declaration in kernelspec.FAMILIES (a sensitivity family sets base and wrt together)."
            )
        if not self.group and self.base is None:
            object.__setattr__(self, "group", self.name)


#: The highest derivative of each input function the kernels use: the jets U1_0 .. U1_3, ..., V2_0 .. V2_2.
JET_ORDER: dict[str, int] = {"U1": 3, "U2": 3, "U3": 2, "V1": 2, "V2": 2}

#: The jets of the profile (functions of u) and of the meridian (functions of v), by name.
U_JETS: tuple[str, ...] = tuple(f"{n}_{k}" for n in ("U1", "U2", "U3") for k in range(JET_ORDER[n] + 1))
V_JETS: tuple[str, ...] = tuple(f"{n}_{k}" for n in ("V1", "V2") for k in range(JET_ORDER[n] + 1))

_UV = ("u", "v", "h", "eps")
_UV_REST = ("u", "v", "tau")


def _sens(
    name: str, base: str, wrt: str, args: tuple[str, ...], axis: str, outputs: tuple[str, ...], used_by: str
) -> Family:
    """A gradient family d(outputs of ``base``)/d(``wrt``); ``outputs`` are the base's (templates for params)."""
    names = outputs if wrt == "params" else tuple(f"{o}__{wrt}" for o in outputs)
    return Family(name, args, names, axis, used_by, gradient=True, base=base, wrt=wrt)


_FOLD_OUT = ("n0_r", "n0_t", "n0_z", "dn_r", "dn_t", "dn_z", "G")
_WITH_FOLDS = "total_energy(..., grad=True) with folds"
_CHAIN = "every derivative in the parameters (the chain rule through the jets)"

#: Every kernel family, in canonical order: one declaration each (and, for a family of a new group, one
#: ``@builder`` in :mod:`goursat_sym.symbolic.expressions`).
FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            "profile", ("u",), ("U1", "U2", "U1_1", "U2_1", "w", "P", "c2", "U3"), "u", "every evaluation", shape=True
        ),
        Family(
            "theta",
            ("u", "h"),
            ("dtheta_u", "f", "f_u", "f_theta_u_abs", "U3"),
            "u",
            "theta(), points(), mesh()",
            shape=True,
        ),
        Family(
            "meridian",
            ("v", "h"),
            ("V1", "V2", "V1_1", "V2_1", "dz_v"),
            "v",
            "z(), points(), mesh(), energies",
            shape=True,
        ),
        Family(
            "forms",
            _UV,
            ("E", "F", "G", "L", "M", "N", "W"),
            "uv",
            "first_form()/second_form()/area_element() at h > 0",
            vectorised=True,
            serves=("energy",),
        ),
        Family(
            "forms_rest",
            _UV_REST,
            ("E", "F", "G", "L", "M", "N", "W"),
            "uv",
            "first_form(), area_element(), second_form() at h = 0, fold_energy()",
            group="forms",
            state="rest",
            serves=("energy",),
        ),
        Family(
            "curvature",
            _UV,
            ("K", "H", "k1", "k2"),
            "uv",
            "curvatures() at h > 0",
            vectorised=True,
            serves=("curvatures",),
        ),
        Family(
            "curvature_rest",
            _UV_REST,
            ("K", "H", "k1", "k2"),
            "uv",
            "curvatures() at h = 0",
            group="curvature",
            state="rest",
            serves=("curvatures",),
        ),
        Family(
            "normal",
            _UV,
            ("n_r", "n_t", "n_z"),
            "uv",
            "normal(), fold_angle() at h > 0",
            vectorised=True,
            serves=("fold_angles",),
        ),
        Family(
            "normal_rest",
            _UV_REST,
            ("n_r", "n_t", "n_z"),
            "uv",
            "normal(), fold_angle() at h = 0",
            group="normal",
            state="rest",
            serves=("fold_angles",),
        ),
        Family(
            "bending",
            _UV,
            ("dH_sq_W", "ds_sq_W", "tr_AA_W", "trA_sq_W"),
            "uv",
            "bending_energy(), total_energy()",
            vectorised=True,
            grid=True,
            serves=("energy",),
        ),
        Family(
            "normal_delta",
            _UV,
            ("n0_r", "n0_t", "n0_z", "dn_r", "dn_t", "dn_z"),
            "uv",
            "fold_energy(), total_energy() with folds",
            serves=("fold_energy",),
        ),
        Family(
            "bending_dh",
            _UV,
            ("d_dH_sq_W", "d_ds_sq_W", "d_tr_AA_W", "d_trA_sq_W"),
            "uv",
            "actuation_force(), bending_force()",
            grid=True,
            gradient=True,
        ),
        Family(
            "normal_dh",
            _UV,
            ("d_n_r", "d_n_t", "d_n_z"),
            "uv",
            "actuation_force(), fold_force() with folds",
            gradient=True,
        ),
        Family("fold", _UV, _FOLD_OUT, "uv", "the sensitivities of the fold energy", gradient=True),
        replace(
            _sens(
                "bending_dp",
                "bending",
                "params",
                _UV,
                "uv",
                ("dH_sq_W", "ds_sq_W"),
                "bending_energy(..., grad=True), total_energy(..., grad=True) (model='paper')",
            ),
            grid=True,
        ),
        replace(
            _sens(
                "koiter_dp",
                "bending",
                "params",
                _UV,
                "uv",
                ("tr_AA_W", "trA_sq_W"),
                "bending_energy(..., grad=True), total_energy(..., grad=True) (model='koiter')",
            ),
            grid=True,
        ),
        _sens("fold_dp", "fold", "params", _UV, "uv", _FOLD_OUT, f"fold_energy(..., grad=True), {_WITH_FOLDS}"),
        _sens("fold_du", "fold", "u", _UV, "uv", _FOLD_OUT, "gradients with folds that move with the parameters"),
        _sens(
            "profile_dp",
            "profile",
            "params",
            ("u",),
            "u",
            ("U1", "U2", "w", "P", "c2", "U3"),
            "gradients with moving tangent folds, volume(grad=True), opening_area(grad=True), fit",
        ),
        _sens("profile_du", "profile", "u", ("u",), "u", ("w", "P", "c2"), "gradients with moving tangent folds"),
        _sens(
            "theta_dp",
            "theta",
            "params",
            ("u", "h"),
            "u",
            ("f", "f_u", "f_theta_u_abs"),
            "opening_area(grad=True), shape gradients in the parameters (fit)",
        ),
        _sens("theta_dh", "theta", "h", ("u", "h"), "u", ("f", "f_theta_u_abs"), "opening_area(grad=True)"),
        _sens(
            "meridian_dp",
            "meridian",
            "params",
            ("v", "h"),
            "v",
            ("V1", "V2", "V2_1", "dz_v"),
            "opening_area(grad=True), vertical_deformation(grad=True)",
        ),
        _sens(
            "meridian_dh",
            "meridian",
            "h",
            ("v", "h"),
            "v",
            ("dz_v",),
            "opening_area(grad=True), vertical_deformation(grad=True)",
        ),
        Family("jets_u", ("u",), U_JETS, "u", _CHAIN, group="jets", gradient=True),
        Family("jets_v", ("v",), V_JETS, "v", _CHAIN, group="jets", gradient=True),
        _sens("jets_u_dp", "jets_u", "params", ("u",), "u", U_JETS, _CHAIN),
        _sens("jets_v_dp", "jets_v", "params", ("v",), "v", V_JETS, _CHAIN),
    )
}


def family_outputs(family: str, params: tuple[str, ...]) -> tuple[str, ...]:
    """The output columns of ``family`` in a module with parameters ``params`` (in that order).

    >>> family_outputs("profile_dp", ("a", "b"))[:7]
    ('U1__a', 'U2__a', 'w__a', 'P__a', 'c2__a', 'U3__a', 'U1__b')
    >>> family_outputs("theta_dh", ("a",))
    ('f__h', 'f_theta_u_abs__h')
    """
    fam = FAMILIES[family]
    if fam.wrt != "params":
        return fam.outputs
    return tuple(f"{o}__{p}" for p in params for o in fam.outputs)


def families_for(need: str) -> tuple[str, ...]:
    """The families that serve ``need`` (a key of :data:`NEEDS`), in canonical order.

    >>> families_for("curvatures")
    ('curvature', 'curvature_rest')

    Raises :class:`~goursat_sym.errors.KernelError` for an unknown need.
    """
    if need not in NEEDS:
        raise KernelError(f"need: expected one of {list(NEEDS)}, got {need!r}. Fix the name.")
    return tuple(f.name for f in FAMILIES.values() if need in f.serves)


#: Families that also get a tensor-grid driver ``<name>_grid`` (energies).
GRID_FAMILIES: tuple[str, ...] = tuple(f.name for f in FAMILIES.values() if f.grid)

#: The families made by differentiating a base family (``base``, ``wrt`` set).
SENSITIVITY_FAMILIES: tuple[str, ...] = tuple(f.name for f in FAMILIES.values() if f.base is not None)

#: Gradient kernels (derivatives in h, u and the parameters) and their bases: never in a full model, derived on
#: the first call that needs them.
GRADIENT_FAMILIES: tuple[str, ...] = tuple(f.name for f in FAMILIES.values() if f.gradient)

#: Every family of a full model, in canonical order (what ``families=None`` and the built-ins generate).
ALL_FAMILIES: tuple[str, ...] = tuple(f for f in FAMILIES if f not in GRADIENT_FAMILIES)

#: Families every surface needs (its structure, theta, z and points); always generated.
SHAPE_FAMILIES: tuple[str, ...] = tuple(f.name for f in FAMILIES.values() if f.shape)

#: The surface's jets and their sensitivities in the parameters: the only gradient kernels generated per surface.
JET_FAMILIES: tuple[str, ...] = ("jets_u", "jets_v", "jets_u_dp", "jets_v_dp")

#: Gradient families computed from the surface's jets (:mod:`goursat_sym.runtime.jet_chain`): their outputs
#: are expressions in the jets, h and eps only, written once for every surface into one shipped module
#: (``generated/jet_kernels.py``); those in the parameters by the chain rule d out/dp = sum_J (d out/d J)
#: dJ/dp, the partials d out/d J from that module and dJ/dp from ``jets_u_dp`` / ``jets_v_dp``.
CHAINED_FAMILIES: tuple[str, ...] = tuple(f for f in GRADIENT_FAMILIES if f not in JET_FAMILIES)


def chain_jets_of(family: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(U jets, V jets) a chained family's partials may read: by its axis (``u``: U, ``v``: V, ``uv``: both).

    >>> chain_jets_of("meridian_dp")
    ((), ('V1_0', 'V1_1', 'V1_2', 'V2_0', 'V2_1', 'V2_2'))
    """
    axis = FAMILIES[family].axis
    return (U_JETS if axis != "v" else ()), (V_JETS if axis != "u" else ())


#: What asks for each family (for error messages).
USED_BY: dict[str, str] = {f.name: f.used_by for f in FAMILIES.values()}


# ------------------------------------------------------------------ driver status bits
# What a driver returns (bits ORed); the printer of the drivers writes them and the runtime reads them.

#: A sin/cos argument is beyond what the vectorised sin/cos covers (or not finite): rerun the range with the
#: libm driver ``<family>_exact``.
STATUS_LIBM: int = 1

#: An output may be non-finite: the vectorised and grid drivers set it only when one is; the point-by-point
#: drivers always (they do not screen their outputs), so a caller that sees it screens the rows itself.
STATUS_MAYBE_NONFINITE: int = 2


def normalise_families(families: object) -> tuple[str, ...]:
    """Known family names (gradient families too) in canonical (:data:`FAMILIES`) order, the shape families added.

    Raises :class:`~goursat_sym.errors.KernelError` for anything but a
    sequence of known names.
    """
    if isinstance(families, str) or not isinstance(families, (tuple, list, set, frozenset)):
        raise KernelError(
            f"families: expected a sequence of family names such as ('curvature', 'curvature_rest'), got "
            f"{families!r}. Give a tuple of names among {list(ALL_FAMILIES)}, or None for all."
        )
    unknown = sorted(repr(f) for f in families if not (isinstance(f, str) and f in FAMILIES))
    if unknown:
        raise KernelError(
            f"families: expected names among {list(FAMILIES)}, got unknown {unknown}. "
            "Fix the spelling, or pass families=None for all."
        )
    wanted = set(families) | set(SHAPE_FAMILIES)
    return tuple(f for f in FAMILIES if f in wanted)
