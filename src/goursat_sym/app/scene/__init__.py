"""Scenes: a TOML file that declares a member of a family and the outputs wanted, and compiles only what they need.

A scene declares EITHER a user surface ``[surface]`` (expressions as strings; with ``params`` it is a
family, :func:`goursat_sym.model.families.family_of`) OR a member of a registered family, a table
named after the family with its parameters as keys (the shipped scenes ``fig1`` ... ``fig4`` use
the paper's seedpod family's), and the outputs in ``[outputs]``::

    [scene]                                  # optional
    name = "quickstart"
    description = "README surface"

    [surface]                                # U1, U2, U3 (default 0), u_range -- or [[surface.pieces]]
    U1 = "a + cos(u)"
    U2 = "sin(u)"
    U3 = "0.3*u"
    V1 = "cos(v)"
    V2 = "2*sin(v)"
    u_range = [0, 2]
    v_range = [-1, 1]
    folds = [1.0]                            # optional; or "tangent": where w changes sign
    params = {a = 2.0}                       # optional

    # [[surface.pieces]]                     # instead of U1, U2, U3, u_range: contiguous pieces
    # U1 = "2 + cos(u)"; U2 = "sin(u)"; U3 = 0; u_range = [0, 1]

    # [<family>]                             # instead of [surface]: a registered family's parameters
    # each numeric shape parameter given; a choice (a fold: "none", "jun1", ...) defaults

    [outputs]
    points = {h = [0.0, 0.1], n_u = 32, n_v = 32}        # or v = [0.0] instead of n_v (a trace)
    curvature = {h = [0.1], n_u = 16, n_v = 16}
    energy = {h = [0.01, 0.1], rtol = 1e-6, nu = 0.3}    # nu is Poisson's ratio; sigma, B, model
    fold_angles = {h = [0.1], n_v = 32}
    mesh = {h = 0.1, n_u = 64, n_v = 64, format = "vtu", mirror = true}   # fields = true: K, H, k1, k2 data
    figures = ["fig3"]                                   # rendered by goursat_sym.app.figures
    view = {h = [0.0, 0.1], field = "H"}                 # view.html: the interactive view (plotly)

    # [design]                               # goursat-sym optimize (see .design_table)
    # variables = [...]; h = "0.5*h_max"; minimize = "energy"; [design.bounds] ...
    # [sweep], [fit]                         # held with the scene's family for their commands (.members)

``h`` is a number, a list of numbers, or strings ``"0.999*h_max"`` / ``"h_max"`` resolved
against the surface's h_max.  Grid counts are ``n_u``, ``n_v``; the old ``nu``/``nv`` name the
new spelling.  Every mistake raises :class:`~goursat_sym.errors.SceneError` naming the key
(``outputs.energy.rtol``, ``surface.pieces[1].u_range``, ``<family>.<parameter>``), what was expected,
what was got and the fix.  The values of the surface are checked by the model itself, built
once (:mod:`.build`: the error's ``field`` names the key); h against h_max when the surface is
compiled (:meth:`Scene.check`, first thing :meth:`Scene.run` does).  The application asks
:attr:`Scene.family` about :attr:`Scene.member`; ``values=`` (``goursat-sym --set``) set some of
the family's parameters before the member is built.

Model only what a scene requires: :meth:`Scene.families` lists the kernel families its
outputs need, and :meth:`Scene.surface` builds a :class:`~goursat_sym.GoursatSurface`
whose generated module contains only those (shape only: profile, theta, meridian; curvature
(and a mesh with ``fields = true``) adds curvature and curvature_rest; energy adds bending,
forms, forms_rest and, with folds, normal_delta; fold angles add normal and normal_rest when
there are folds).  Built-in families use the committed module in ``generated/``, which has
every kernel family.

Modules: :mod:`.spec` (the frozen specs and each output's schema), :mod:`.build` (the model,
errors keyed), :mod:`.members` (the family's parameters, ``--set``, ``[sweep]``/``[fit]`` tables),
:mod:`.reader` (TOML), :mod:`.design_table` (``[design]``), :mod:`.run` (:class:`Scene`, the files),
:mod:`.info` (``goursat-sym info``), :mod:`.builtin` (shipped scenes).

Examples
--------
>>> sc = builtin_scene("shape_only")
>>> sc.families()
('profile', 'theta', 'meridian')
>>> [o.kind for o in sc.outputs]
['points', 'mesh']
"""

from __future__ import annotations

from .builtin import builtin_scene, list_builtin_scenes
from .members import FamilyTable
from .reader import load_scene, parse_scene
from .run import Scene
from .spec import (
    OUTPUT_KINDS,
    CurvatureOutput,
    EnergyOutput,
    FiguresOutput,
    FoldAnglesOutput,
    HValue,
    MemberSpec,
    MeshOutput,
    Output,
    PieceSpec,
    PointsOutput,
    SurfaceSpec,
    ViewOutput,
)

__all__ = [
    "HValue",
    "PieceSpec",
    "SurfaceSpec",
    "MemberSpec",
    "Output",
    "PointsOutput",
    "ViewOutput",
    "CurvatureOutput",
    "EnergyOutput",
    "FoldAnglesOutput",
    "MeshOutput",
    "FiguresOutput",
    "OUTPUT_KINDS",
    "FamilyTable",
    "Scene",
    "load_scene",
    "parse_scene",
    "builtin_scene",
    "list_builtin_scenes",
]
