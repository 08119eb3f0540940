"""``goursat-sym``: the command line.

    goursat-sym generate [--check] [SCENE]      kernels of the built-ins (or of a scene's surface)
    goursat-sym verify [SCENE]                  symbolic isometry proof, printing the differences
    goursat-sym run SCENE [--out DIR]           compute a scene's outputs
    goursat-sym energy [SCENE] --h H [H ...]    E(h) and dE/dh table: text, --csv or --json
    goursat-sym mesh [SCENE] --h H --out FILE   export a mesh (vtu, vtk, ply, obj, stl)
    goursat-sym plot shell|energy|traces [SCENE] --h H ... --out FILE.png
    goursat-sym view [SCENE] [--h H ...]        interactive 3-D view with an h slider (one HTML file)
    goursat-sym figures [--out DIR] [--quick]   regenerate the paper's figures
    goursat-sym sweep Q --grid NAME=v1,v2 ...   parameter sweep of a family to CSV (--scene: its surface)
    goursat-sym optimize SCENE [--out DIR]      optimise a scene's [design] on exact gradients
    goursat-sym fit SCENE --points SCAN         fit the scene's parameters and h to a scan (PLY, STL, OBJ, CSV)
    goursat-sym info SCENE                      the scene's family and parameters, h_max, folds, zeros of w, pieces
    goursat-sym bench                           a short kernel benchmark

Without SCENE, energy / mesh / verify use the built-in ``quickstart`` scene.  ``--set NAME=VALUE``
(repeatable) gives a parameter of the scene's family a value (a [surface]'s params, the parameters
of a family's table) before its model is built; ``--h`` takes numbers, ``h_max`` or ``0.5*h_max``.  Exit
codes: 0 success, 1 failure (one line naming the problem and the fix; ``--debug`` adds the
traceback), 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..constants import POISSON
from ..errors import DeformationError, FitError, GoursatError, SweepError

if TYPE_CHECKING:
    from . import scene as sc

__all__ = ["main"]


def _scene(a: argparse.Namespace) -> sc.Scene:
    """The scene of ``a.scene`` (default quickstart), its family's parameters set by ``--set``, built once."""
    from . import scene as sc
    from .scene.members import parse_assignments

    values = parse_assignments(getattr(a, "set", None) or ())
    name = a.scene
    if name is None:
        return sc.builtin_scene("quickstart", values)
    p = Path(name)
    if p.suffix == ".toml" or p.exists():
        return sc.load_scene(p, values)
    return sc.builtin_scene(name, values)


def _h_arg(text: str) -> float | str:
    """``--h``: a number, or text naming h_max (``h_max``, ``0.5*h_max``) resolved against the surface's h_max."""
    try:
        return float(text)
    except ValueError:
        if "h" in text.lower():
            return text  # checked by _h_values (a typed error for a bad form or fraction)
        raise argparse.ArgumentTypeError(
            f'invalid float value: {text!r} (expected a number, "h_max" or "<fraction>*h_max", e.g. 0.5*h_max)'
        ) from None


def _h_values(given: Sequence[float | str], h_max: float, what: str = "--h") -> list[float]:
    """The deformations of ``--h`` values on a surface whose h_max is ``h_max``; DeformationError for a bad fraction.

    Numbers pass through (the computation checks them against h_max).
    """
    from .scene import HValue

    out = []
    for x in given:
        if not isinstance(x, str):
            out.append(float(x))
            continue
        hv = HValue.parse(x)
        if hv is None:
            raise DeformationError(
                f'{what} {x}: expected a number, "h_max" or "<fraction>*h_max", got {x!r}. Write e.g. --h 0.5*h_max.'
            )
        if not 0.0 <= hv.value <= 1.0:
            raise DeformationError(
                f"{what} {x}: expected a fraction of h_max in [0, 1] (0 <= h <= h_max), got "
                f"{hv.value!r}. Use a fraction <= 1, e.g. --h 0.99*h_max."
            )
        if not math.isfinite(h_max):
            raise DeformationError(
                f"{what} {x}: expected h as a number, got a fraction of h_max, but h_max is "
                "infinite for this surface (V1' = 0 on v_range: every h >= 0 is allowed). "
                "Give --h as a number, e.g. --h 0.5."
            )
        out.append(hv.resolve(h_max))
    return out


def _cmd_generate(a: argparse.Namespace) -> int:
    if a.scene:
        from ..model.loading import load_module

        s = _scene(a).surface()
        load_module(s.expression_set, builtin=s.name is not None)
        print(f"ok       {s.expression_set.name} ({len(s.expression_set.families)} families)")
        return 0
    from ..model.families import generate_builtins

    if a.derive and not a.check:
        print("goursat-sym generate: --derive compares, so it needs --check; add --check.", file=sys.stderr)
        return 2
    status = generate_builtins(a.out, check=a.check, derive=a.derive)
    bad = [(p, st) for p, st in status.items() if st not in ("ok", "written")]
    for p, st in status.items():
        print(f"{st:8s} {p}")
    if bad:
        print(
            f"goursat-sym generate: StaleKernelError: {bad[0][0]}: expected the module this SymPy/Numba and "
            f"generator write, got a {bad[0][1]} file. Run `goursat-sym generate` (or python "
            "scripts/generate_kernels.py) to rewrite it.",
            file=sys.stderr,
        )
        return 1
    return 0


def _cmd_verify(a: argparse.Namespace) -> int:
    from ..symbolic.isometry import verify_goursat_theorem

    if a.mesh:
        if a.general:
            print(
                "goursat-sym verify: --mesh checks a scene's surface, --general the theorem; pass one of them.",
                file=sys.stderr,
            )
            return 2
        scene = _scene(a)
        s = scene.surface()
        h = _h_values([a.h], s.h_max)[0] if a.h is not None else (0.5 * s.h_max if s.h_max < float("inf") else 0.5)
        print(f"scene {scene.name}: {s.isometry_report(h, n_u=a.n_u, n_v=a.n_v)}")
        return 0
    if a.general:
        diffs = verify_goursat_theorem()
        label = "general theorem (undefined U1..V2, eps^2 = 1)"
    else:
        scene = _scene(a)
        diffs = scene.surface().verify_isometry()
        label = f"scene {scene.name}"
    print(f"{label}: isometric")
    for k, d in diffs.items():
        print(f"  {k}(h) - {k}(0) = {d}" if k != "M" else f"  M = {d}")
    return 0


def _cmd_run(a: argparse.Namespace) -> int:
    from .large_files import warn_scene

    scene = _scene(a)
    warn_scene(scene, a.out)
    written = scene.run(Path(a.out))
    for kind, paths in written.items():
        for p in paths if isinstance(paths, (list, tuple)) else [paths]:
            print(f"{kind:10s} {p}")
    return 0


def _cmd_energy(a: argparse.Namespace) -> int:
    import numpy as np

    s = _scene(a).surface(all_families=True)  # the force's kernel families are no scene output's
    hs = np.asarray(_h_values(a.h, s.h_max), dtype=float)
    Eb, eb = s.bending_energy(hs, nu=a.nu, rtol=a.rtol, return_error=True)
    Ef, ef = s.fold_energy(hs, rtol=a.rtol, return_error=True) if s.folds else (np.zeros_like(hs), np.zeros_like(hs))
    at_max = hs >= s.h_max * (1 - 1e-15)  # E = +inf there, and the force diverges like 1/(h_max - h)
    dE = np.full(hs.shape, np.inf)
    dE[~at_max] = s.actuation_force(hs[~at_max], nu=a.nu, rtol=a.rtol)
    rows = [
        dict(h=float(h), E_b=float(b), E_fold=float(f), E_total=float(b + f), error=float(x + y), dE_dh=float(d))
        for h, b, f, x, y, d in zip(hs, Eb, Ef, eb, ef, dE)
    ]
    cols = ("h", "E_b", "E_fold", "E_total", "error", "dE_dh")
    if a.json:
        print(json.dumps(rows, indent=2))
    elif a.csv:
        print(",".join(cols))
        for r in rows:
            print(",".join(repr(r[k]) for k in cols))
    else:
        print(f"{'h':>12s} {'E_b':>18s} {'E_fold':>18s} {'E_total':>18s} {'error':>9s} {'dE/dh':>18s}")
        for r in rows:
            print(
                f"{r['h']:12.6g} {r['E_b']:18.12g} {r['E_fold']:18.12g} {r['E_total']:18.12g} {r['error']:9.1e} "
                f"{r['dE_dh']:18.12g}"
            )
    return 0


def _cmd_mesh(a: argparse.Namespace) -> int:
    from .export import write_mesh
    from .large_files import warn_mesh

    s = _scene(a).surface(all_families=True)  # a vtu/vtk carries curvature fields no scene output may ask
    warn_mesh(a)
    path = write_mesh(
        s,
        Path(a.out),
        h=_h_values([a.h], s.h_max)[0],
        n_u=a.n_u,
        n_v=a.n_v,
        fmt=a.format,
        mirror=a.mirror,
        caps=a.caps,
        nu=a.nu,
    )
    print(f"wrote {path}")
    return 0


def _cmd_plot(a: argparse.Namespace) -> int:
    from . import plots

    s = _scene(a).surface(all_families=True)
    hs = _h_values(a.h, s.h_max) if a.h is not None else None
    if a.what == "shell":
        fig = plots.plot_shells(s, hs if hs is not None else [0.0], field=a.field, n_u=a.n_u, n_v=a.n_v, nu=a.nu)
    elif a.what == "energy":  # default h: 0 ... 0.99 h_max, or 0 ... 1 where h_max is infinite
        fig = plots.plot_energy(s, hs if hs is not None else plots.default_h_grid(s), nu=a.nu)
    else:
        fig = plots.plot_traces(s, hs if hs is not None else [0.0])
    print(f"wrote {plots.save_figure(fig, Path(a.out))}")
    return 0


def _cmd_view(a: argparse.Namespace) -> int:
    from .view import view

    s = _scene(a).surface(all_families=True)
    sv = view(
        s,
        _h_values(a.h, s.h_max) if a.h is not None else None,
        field=a.field,
        out=Path(a.out),
        n_u=a.n_u,
        n_v=a.n_v,
        mirror=a.mirror,
        nu=a.nu,
        energy=a.energy,
    )
    frames = len(sv.page.frames)
    print(f"wrote {sv.path} ({sv.size / 1e6:.2f} MB, {frames} frame{'s' if frames != 1 else ''}, {sv.seconds:.1f} s)")
    return 0


def _cmd_figures(a: argparse.Namespace) -> int:
    from .figures import describe, render_figures

    t0 = time.perf_counter()
    written = render_figures(out_dir=a.out, quick=a.quick, quiet=a.quiet)
    print(describe(written, a.out, time.perf_counter() - t0))
    return 0


def _parse_grid(items: Sequence[str]) -> dict[str, list[float | str]]:
    from ..errors import SweepError

    def value(x: str) -> float | str:
        try:
            return float(x)
        except ValueError:
            return x.strip()  # a named choice of a parameter; the family checks it

    grid: dict[str, list[float | str]] = {}
    for it in items:
        if "=" not in it:
            raise SweepError(f"sweep --grid: expected NAME=v1,v2,..., got {it!r}. Write e.g. --grid h=0.1,0.2")
        k, vals = it.split("=", 1)
        grid[k.strip()] = [value(x) for x in vals.split(",") if x.strip()]
    return grid


def _cmd_sweep(a: argparse.Namespace) -> int:
    from .sweep import sweep

    family: dict[str, Any] = {}
    quantity, grid = a.quantity, _parse_grid(a.grid) if a.grid else {}
    if a.scene is not None:  # the scene's family, around its member; its [sweep] table under the command line's
        scene = _scene(a)
        family = {"family": scene.family.with_defaults(scene.values)}
        table = scene.table("sweep")
        q, g = table.sweep_arguments() if table is not None else (None, {})
        if {"h", "h_frac"} & set(grid):  # the command line's deformation replaces the table's
            g = {k: x for k, x in g.items() if k not in ("h", "h_frac")}
        quantity, grid = quantity or q, {**g, **grid}
    if quantity is None or not grid:
        raise SweepError(
            f"sweep: expected a quantity and a grid (--grid NAME=v1,v2 or a scene's [sweep] table), got "
            f"quantity={quantity!r}, grid={grid!r}. Give both."
        )
    result = sweep(quantity, grid, workers=a.workers, progress=not a.quiet and None, **family)
    if a.out:
        result.to_csv(Path(a.out))
        print(f"wrote {a.out}")
    else:
        print(",".join(result.columns))
        for row in result.rows:
            print(",".join(repr(x) if isinstance(x, float) else str(x) for x in row))
    return 0


def _cmd_optimize(a: argparse.Namespace) -> int:
    from .design import solve, write_result

    res = solve(_scene(a).design_problem())
    print(res.to_json() if a.json else res.table(), end="" if a.json else "\n")
    for p in write_result(res, Path(a.out)) if a.out else ():
        print(f"wrote {p}", file=sys.stderr if a.json else sys.stdout)
    res.check()  # DesignError (exit 1) unless optimal: the result is written first
    return 0


def _cmd_fit(a: argparse.Namespace) -> int:
    from .fit.command import parse_wrt, run_fit

    scene = _scene(a)
    table = scene.table("fit")
    given = table.fit_arguments() if table is not None else {}  # the scene's [fit] table, under the command line
    points = a.points or given.get("points")
    if points is None:
        raise FitError(
            'fit: expected a scan (--points FILE, or points = "FILE" in the scene\'s [fit] table), got '
            "none. Give the scan's file."
        )
    h_text = a.h if a.h is not None else given.get("h")
    h = _h_values([h_text], scene.surface().h_max)[0] if h_text is not None else None
    wrt = parse_wrt(a.wrt) if a.wrt is not None else given.get("wrt")
    r, written = run_fit(scene, points, wrt=wrt, rigid=a.rigid or given.get("rigid", False), h=h, out=a.out)
    print(r.summary())
    for kind, p in written.items():
        print(f"{kind:10s} {p}")
    return 0


def _cmd_info(a: argparse.Namespace) -> int:
    from .scene.info import describe

    print(describe(_scene(a)))
    return 0


def _cmd_bench(a: argparse.Namespace) -> int:
    from .quick_bench import quick_benchmark

    for line in quick_benchmark(a.n):
        print(line)
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="goursat-sym", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument(
        "--quiet",
        dest="global_quiet",
        action="store_true",
        help="no warnings and no progress lines on stderr (shown, when stderr is a terminal, for steps "
        "over a second: deriving, generating, compiling kernels); errors are still printed",
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help="generate kernels (built-ins, or a scene's surface)")
    g.add_argument("scene", nargs="?", help="scene whose user surface to generate (default: the built-ins)")
    g.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if generated/ is stale, from each file's header (what the runtime checks before it loads one)",
    )
    g.add_argument(
        "--derive", action="store_true", help="with --check: also derive each file again and compare its text (~1 min)"
    )
    g.add_argument("--out", default=None, help="directory for the built-ins (default: generated/)")
    g.set_defaults(fn=_cmd_generate)
    v = sub.add_parser("verify", help="symbolic isometry proof (--mesh: edge/area changes of the mesh)")
    v.add_argument(
        "scene",
        nargs="?",
        help="scene: a .toml file or a built-in name (goursat-sym run --help lists them; default quickstart)",
    )
    v.add_argument("--general", action="store_true", help="prove Goursat's theorem for arbitrary functions")
    v.add_argument(
        "--mesh",
        action="store_true",
        help="instead of the proof, report the mesh's relative edge-length and area changes from h = 0",
    )
    v.add_argument(
        "--h",
        type=_h_arg,
        default=None,
        help="deformation for --mesh: a number, h_max or <fraction>*h_max (default h_max / 2, or 0.5)",
    )
    v.add_argument("--n-u", dest="n_u", type=int, default=64, help="grid points along u for --mesh (default 64)")
    v.add_argument("--n-v", dest="n_v", type=int, default=64, help="grid points along v for --mesh (default 64)")
    v.set_defaults(fn=_cmd_verify)
    r = sub.add_parser("run", help="compute a scene's outputs")
    r.add_argument("scene", help="scene: a .toml file or a built-in name (quickstart, shape_only, fig1 ... fig4)")
    r.add_argument("--out", default="goursat_out", help="output folder, created if needed (default goursat_out)")
    r.set_defaults(fn=_cmd_run)
    e = sub.add_parser("energy", help="energies and the actuation force dE/dh against h")
    e.add_argument(
        "scene",
        nargs="?",
        help="scene: a .toml file or a built-in name (goursat-sym run --help lists them; default quickstart)",
    )
    e.add_argument(
        "--h",
        type=_h_arg,
        nargs="+",
        required=True,
        help="deformation(s) h, each in [0, h_max] (dimensionless; h_max is +inf energy): numbers, h_max "
        "or <fraction>*h_max, e.g. 0.5*h_max",
    )
    e.add_argument("--rtol", type=float, default=1e-8, help="relative accuracy in [1e-14, 1e-1] (default 1e-8)")
    e.add_argument("--nu", type=float, default=POISSON, help=f"Poisson's ratio in (-1, 0.5] (default {POISSON})")
    fmt = e.add_mutually_exclusive_group()
    fmt.add_argument(
        "--csv", action="store_true", help="print CSV: h,E_b,E_fold,E_total,error,dE_dh (energies in units of B)"
    )
    fmt.add_argument("--json", action="store_true", help="print a JSON list of rows (energies in units of B)")
    e.set_defaults(fn=_cmd_energy)
    m = sub.add_parser("mesh", help="export a mesh")
    m.add_argument(
        "scene",
        nargs="?",
        help="scene: a .toml file or a built-in name (goursat-sym run --help lists them; default quickstart)",
    )
    m.add_argument(
        "--h",
        type=_h_arg,
        default=0.0,
        help="deformation h in [0, h_max], or <fraction>*h_max (default 0: the rest shape)",
    )
    m.add_argument("--n-u", dest="n_u", type=int, default=64, help="grid points along u (default 64)")
    m.add_argument("--n-v", dest="n_v", type=int, default=64, help="grid points along v (default 64)")
    m.add_argument(
        "--nu", type=float, default=POISSON, help=f"Poisson's ratio in the bending density field (default {POISSON})"
    )
    m.add_argument("--format", default=None, help="vtu, vtk, ply, obj, stl (default: from the suffix)")
    m.add_argument("--mirror", action="store_true", help="add the mirror image y -> -y, welded on the seams")
    m.add_argument(
        "--caps",
        action="store_true",
        help="close the v ends with planar caps (with --mirror, for a shell its family closes)",
    )
    m.add_argument("--out", required=True, help="mesh file to write; the format comes from its suffix")
    m.set_defaults(fn=_cmd_mesh)
    pl = sub.add_parser("plot", help="a shell coloured by a field, energy against h, or z = 0 traces (PNG)")
    pl.add_argument(
        "what",
        choices=("shell", "energy", "traces"),
        help="shell: 3-D shell coloured by --field; energy: E(h); traces: sections at v = 0",
    )
    pl.add_argument(
        "scene",
        nargs="?",
        help="scene: a .toml file or a built-in name (goursat-sym run --help lists them; default quickstart)",
    )
    pl.add_argument(
        "--h",
        type=_h_arg,
        nargs="+",
        default=None,
        help="deformation(s) h (numbers, h_max or <fraction>*h_max): shell draws one panel per h "
        "(default 0), energy the curve through them "
        "(default 50 values in [0, 0.99 h_max], in [0, 1] where h_max is infinite), traces one section "
        "per h (default 0)",
    )
    pl.add_argument("--field", default="K", help="K, H, k1, k2 or bending_density (shell)")
    pl.add_argument("--n-u", dest="n_u", type=int, default=48, help="grid points along u for plot shell (default 48)")
    pl.add_argument("--n-v", dest="n_v", type=int, default=48, help="grid points along v for plot shell (default 48)")
    pl.add_argument(
        "--nu", type=float, default=POISSON, help=f"Poisson's ratio for the bending density field (default {POISSON})"
    )
    pl.add_argument("--out", required=True, help="image file to write (PNG, or another Matplotlib format)")
    pl.set_defaults(fn=_cmd_plot)
    vw = sub.add_parser("view", help="interactive 3-D view with an h slider: one self-contained HTML file")
    vw.add_argument("scene", nargs="?", help="scene file or built-in name (default quickstart)")
    vw.add_argument(
        "--h",
        type=_h_arg,
        nargs="+",
        default=None,
        help="one frame per h, each in [0, h_max] or <fraction>*h_max (default 24 values in [0, 0.99 h_max])",
    )
    vw.add_argument("--field", default="H", help="colour: K, H, k1, k2 or bending_density (default H)")
    vw.add_argument("--out", default="shell.html", help="HTML file to write (default shell.html)")
    vw.add_argument("--n-u", dest="n_u", type=int, default=64, help="grid points along u (default 64)")
    vw.add_argument("--n-v", dest="n_v", type=int, default=64, help="grid points along v (default 64)")
    vw.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="draw the mirror image y -> -y (default: on where the scene's family closes the shell with "
        "it, off otherwise)",
    )
    vw.add_argument(
        "--nu",
        type=float,
        default=POISSON,
        help=f"Poisson's ratio for the bending density and energy (default {POISSON})",
    )
    vw.add_argument("--no-energy", dest="energy", action="store_false", help="leave out the E(h) panel")
    vw.set_defaults(fn=_cmd_view)
    f = sub.add_parser("figures", help="regenerate the paper's figures")
    f.add_argument(
        "--out", default="docs/figures", help="output folder for PNGs, CSVs, summary.json (default docs/figures)"
    )
    f.add_argument("--quick", action="store_true", help="coarse grids and fewer h values (seconds instead of minutes)")
    f.add_argument("--quiet", action="store_true", help="print nothing but errors (no progress, no warnings)")
    f.set_defaults(fn=_cmd_figures)
    w = sub.add_parser("sweep", help="parameter sweep of a family (the default one, or a scene's surface) to CSV")
    w.add_argument(
        "quantity",
        nargs="?",
        default=None,
        help="the family's quantity at each grid point, e.g. total, bending, fold, force, "
        "h_max (an unknown name lists the family's; default: the scene's [sweep] quantity)",
    )
    w.add_argument(
        "--grid",
        nargs="+",
        action="extend",
        default=None,
        help="NAME=v1,v2 ...: the family's parameters and h or h_frac (repeatable)",
    )
    w.add_argument(
        "--scene",
        default=None,
        help="sweep the parameters of this scene's surface (its [surface] params) instead of the "
        "default family: a .toml file or a built-in name",
    )
    w.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: os.cpu_count(), capped at the number of chunks; 1 = serial)",
    )
    w.add_argument("--out", default=None, help="CSV file (default: stdout)")
    w.add_argument("--quiet", action="store_true", help="no progress bar, no warnings")
    w.set_defaults(fn=_cmd_sweep)
    o = sub.add_parser("optimize", help="optimise a scene's [design] table on exact gradients (SLSQP)")
    o.add_argument("scene", help="scene with a [design] table: a .toml file or a built-in name (e.g. design)")
    o.add_argument("--out", default=None, help="folder for design.json and design.csv (each written atomically)")
    o.add_argument("--json", action="store_true", help="print the result as JSON instead of the table")
    o.set_defaults(fn=_cmd_optimize)
    ft = sub.add_parser("fit", help="fit a scene's parameters and h (and a rigid motion) to a scan")
    ft.add_argument("scene", help="scene file (.toml) or built-in name: the family and the start values")
    ft.add_argument("--points", default=None, help="the scan: .ply, .stl, .obj, .vtu, .vtk (meshio) or .csv (x, y, z)")
    ft.add_argument("--wrt", default=None, help="what to fit, comma-separated (default: every parameter and h)")
    ft.add_argument("--rigid", action="store_true", help="also fit a rigid motion (the scan's frame)")
    ft.add_argument(
        "--h", type=_h_arg, default=None, help="start h: a number, h_max or <fraction>*h_max (default h_max / 4)"
    )
    ft.add_argument("--out", default=".", help="folder for <scene>_fit.toml and <scene>_residuals.vtu")
    ft.set_defaults(fn=_cmd_fit)
    i = sub.add_parser(
        "info",
        help="the scene's family and parameters (values, defaults, bounds), h_max, folds, zeros of w, pieces, v_range",
    )
    i.add_argument("scene", nargs="?", help="scene: a .toml file or a built-in name (default quickstart)")
    i.set_defaults(fn=_cmd_info)
    for cmd in (v, r, e, m, pl, vw, w, o, ft, i):
        cmd.add_argument(
            "--set",
            action="append",
            default=None,
            metavar="NAME=VALUE",
            help="give a parameter of the scene's family a value (a [surface]'s params, the "
            "parameters of a family's table) before it is built; repeatable",
        )
    b = sub.add_parser("bench", help="a short kernel and energy benchmark")
    b.add_argument("--n", type=int, default=100_000, help="points for the curvature kernel timing (default 100000)")
    b.set_defaults(fn=_cmd_bench)
    return p


def _warning_line(cmd: str) -> Callable[..., None]:
    """``warnings.showwarning`` for the command line: ``goursat-sym <cmd>: <Category>: <message>``, no source."""
    return lambda message, category, *_, **__: print(
        f"goursat-sym {cmd}: {category.__name__}: {str(message).replace(chr(10), ' ')}", file=sys.stderr
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``goursat-sym``; returns the exit code.

    A warning is one line on stderr, once per message; ``--quiet`` (global or a subcommand's) silences the
    warnings with the progress lines, never the errors.
    """
    parser = _parser()
    a = parser.parse_args(argv)
    from ..progress import set_mode

    quiet = a.global_quiet or getattr(a, "quiet", False)
    set_mode("off" if quiet else "auto")
    with warnings.catch_warnings():
        warnings.showwarning = _warning_line(a.cmd)
        if quiet:
            warnings.simplefilter("ignore")
        try:
            return int(a.fn(a))
        except (GoursatError, OSError, ImportError) as exc:
            if a.debug:
                traceback.print_exc()
            print(f"goursat-sym {a.cmd}: {exc.__class__.__name__}: {exc}", file=sys.stderr)
            return 1


if __name__ == "__main__":
    sys.exit(main())
