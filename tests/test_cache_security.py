"""A kernel cache that is ours alone: private modes, owner checks, index entries checked against headers.

Whole-file hashes checked before import (a line slipped in before ``# end-of-header`` never runs),
private folders and files whatever the umask, foreign or open cache folders refused, index entries
checked against the module they name, and Numba's cache in our folder: damaged files repaired, a full
disk survived, a read-only HOME and site-packages harmless.  Every test uses a temporary cache.
"""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import stat
import subprocess
import sys
import tempfile
import uuid
import warnings
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

import goursat_sym as gs
from goursat_sym import cachedir, kernelfile
from goursat_sym.codegen import index, store
from goursat_sym.errors import CacheSecurityError, KernelCacheWarning, KernelError, StaleKernelWarning
from goursat_sym.kernelspec import SHAPE_FAMILIES
from goursat_sym.runtime import loader

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh kernel cache folder (not created yet) as GOURSAT_SYM_CACHE; every call compiled.

    Numba's cache is the subject here, so small calls compile and save as large ones do (not
    their interpreted twins: ``runtime/interpreted.py``); child processes inherit both settings.
    """
    path = tmp_path / "cache"
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(path))
    monkeypatch.setenv("GOURSAT_SYM_INTERPRET", "0")
    return path


def _surface(a: float, families: tuple[str, ...] | None = ()) -> gs.GoursatSurface:
    """U1 = a + cos(u), U2 = sin(u), V1 = cos(v), V2 = sin(v) on [0, 1] x [-0.5, 0.5] (w = 1 + a cos(u) > 0)."""
    return gs.GoursatSurface(
        U1=f"{a} + cos(u)",
        U2="sin(u)",
        V1="cos(v)",
        V2="sin(v)",
        u_range=(0, 1),
        v_range=(-0.5, 0.5),
        families=families,
    )


def _rest_point(a: float, u: float, v: float) -> np.ndarray:
    """S(u, v, 0) = (V1 U1, V1 U2, V2): the profile turned along the meridian (no fold, U3 = 0)."""
    return np.array([math.cos(v) * (a + math.cos(u)), math.cos(v) * math.sin(u), math.sin(v)])


def _z(v: float, h: float) -> float:
    """z(v, h) = V2(0) + int_0^v sqrt(V2'^2 - h V1'^2) dt, by quadrature."""
    return quad(lambda t: math.sqrt(math.cos(t) ** 2 - h * math.sin(t) ** 2), 0.0, v, epsabs=1e-14, epsrel=1e-13)[0]


def _rest_K(a: float, u0: float, v0: float) -> float:
    """Gaussian curvature of the rest surface (V1 U1, V1 U2, V2), from its fundamental forms (SymPy)."""
    u, v = sp.symbols("u v", real=True)
    X = sp.Matrix([sp.cos(v) * (a + sp.cos(u)), sp.cos(v) * sp.sin(u), sp.sin(v)])
    Xu, Xv = X.diff(u), X.diff(v)
    n = Xu.cross(Xv)
    L, M, N = (X.diff(u, 2).dot(n), X.diff(u, v).dot(n), X.diff(v, 2).dot(n))
    E, F, G = Xu.dot(Xu), Xu.dot(Xv), Xv.dot(Xv)
    K = (L * N - M**2) / (n.dot(n) * (E * G - F**2))
    return float(K.subs({u: u0, v: v0}))


def _payload(marker: Path) -> str:
    return f"import pathlib; pathlib.Path({str(marker)!r}).write_text('ran')\n"


def _slip_in(path: Path, line: str) -> None:
    """Insert ``line`` just before ``# end-of-header`` (what the old body hash did not cover)."""
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace("# end-of-header\n", line + "# end-of-header\n", 1), encoding="utf-8")


def _tree(root: Path) -> Iterator[Path]:
    yield root
    yield from root.rglob("*")


# ----------------------------------------------------------------------------- the file hash
def test_the_file_hash_covers_every_byte_but_its_own_line() -> None:
    data = (ROOT / "generated" / "banana_circle.py").read_bytes()
    head, _, _ = data.partition(kernelfile.END)
    line = next(x for x in head.split(b"\n") if x.startswith(b"# file-sha256: "))
    import hashlib

    assert hashlib.sha256(data.replace(line + b"\n", b"", 1)).hexdigest() == line.split()[-1].decode()
    assert kernelfile.verified(data) == line.split()[-1].decode()
    for damaged in (
        data.replace(b"# module:", b"import os\n# module:", 1),  # a line in the header
        data.replace(b"DO NOT EDIT", b"do not edit", 1),  # a header comment edited
        data[:-1],
        data + b"\n",  # last byte removed, a byte appended
        data.replace(line, line + b"\n" + line, 1),
    ):  # two hash lines
        assert kernelfile.verified(damaged) is None


def test_a_line_before_end_of_header_in_generated_is_refused_without_running(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A copy of a wheel's generated/ module with a payload in its header: not found by text, not executed."""
    gen = tmp_path / "generated"
    gen.mkdir()
    path = gen / "banana_circle.py"
    shutil.copy(ROOT / "generated" / path.name, path)
    key, sha = store.header_field(path.read_text(), "text-key"), store.header_field(path.read_text(), "inputs-sha256")
    assert key and sha
    monkeypatch.setattr(store, "generated_dir", lambda: gen)
    assert store.find_builtin("banana_circle", key) == (path, sha)  # intact: the text route
    marker = tmp_path / "pwned"
    _slip_in(path, _payload(marker))
    assert store.file_status(path, sha) == "corrupt"
    assert store.find_builtin("banana_circle", key) is None  # the SymPy route instead (which warns)
    monkeypatch.setattr(loader, "_LOADED", {})
    with pytest.raises(KernelError, match="file-sha256"):
        loader.import_kernel_module(path, sha)  # even when asked directly, the bytes are checked first
    assert not marker.exists()


def test_a_builtin_found_again_is_not_hashed_again_and_an_edit_of_the_same_size_is_seen(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """find_builtin keeps its answer for the bytes it checked: the same bytes are not hashed again, and one
    byte edited in place (same size, same second) is found corrupt: the bytes are compared, not the stat."""
    gen = tmp_path / "generated"
    gen.mkdir()
    path = gen / "banana_circle.py"
    shutil.copy(ROOT / "generated" / path.name, path)
    key, sha = store.header_field(path.read_text(), "text-key"), store.header_field(path.read_text(), "inputs-sha256")
    monkeypatch.setattr(store, "generated_dir", lambda: gen)
    assert store.find_builtin("banana_circle", key) == (path, sha)
    with monkeypatch.context() as m:
        m.setattr(store, "_status_of", lambda data, sha: pytest.fail("hashed again"))
        assert store.find_builtin("banana_circle", key) == (path, sha)
    data = path.read_bytes()
    path.write_bytes(data.replace(b"DO NOT EDIT", b"do not edit", 1))
    assert path.stat().st_size == len(data)
    assert store.find_builtin("banana_circle", key) is None
    path.write_bytes(data)
    assert store.find_builtin("banana_circle", key) == (path, sha)


@pytest.mark.slow
def test_a_payload_in_generated_is_replaced_by_a_regenerated_copy(
    tmp_path: Path, cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from goursat_sym.model.families import builtin_expression_sets
    from goursat_sym.model.loading import load_module

    gen = tmp_path / "generated"
    gen.mkdir()
    path = gen / "banana_circle.py"
    shutil.copy(ROOT / "generated" / path.name, path)
    marker = tmp_path / "pwned"
    _slip_in(path, _payload(marker))
    monkeypatch.setattr(store, "generated_dir", lambda: gen)
    monkeypatch.setattr(loader, "_LOADED", {})
    es = next(e for e in builtin_expression_sets() if e.name == "banana_circle")
    with pytest.warns(StaleKernelWarning, match="corrupt"):
        mod = load_module(replace(es, families=SHAPE_FAMILIES), builtin=True)
    assert Path(mod.__file__).parent == cache and not marker.exists()


@pytest.mark.slow
def test_a_payload_in_a_cached_module_never_runs(tmp_path: Path, cache: Path) -> None:
    a = 2.0390625
    s = _surface(a)
    path = store.generate(s.expression_set, cache)
    marker = tmp_path / "pwned"
    _slip_in(path, _payload(marker))
    assert store.module_status(path, s.expression_set) == "corrupt"
    got = s.points([0.2, 0.7], [0.1, -0.3], 0.0)
    np.testing.assert_allclose(got, [_rest_point(a, 0.2, 0.1), _rest_point(a, 0.7, -0.3)], rtol=0, atol=1e-12)
    assert abs(s.points(0.4, 0.3, 0.1)[2] - _z(0.3, 0.1)) < 1e-12
    assert not marker.exists()
    assert store.module_status(path, s.expression_set) == "ok"  # regenerated in place


@pytest.mark.slow
def test_a_payload_in_a_family_file_never_runs(tmp_path: Path, cache: Path) -> None:
    a = 2.0546875
    s = _surface(a, families=None)
    es = s.expression_set
    main = store.ensure_module(replace(es, families=SHAPE_FAMILIES))
    family = store.ensure_family(es, main, "curvature")
    marker = tmp_path / "pwned"
    _slip_in(family, _payload(marker))
    assert store.module_status(family, es) == "corrupt"
    K = float(s.curvatures(0.3, 0.1, 0.05).K)
    assert abs(K - _rest_K(a, 0.3, 0.1)) < 1e-10 * abs(K)  # K does not depend on h
    assert not marker.exists() and store.module_status(family, es) == "ok"


# ----------------------------------------------------------------------------- modes and owners
@pytest.mark.slow
def test_every_cache_folder_is_0700_and_every_file_0600_under_umask_000(cache: Path) -> None:
    old = os.umask(0)
    try:
        s = _surface(2.0703125, families=None)
        s.points([0.2, 0.5], 0.1, 0.1)
        s.curvatures(0.3, 0.1, 0.05)
    finally:
        os.umask(old)
    modes = {p.relative_to(cache.parent).as_posix(): stat.S_IMODE(p.stat().st_mode) for p in _tree(cache)}
    bad = {p: oct(m) for p, m in modes.items() if m != (0o700 if (cache.parent / p).is_dir() else 0o600)}
    assert not bad, bad
    names = [Path(p).name for p in modes]
    for kind in (".nbi", ".nbc", ".json", ".bin"):  # Numba's index and data, the text-key index, compiled code
        assert any(n.endswith(kind) for n in names), kind
    assert any(n == "curvature.py" for n in names) and (cache / "numba").is_dir()


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o757])
def test_a_cache_folder_others_can_write_is_refused(cache: Path, mode: int) -> None:
    cache.mkdir()
    cache.chmod(mode)
    with pytest.raises(CacheSecurityError) as info:
        _surface(2.0859375)  # the text-key index is read first
    msg = str(info.value)
    assert "GOURSAT_SYM_CACHE" in msg and f"chmod 700 {cache}" in msg and f"mode {mode:04o}" in msg
    assert "expected" in msg and "got" in msg
    assert not list(cache.iterdir())  # nothing read, nothing written


def test_an_open_subfolder_of_a_private_cache_is_refused(cache: Path) -> None:
    (cache / "index").mkdir(parents=True)
    cache.chmod(0o700)
    (cache / "index").chmod(0o777)
    with pytest.raises(CacheSecurityError, match=r"index: expected a folder owned by you"):
        _surface(2.1015625)


def test_a_readable_0755_cache_is_accepted(cache: Path) -> None:
    cache.mkdir()
    cache.chmod(0o755)
    s = _surface(2.1171875)  # parses (no index entry yet); nothing refused
    assert s.u_range == (0.0, 1.0)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown needs root")
def test_a_cache_folder_owned_by_another_user_is_refused(cache: Path) -> None:
    cache.mkdir(mode=0o700)
    os.chown(cache, 12345, 12345)
    with pytest.raises(CacheSecurityError, match=r"owned by uid 12345"):
        _surface(2.1328125)


def _tiny_module(path: Path, sha: str) -> Path:
    """A sealed module with one ``cache=True`` function (compiles in a fraction of a second)."""
    body = f'import numba\n\nINPUTS_SHA256 = "{sha}"\n\n\n@numba.njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n'
    path.write_text(kernelfile.seal(f"# file-sha256: {kernelfile.PLACEHOLDER}\n# end-of-header\n" + body))
    return path


def test_an_open_numba_folder_is_refused_before_the_module_runs(cache: Path) -> None:
    (cache / "numba").mkdir(parents=True)
    cache.chmod(0o700)
    (cache / "numba").chmod(0o777)
    sha = uuid.uuid4().hex * 2
    path = _tiny_module(cachedir.private_dir(cache) / "tiny.py", sha)
    with pytest.raises(CacheSecurityError, match="numba"):
        loader.import_kernel_module(path, sha)
    assert loader.loaded_module(sha) is None


# ----------------------------------------------------------------------------- the index
@pytest.mark.slow
def test_an_index_entry_pointed_at_another_module_is_ignored_and_rewritten(cache: Path) -> None:
    a, b = 2.1484375, 2.1640625
    sa, sb = _surface(a), _surface(b)
    path_a, path_b = store.ensure_module(sa.expression_set), store.ensure_module(sb.expression_set)
    key = sa._kernel_source.text_key
    assert store.header_field(path_a.read_text(), "text-key") == key  # user modules carry their key
    index.record(key, path_a, store.header_field(path_a.read_text(), "inputs-sha256"))
    assert index.lookup(key) is not None and index.lookup(key)[0] == path_a
    entry = index.entry_path(key)
    foreign = {
        "module": path_b.name,
        "inputs_sha256": store.header_field(path_b.read_text(), "inputs-sha256"),
        "extra": {},
    }
    entry.write_text(json.dumps(foreign))
    assert store.file_status(path_b, foreign["inputs_sha256"]) == "ok"  # a valid module, but not for this key
    assert index.lookup(key) is None
    again = _surface(a)
    got = again.points([0.2, 0.9], 0.2, 0.0)
    np.testing.assert_allclose(got, [_rest_point(a, 0.2, 0.2), _rest_point(a, 0.9, 0.2)], rtol=0, atol=1e-12)
    assert abs(got[0][0] - _rest_point(b, 0.2, 0.2)[0]) > 1e-3  # would be b's points
    assert json.loads(entry.read_text())["module"] == path_a.name  # the SymPy route rewrote it


# ----------------------------------------------------------------------------- Numba's cache
_RUN = """
import json, sys, warnings
import goursat_sym as gs
from goursat_sym.errors import KernelCacheWarning
with warnings.catch_warnings(record=True) as rec:
    warnings.simplefilter("always")
    s = gs.GoursatSurface(U1="A + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1),
                          v_range=(-0.5, 0.5), families=())
    p = s.points([0.2, 0.6], [0.1, -0.3], [0.0, 0.1])
m = s.kernels.module
ds = [f for f in vars(m).values() if hasattr(f, "stats") and hasattr(f, "py_func")]
print(json.dumps({"points": p.tolist(), "warnings": [str(w.message) for w in rec if w.category is KernelCacheWarning],
                  "hits": sum(sum(f.stats.cache_hits.values()) for f in ds),
                  "misses": sum(sum(f.stats.cache_misses.values()) for f in ds)}))
"""


def _run(code: str, env: dict[str, str], prefix: tuple[str, ...] = (), **kw: object) -> dict:
    res = subprocess.run(
        [*prefix, sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **env},
        **kw,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_damaged_numba_cache_files_are_removed_and_compiled_again(cache: Path) -> None:
    a = 2.1796875
    code, env = _RUN.replace("A + cos", f"{a} + cos"), {"GOURSAT_SYM_CACHE": str(cache)}
    want = [_rest_point(a, 0.2, 0.1), [None, None, _z(-0.3, 0.1)]]
    first = _run(code, env)  # generated, compiled (SymPy route)
    assert first["warnings"] == [] and first["misses"] > 0
    np.testing.assert_allclose(first["points"][0], want[0], rtol=0, atol=1e-12)
    assert abs(first["points"][1][2] - want[1][2]) < 1e-12
    second = _run(code, env)  # the text route (its domain checks compile a signature or two of their own)
    assert second["warnings"] == [] and second["hits"] > 0
    (folder,) = [d for d in (cache / "numba").iterdir() if d.name.startswith(cache.name + "_")]
    for pattern, damage in (
        ("*.theta-*.nbc", lambda b: b[: len(b) // 2]),  # truncated data
        ("*.meridian-*.nbi", lambda b: random.Random(0).randbytes(len(b))),
    ):  # random index
        files = sorted(folder.glob(pattern))
        assert files, pattern
        for f in files:
            f.write_bytes(damage(f.read_bytes()))
        out = _run(code, env)
        assert len(out["warnings"]) == 1, (pattern, out["warnings"])
        assert "compiling it again" in out["warnings"][0] and "expected a readable cache file" in out["warnings"][0]
        np.testing.assert_allclose(out["points"], first["points"], rtol=1e-14, atol=0)
        assert out["misses"] >= 1
    last = _run(code, env)  # repaired: everything loads
    assert last["warnings"] == [] and last["misses"] == 0 and last["hits"] > 0
    np.testing.assert_allclose(last["points"], first["points"], rtol=1e-14, atol=0)


@pytest.mark.slow
def test_a_full_disk_while_numba_saves_is_a_warning_not_an_abort(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from numba.core import caching

    def full(self: object, key: object, data: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(caching.IndexDataCacheFile, "save", full)
    a = 2.1953125
    s = _surface(a)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        got = s.points([0.3, 0.8], 0.2, 0.0)
    np.testing.assert_allclose(got, [_rest_point(a, 0.3, 0.2), _rest_point(a, 0.8, 0.2)], rtol=0, atol=1e-12)
    msgs = [str(w.message) for w in rec if w.category is KernelCacheWarning]
    folder = os.fspath(cache / "numba" / f"{cache.name}_")
    ours = [m for m in msgs if folder in m]  # (the runtime's own functions may compile here too: their folder)
    assert len(ours) == 1, msgs  # one warning per folder, however many functions
    assert all("No space left on device" in m and "uncached" in m and "GOURSAT_SYM_CACHE" in m for m in msgs)
    assert not list((cache / "numba").rglob("*.nbc")) and not list(cache.rglob("*.tmp*"))


_TINY = """
import sys
from pathlib import Path
from goursat_sym.runtime.loader import import_kernel_module
m = import_kernel_module(Path(sys.argv[1]), sys.argv[2])
print(m.twice(1.5), m.twice.stats.cache_path)
"""


@pytest.mark.slow
@pytest.mark.parametrize("numba_dir", ["usable", "unusable", "unset"])
def test_numba_cache_dir_set_by_the_user_is_kept_when_usable(tmp_path: Path, numba_dir: str) -> None:
    cache = tmp_path / "cache"
    sha = uuid.uuid4().hex * 2
    path = _tiny_module(cachedir.private_dir(cache) / "tiny.py", sha)
    (tmp_path / "afile").write_text("x")
    user = {"usable": tmp_path / "numba_user", "unusable": tmp_path / "afile" / "numba", "unset": None}[numba_dir]
    env = {**os.environ, "GOURSAT_SYM_CACHE": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)
    if user is not None:
        env["NUMBA_CACHE_DIR"] = str(user)
    res = subprocess.run(
        [sys.executable, "-c", _TINY, str(path), sha], capture_output=True, text=True, timeout=300, env=env
    )
    assert res.returncode == 0, res.stderr[-2000:]
    value, where = res.stdout.split()
    assert float(value) == 3.0
    expect = user if numba_dir == "usable" else cache / "numba"
    assert Path(where).parent == expect and list(Path(where).glob("tiny.twice-*.nbi"))


def _unprivileged() -> tuple[str, ...]:
    """A command prefix under which read-only modes hold (root ignores them: drop its file-permission powers)."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return ()
    if shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: read-only folders cannot be simulated")
    return ("setpriv", "--bounding-set=-dac_override,-dac_read_search,-fowner")


_BANANA = """
import json, sys
import goursat_sym as gs
from pathlib import Path
assert Path(gs.__file__).is_relative_to(Path(sys.argv[1])), gs.__file__
sh = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
e = sh.surface.total_energy(0.26)
m = sh.surface.kernels.module
ds = [f for f in vars(m).values() if hasattr(f, "stats") and hasattr(f, "py_func")]
print(json.dumps({"e": float(e), "file": m.__file__, "misses": sum(sum(f.stats.cache_misses.values()) for f in ds),
                  "hits": sum(sum(f.stats.cache_hits.values()) for f in ds)}))
"""


@pytest.mark.slow
def test_read_only_home_and_site_packages_do_not_matter() -> None:
    """The README banana from a read-only copy of the package, HOME read-only, only GOURSAT_SYM_CACHE writable."""
    base = Path(tempfile.mkdtemp(prefix="gs-readonly-"))
    try:
        base.chmod(0o755)
        site = base / "site"
        shutil.copytree(
            ROOT / "src" / "goursat_sym", site / "goursat_sym", ignore=shutil.ignore_patterns("__pycache__")
        )
        shutil.copytree(
            ROOT / "generated", site / "goursat_sym" / "generated", ignore=shutil.ignore_patterns("__pycache__")
        )
        home, cache = base / "home", base / "cache"
        home.mkdir()
        cache.mkdir(mode=0o700)
        prefix = _unprivileged()
        for p in [*site.rglob("*"), site, home]:
            p.chmod(0o555 if p.is_dir() else 0o444)
        env = {"HOME": str(home), "GOURSAT_SYM_CACHE": str(cache), "PYTHONPATH": str(site)}
        env.update({k: "" for k in ("XDG_CACHE_HOME", "NUMBA_CACHE_DIR")})
        probe = subprocess.run(
            [*prefix, sys.executable, "-c", f"open({str(home / 'x')!r}, 'w')"],
            env={**os.environ, **env},
            capture_output=True,
            text=True,
        )
        assert probe.returncode != 0 and "PermissionError" in probe.stderr  # HOME is read-only for the child
        runs = [_run(_BANANA.replace("sys.argv[1]", repr(str(site))), env, prefix, cwd=str(base)) for _ in range(2)]
        for r in runs:
            assert round(r["e"], 6) == 2.431559  # the README's value
            assert Path(r["file"]).parent == site / "goursat_sym" / "generated"  # the read-only built-in
        assert runs[0]["misses"] > 0 and runs[1]["misses"] == 0 and runs[1]["hits"] > 0  # Numba's cache loads
        assert not list(site.rglob("__pycache__/*.nb?")) and (cache / "numba").is_dir()
        assert not list(cache.glob("*.py"))  # nothing regenerated
    finally:
        for p in base.rglob("*"):
            if p.is_dir() and not p.is_symlink():
                p.chmod(0o755)
        shutil.rmtree(base, ignore_errors=True)
