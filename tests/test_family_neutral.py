"""The application layer asks the family and never names the banana; a user's surface hears its own words.

* the guard: no module of the app layer outside the paper's figures and the benchmarks names the banana
  (a few folders are exceptions until their own change lands: :data:`TEMPORARY_EXCEPTIONS`);
* what views and meshes ask of a family (:func:`member_family`, ``closed_by_mirror``, ``describe``),
  for the banana, a parametric surface and a new family;
* the entry points of the app layer (mesh export, view, plots, their CLI commands) on a parametric user
  surface: every message, warning, title and label uses its words, none of the banana's.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app import plots
from goursat_sym.app.cli import main
from goursat_sym.app.export import write_mesh
from goursat_sym.app.meshing import mesh_arrays
from goursat_sym.errors import GoursatError, MeshExportError
from goursat_sym.model.families import Family, Parameter, banana_family, member_family, register_family

APP = Path(__file__).resolve().parents[1] / "src" / "goursat_sym" / "app"
#: How the app layer would name the banana.
BANANA_WORD = re.compile(r"banana", re.IGNORECASE)
#: Never checked: the paper's figures, its two design studies (Fig. 4d, maximal opening per energy) and
#: ``goursat-sym bench`` (it times the benchmarked banana) are about the banana.  The full benchmarks are
#: scripts outside the package (scripts/benchmarks).
ALLOWED = ("figures/", "quick_bench.py", "design/fig4d.py", "design/studies.py")
#: Temporary exceptions (path under app/ -> None for the whole folder or file, or a pattern of the lines excused).
#: Each goes once the change that makes that part family-neutral lands: the design studies (app/design).  The lead
#: removes an entry when its change is merged; the guard fails on an entry that no longer excuses anything.
TEMPORARY_EXCEPTIONS: dict[str, str | None] = {}

#: A parametric user surface (one parameter, one fold).
USER = dict(
    U1="1.2 + c*cos(u)",
    U2="sin(u)*(1 + 0.2*cos(u))",
    V1="cos(v)",
    V2="1.5*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"c": 0.5},
)
#: The banana's words that a user surface's messages must not use.
FOREIGN = re.compile(r"banana|\bv0\b|alpha1|\bR1\b|seedpod", re.IGNORECASE)


def _mentions() -> dict[str, list[tuple[int, str]]]:
    """Lines naming the banana in each app module (path relative to app/), the allowed folders left out."""
    out: dict[str, list[tuple[int, str]]] = {}
    for p in sorted(APP.rglob("*.py")):
        rel = p.relative_to(APP).as_posix()
        if rel.startswith(ALLOWED):
            continue
        hits = [
            (k, line.strip())
            for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if BANANA_WORD.search(line)
        ]
        if hits:
            out[rel] = hits
    return out


def _excused(rel: str, line: str) -> bool:
    for key, pattern in TEMPORARY_EXCEPTIONS.items():
        if rel == key or (key.endswith("/") and rel.startswith(key)):
            return pattern is None or re.search(pattern, line) is not None
    return False


def test_the_app_layer_never_names_the_banana() -> None:
    mentions = _mentions()
    left = {rel: [f"{k}: {line}" for k, line in hits if not _excused(rel, line)] for rel, hits in mentions.items()}
    left = {rel: lines for rel, lines in left.items() if lines}
    assert not left, (
        "the app layer asks the family (goursat_sym.model.families: member_family, Family methods) "
        f"and never names the banana; found: {left}"
    )


def test_every_temporary_exception_still_excuses_something() -> None:
    mentions = _mentions()
    stale = [
        key
        for key in TEMPORARY_EXCEPTIONS
        if not any(
            _excused(rel, line) and (rel == key or rel.startswith(key))
            for rel, hits in mentions.items()
            for _, line in hits
        )
    ]
    assert not stale, f"{stale} name the banana no more: remove them from TEMPORARY_EXCEPTIONS"


# ------------------------------------------------------------ what the app asks of a family
@dataclass(frozen=True)
class _Ring:
    """A member of a new family: its own class, holding its surface."""

    surface: gs.GoursatSurface
    r: float


@dataclass(frozen=True)
class _RingFamily(Family):
    def build(self, values: Any) -> _Ring:
        r = self.values(values)["r"]
        return _Ring(
            gs.GoursatSurface(
                U1=f"2 + {r!r}*cos(u)", U2=f"{r!r}*sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 1), v_range=(-1, 1)
            ),
            r,
        )

    def owns(self, x: Any) -> bool:
        return isinstance(x, _Ring)

    def closed_by_mirror(self, member: Any) -> bool:
        return True

    def describe(self, member: Any) -> str:
        return f"ring r={member.r:g}"


def _ring_family() -> _RingFamily:
    return _RingFamily("ring", (Parameter("r", default=0.5, lower=0.0, upper=2.0),))


@pytest.fixture(scope="module")
def user() -> gs.GoursatSurface:
    return gs.GoursatSurface(**USER)


def test_member_family_of_the_banana_a_user_surface_and_a_new_family(user: gs.GoursatSurface) -> None:
    sh = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
    for x in (sh, sh.surface):  # a shell and its bare surface (what scenes build) are the banana's
        fam = member_family(x)
        assert fam.name == "banana" and fam.closed_by_mirror(x)
    assert member_family(sh).describe(sh) == (
        "banana R1=1, alpha1=0.7752, alpha2=0.7752, b=1, c=10, d=10, v0=0.94, fold='jun1'"
    )
    assert banana_family().describe(sh.surface).startswith("banana_circle R1=1, alpha1=0.7752")  # its params
    fam = member_family(user)
    assert fam.parameter_names == ("c",) and not fam.closed_by_mirror(user) and fam.describe(user) == "surface c=0.5"
    plain = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
    text = member_family(plain).describe(plain)  # no params: the expressions as SymPy prints them
    assert text.startswith("surface U1=") and text.endswith(", U2=sin(u), U3=0, V1=cos(v), V2=2*sin(v)")
    register_family("ring", _ring_family)
    ring = _ring_family().build({"r": 0.25})
    assert member_family(ring).name == "ring" and member_family(ring).closed_by_mirror(ring)
    assert member_family(ring.surface).name == "surface"  # its bare surface: the family of its params
    with pytest.raises(gs.errors.ParameterValueError, match="expected a GoursatSurface or a family member"):
        member_family("banana")


@pytest.mark.slow
def test_a_new_family_closed_by_its_mirror_gets_the_mirror_and_caps(tmp_path: Path) -> None:
    register_family("ring", _ring_family)
    ring = _ring_family().build({"r": 0.25})
    V, T = mesh_arrays(ring, 0.0, 8, 5, mirror=True, caps=True)
    assert V.shape == (8 * 5 + 7 * 5 + 2, 3)  # the grid, the mirror of rows 1 .. 7 (row 0 is welded), 2 centres
    with pytest.raises(MeshExportError, match="family 'surface', which does not"):
        mesh_arrays(ring.surface, 0.0, 8, 5, mirror=True, caps=True)
    pytest.importorskip("plotly")
    sv = gs.view(ring, [0.0], out=tmp_path / "r.html", n_u=6, n_v=5, energy=False)
    assert len(sv.figure.data[0].x) == 60 and sv.figure.layout.title.text.startswith("ring r=0.25<br>")
    fig = plots.plot_traces(ring, [0.0], n=50)
    assert [len(line.get_xdata()) for line in fig.axes[0].lines] == [100]  # the mirror half drawn


# ---------------------------------------------------------------- a user's words everywhere
def _texts_of(fig: Any) -> list[str]:
    """Every title, axis label, legend entry and colour-bar label of a matplotlib figure."""
    out = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        if hasattr(ax, "get_zlabel"):
            out.append(ax.get_zlabel())
        legend = ax.get_legend()
        out += [t.get_text() for t in legend.get_texts()] if legend is not None else []
    return out


def _errors(calls: list[Any]) -> list[str]:
    """The message of each call's typed error (each must raise one)."""
    out = []
    for call in calls:
        with pytest.raises(GoursatError) as info:
            call()
        out.append(f"{type(info.value).__name__}: {info.value}")
    return out


def _assert_own_words(texts: list[str]) -> None:
    foreign = [t for t in texts if FOREIGN.search(t)]
    assert not foreign, f"a user surface's messages name the banana's words: {foreign}"


def test_user_surface_mesh_export_words(user: gs.GoursatSurface, tmp_path: Path) -> None:
    off_axis = gs.GoursatSurface(
        U1="1.2 + c*cos(u)",
        U2="sin(u) + 0.5",
        V1="cos(v)",
        V2="1.5*sin(v)",
        u_range=(0, 1.5),
        v_range=(-1, 1),
        params={"c": 0.5},
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = write_mesh(user, tmp_path / "u.vtu", 0.3, n_u=12, n_v=8, mirror=True)
        V, _ = mesh_arrays(user, 0.3, 12, 8, mirror=True)
        errors = _errors(
            [
                lambda: write_mesh(user, tmp_path / "c.vtu", 0.3, n_u=12, n_v=8, mirror=True, caps=True),
                lambda: mesh_arrays(off_axis, 0.0, 8, 4, mirror=True),
                lambda: mesh_arrays(user, 0.0, 8, 4, caps=True),
                lambda: write_mesh(user, tmp_path / "h.vtu", 2 * user.h_max, n_u=8, n_v=4),
                lambda: write_mesh("surface", tmp_path / "s.vtu", 0.1),
                lambda: write_mesh(user, tmp_path / "n.vtu", 0.1, nu=0.7),
            ]
        )
    assert p.stat().st_size > 0 and V.shape == (12 * 8 + 11 * 8, 3)  # u = 0 is a seam on y = 0: welded
    assert "family 'surface', which does not" in errors[0] and "mirror: expected the rest contour" in errors[1]
    assert "at u = 0.0 or u = 1.5)" in errors[1]  # the surface's own u_range
    assert "expected a gs.GoursatSurface or a family's member" in errors[4]
    _assert_own_words(errors + [str(w.message) for w in caught])


def test_user_surface_view_words(user: gs.GoursatSurface, tmp_path: Path) -> None:
    pytest.importorskip("plotly")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sv = gs.view(
            user, [0.0, 0.5 * user.h_max, user.h_max], field="bending_density", out=tmp_path / "v.html", n_u=10, n_v=8
        )
        mirrored = gs.view(user, [0.1], out=tmp_path / "m.html", n_u=10, n_v=8, mirror=True, energy=False)
        errors = _errors(
            [
                lambda: gs.view(user, [2 * user.h_max], out=tmp_path / "x.html", n_u=8, n_v=6),
                lambda: gs.view(user, field="curvature", out=tmp_path / "x.html"),
                lambda: gs.view("surface", out=tmp_path / "x.html"),
                lambda: gs.view(user, np.linspace(0, 0.1, 50), out=tmp_path / "x.html", n_u=101, n_v=100, mirror=True),
            ]
        )
    title = sv.figure.layout.title.text
    assert title.startswith("surface c=0.5<br>") and "folds at u = 1" in title and "+ mirror" not in title
    assert len(sv.figure.data[0].x) == 80 and len(mirrored.figure.data[0].x) == 160  # mirrored only when asked
    assert errors[0].startswith("DeformationError") and f"[0, {user.h_max!r}]" in errors[0]  # its own h_max
    assert [m.split(":")[0] for m in errors[1:]] == ["ViewError"] * 3
    names = [getattr(t, "name", "") or "" for t in sv.figure.data]
    _assert_own_words(errors + [title, mirrored.figure.layout.title.text, *names] + [str(w.message) for w in caught])


def test_user_surface_plot_words(user: gs.GoursatSurface) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        shells = plots.plot_shells(user, [0.0, 0.3], field="bending", n_u=10, n_v=8, mirror=True)
        energy = plots.plot_energy(user, [0.0, 0.2, 0.5 * user.h_max, user.h_max], rtol=1e-6)
        traces = plots.plot_traces(user, [0.0, 0.3], n=40)
        errors = _errors(
            [
                lambda: plots.plot_shell(user, 0.1, field="curvature"),
                lambda: plots.plot_shell(user, 2 * user.h_max, n_u=8, n_v=6),
                lambda: plots.plot_shells(user, [], n_u=8, n_v=6),
                lambda: plots.plot_energy(user, [[0.1]]),
                lambda: plots.plot_traces(user, []),
            ]
        )
    assert [ax.get_title() for ax in shells.axes[::2]] == ["bending_density at h = 0", "bending_density at h = 0.3"]
    assert "fold (1 fold)" in _texts_of(energy)
    assert [len(line.get_xdata()) for line in traces.axes[0].lines] == [40, 40]  # a bare surface: no mirror half
    assert any(issubclass(w.category, gs.errors.DivergenceWarning) for w in caught)  # E_b(h_max) = +inf
    assert [m.split(":")[0] for m in errors] == ["PlotError", "DeformationError", "PlotError", "PlotError", "PlotError"]
    _assert_own_words(
        errors + _texts_of(shells) + _texts_of(energy) + _texts_of(traces) + [str(w.message) for w in caught]
    )


@pytest.mark.slow
def test_user_scene_cli_words(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The mesh, view and plot commands on a scene of the user surface: every line they print, and their help."""
    scene = tmp_path / "user.toml"
    scene.write_text(
        '[scene]\nname = "user"\n\n[surface]\nU1 = "1.2 + c*cos(u)"\nU2 = "sin(u)*(1 + 0.2*cos(u))"\n'
        'V1 = "cos(v)"\nV2 = "1.5*sin(v)"\nu_range = [0.0, 1.5]\nv_range = [-1.0, 1.0]\nfolds = [1.0]\n'
        'params = {c = 0.5}\n\n[outputs]\nmesh = {h = 0.2, n_u = 8, n_v = 6, format = "vtu", fields = true}\n',
        encoding="utf-8",
    )
    s, out = str(scene), str(tmp_path)
    ok = [
        ["mesh", s, "--h", "0.2", "--n-u", "8", "--n-v", "6", "--mirror", "--out", f"{out}/m.vtu"],
        ["plot", "shell", s, "--h", "0.2", "--n-u", "8", "--n-v", "6", "--out", f"{out}/p.png"],
        ["plot", "energy", s, "--h", "0", "0.2", "0.4", "--out", f"{out}/e.png"],
        ["plot", "traces", s, "--out", f"{out}/t.png"],
    ]
    bad = [
        ["mesh", s, "--mirror", "--caps", "--out", f"{out}/c.vtu"],
        ["mesh", s, "--h", "5", "--out", f"{out}/h.vtu"],
        ["plot", "shell", s, "--field", "curvature", "--out", f"{out}/f.png"],
    ]
    pytest.importorskip("plotly")
    ok.append(["view", s, "--h", "0", "0.2", "--n-u", "8", "--n-v", "6", "--out", f"{out}/v.html"])
    bad.append(["view", s, "--h", "5", "--out", f"{out}/x.html"])
    printed = []
    for argv in ok + bad:
        assert main(argv) == (0 if argv in ok else 1), argv
        res = capsys.readouterr()
        printed += [res.out, res.err]
    assert "caps: expected a shell closed by its mirror image" in printed[2 * len(ok) + 1]
    for cmd in (["mesh"], ["view"], ["plot"]):
        with pytest.raises(SystemExit):
            main([*cmd, "--help"])
        printed.append(capsys.readouterr().out)
    _assert_own_words(printed)
