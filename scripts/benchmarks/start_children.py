"""The programs the start-up section runs in fresh interpreters, each timing its own stages.

Every child records ``[label, time.time()]`` marks (the first, ``"start"``, is
its first statement) and prints one JSON object on its last stdout line:
``{"marks": [...], "modules": {...}, ...}``; ``modules`` says whether SymPy and
``scipy.optimize`` were imported by the end.  The parent knows the launch time,
so the marks give the interpreter's start, each stage and the exit.

>>> script = readme_script("## Ten lines\\n\\n```pycon\\n>>> x = 1 + 1\\n>>> x\\n2\\n\\n```\\n")
>>> "x = 1 + 1" in script and "_mark('x')" in script
True
"""

from __future__ import annotations

import re

__all__ = ["MODULES_JSON", "CLI_CHILD", "BANANA_CHILD", "USER_CHILD", "SWEEP_CHILD", "readme_script"]

#: The expression (in a child) that reports the heavy optional imports.
MODULES_JSON = '{"sympy": "sympy" in sys.modules, "scipy.optimize": "scipy.optimize" in sys.modules}'

#: ``goursat-sym ARGV...`` as the console script runs it (``from goursat_sym.app.cli import main``; ``main(argv)``).
CLI_CHILD = r"""
import json, sys, time
_marks = [["start", time.time()]]
from goursat_sym.app.cli import main
_marks.append(["import goursat_sym.app.cli", time.time()])
try:
    rc = main(json.loads(sys.argv[1]))
except SystemExit as e:  # argparse's --help
    rc = e.code
_marks.append(["command", time.time()])
sys.stdout.flush()
print("\n" + json.dumps({"marks": _marks, "rc": rc, "modules": __MODULES__}))
""".replace("__MODULES__", MODULES_JSON)

#: A new process to the first energy of a built-in banana (``generated/banana.py`` and its Numba cache).
BANANA_CHILD = r"""
import json, sys, time
_marks = [["start", time.time()]]
import goursat_sym as gs
banana = gs.banana
_marks.append(["imports", time.time()])
sh = banana(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94, fold="tangent")
_marks.append(["construction", time.time()])
e = float(sh.surface.total_energy(0.1, rtol=1e-8))
_marks.append(["first total_energy", time.time()])
print(json.dumps({"marks": _marks, "energy": e, "modules": __MODULES__}))
""".replace("__MODULES__", MODULES_JSON)

#: A user surface no cache has seen (one piece, one fold; U1 = c + cos u with c from argv), to the first
#: points and then the first total energy.
USER_CHILD = r"""
import json, sys, time
_marks = [["start", time.time()]]
import goursat_sym as gs
GoursatSurface = gs.GoursatSurface
_marks.append(["imports", time.time()])
s = GoursatSurface(U1=sys.argv[1] + " + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
                   u_range=(0.0, 2.0), v_range=(-1.0, 1.0), folds=(1.0,))
_marks.append(["construction", time.time()])
s.compiled
_marks.append(["s.compiled", time.time()])
p = s.points([0.5, 1.5], 0.3, 0.5)
_marks.append(["first points", time.time()])
e = float(s.total_energy(0.5, rtol=1e-8))
_marks.append(["first total_energy", time.time()])
print(json.dumps({"marks": _marks, "energy": e, "points": p.tolist(), "modules": __MODULES__}))
""".replace("__MODULES__", MODULES_JSON)

#: Two sweep calls in one new process (argv: quantity, workers, grid as JSON); with workers > 1 the pool is
#: then closed and a new one timed to its workers' first answers (spawn, imports, warm-up).
SWEEP_CHILD = r"""
import hashlib, json, sys, time
from goursat_sym.app.sweep import close_pool, sweep
from goursat_sym.app.sweep.pool import local_pool
q, workers, grid = json.loads(sys.argv[1])
out = {}
for k in ("first", "second"):
    t0 = time.perf_counter()
    table = sweep(q, grid, workers=workers, progress=False)
    out[k] = time.perf_counter() - t0
out["sha256"] = hashlib.sha256(table.to_csv_text().encode()).hexdigest()
out["parent_modules"] = __MODULES__
if workers > 1:
    close_pool()
    t0 = time.perf_counter()
    pool = local_pool(workers)
    ready = {}
    probe = "(__import__('os').getpid(), 'sympy' in __import__('sys').modules)"
    while len(ready) < workers and time.perf_counter() - t0 < 60:
        # a round of `workers` probes at once: the pool spawns a process per submit while none is idle
        for f in [pool.submit(eval, probe) for _ in range(workers)]:
            pid, has_sympy = f.result()
            ready.setdefault(pid, (time.perf_counter() - t0, has_sympy))
        time.sleep(0.01)
    out["worker_ready"] = sorted(t for t, _ in ready.values())
    out["worker_sympy"] = any(s for _, s in ready.values())
print(json.dumps(out))
""".replace("__MODULES__", MODULES_JSON)


def readme_script(readme: str) -> str:
    """The ```pycon block under ``## Ten lines`` of the README as a script that marks the time after each statement.

    Statements are the ``>>>`` lines with their ``...`` continuations; expected
    output lines are dropped.  Raises ValueError if the block is not there.
    """
    m = re.search(r"^## Ten lines\s*$.*?^```pycon\s*$(.*?)^```\s*$", readme, flags=re.M | re.S)
    if m is None:
        raise ValueError(
            "README: expected a ```pycon block under '## Ten lines', got none. "
            "Point the benchmark at the project's README.md."
        )
    statements: list[list[str]] = []
    for line in m.group(1).splitlines():
        if line.startswith(">>> "):
            statements.append([line[4:]])
        elif line.startswith("... ") and statements:
            statements[-1].append(line[4:])
    out = [
        "import json, sys, time",
        "_marks = [['start', time.time()]]",
        "def _mark(label):",
        "    _marks.append([label, time.time()])",
    ]
    for st in statements:
        label = st[0].split("#")[0].strip()
        if len(label) > 40 and "(" in label:
            label = label[: label.index("(")] + "(...)"
        out += st + [f"_mark({label!r})"]
    out.append(f"print(json.dumps({{'marks': _marks, 'modules': {MODULES_JSON}}}))")
    return "\n".join(out) + "\n"
