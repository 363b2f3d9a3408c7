"""One Lie-stage benchmark case, run by bench/run.py in a fresh process (clean sympy cache,
a hard kill possible when a budget is exceeded).

    python bench/lie_worker.py nhgen SPEC 3,4,5 BUDGET
    python bench/lie_worker.py nhgen-separate SPEC 3,4,5 BUDGET
    python bench/lie_worker.py naive SPEC 3,4,5 BUDGET

Prints one JSON object per line (flushed), so the parent keeps every finished degree even if
it has to kill this process:

* ``{"event": "system", ...}`` first;
* ``nhgen``: ONE ``hall_fields(HallBasis(m, 5), system.fields, states)`` call, timed at the
  degree boundaries (see :func:`run_nhgen`), and per degree d a ``cfs_matrix(HallBasis(m, d),
  h)``, each after ``sympy.core.cache.clear_cache()``; ``nhgen-separate``: a fresh
  ``hall_fields(HallBasis(m, d), ...)`` per degree instead (slower to run, same figures);
* ``naive``: ONE pass over the P. Hall basis of the largest degree, in basis order (degree by
  degree), every bracket as ``(g.jacobian(x)*f - f.jacobian(x)*g).applyfunc(sympy.simplify)``
  on ``system.concrete(system.fields)``, with the cumulative time printed when the last bracket
  of each degree is done. The depth-d basis is a prefix of the depth-5 one, so that
  cumulative time is exactly the work of a from-scratch naive run to degree d. The budget is
  checked after every simplified entry; past it the worker reports ``exceeded`` and stops.

Every degree line carries the values of that degree's brackets at seeded sample points
(default parameters) so the parent can check that both approaches give the same fields.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import sympy  # noqa: E402
from sympy.core.cache import clear_cache  # noqa: E402

from gen.contact import build_system  # noqa: E402
from gen.geometry.tidy import tidy  # noqa: E402
from gen.lie import HallBasis, cfs_matrix, hall_fields  # noqa: E402
from gen.lie.analysis import sample_states  # noqa: E402
from gen.spec import load_spec  # noqa: E402

SAMPLES = 12


def emit(**record):
    print(json.dumps(record), flush=True)


def warm_up():
    """First calls of trigsimp/cancel/simplify import and build lazily; do that untimed."""
    y = sympy.Symbol("_warm")
    tidy(sympy.sin(y) ** 2 / sympy.cos(y) + sympy.cos(y))
    sympy.simplify(sympy.sin(y) ** 2 + sympy.cos(y) ** 2 + sympy.tan(y) / (1 + y))
    clear_cache()


def values(system, columns, points):
    """(SAMPLES, n, k) values of sympy columns at ``points``, default parameters."""
    if not columns:
        return []
    matrix = system.concrete(sympy.Matrix.hstack(*columns))
    fn = sympy.lambdify(list(system.states) + list(system.params), list(matrix), "numpy", cse=True)
    defaults = [float(v) for v in system.params.values()]
    out = np.empty((len(points), matrix.rows * matrix.cols))
    for i, point in enumerate(points):
        out[i] = np.array([float(v) for v in fn(*point, *defaults)], dtype=float)
    return out.reshape(len(points), matrix.rows, matrix.cols).tolist()


def ops(system, columns, concrete):
    exprs = [e for c in columns for e in (system.concrete(c) if concrete else c)]
    return int(sum(sympy.count_ops(e) for e in exprs)), sum(1 for e in exprs if e != 0)


def run_nhgen(system, degrees, points, separate=False):
    """``separate``: a fresh ``hall_fields(HallBasis(m, d))`` per degree. Otherwise one call
    at the largest degree, timed at the degree boundaries through its ``progress`` callback
    (called before each bracket): the depth-d basis is a prefix of it and ``hall_fields``
    builds brackets in basis order, so the time to the first bracket of degree d + 1 is the
    time a depth-d call takes, without repeating the lower degrees' work."""
    top_degree = max(degrees)
    marks = {}
    if not separate:
        basis_all = HallBasis(system.m, top_degree)
        degree_of = dict(zip(basis_all.labels, basis_all.degrees))
        clear_cache()
        t0 = time.perf_counter()

        def progress(message):
            d = degree_of[message.split(" ", 1)[1]]
            if d - 1 not in marks:
                marks[d - 1] = time.perf_counter() - t0

        fields_all = hall_fields(basis_all, system.fields, system.states, progress)
        marks[top_degree] = time.perf_counter() - t0
    for d in degrees:
        if separate:
            clear_cache()
            t0 = time.perf_counter()
            basis = HallBasis(system.m, d)
            fields = hall_fields(basis, system.fields, system.states)
            hall_s = time.perf_counter() - t0
        else:
            basis = HallBasis(system.m, d)
            assert basis.labels == basis_all.labels[:len(basis)]
            fields, hall_s = fields_all[:len(basis)], marks[d]
        clear_cache()
        h = sympy.symbols(f"h1:{len(basis) + 1}")
        t0 = time.perf_counter()
        A = cfs_matrix(basis, h)
        cfs_s = time.perf_counter() - t0
        top = [fields[i] for i in basis.of_degree(d)]
        total, nonzero = ops(system, top, bool(system.abstract))
        emit(event="degree", degree=d, seconds=hall_s, cfs_seconds=cfs_s, basis_size=len(basis),
             brackets_of_degree=len(top), ops=total, nonzero_entries=nonzero,
             ops_all=ops(system, fields, bool(system.abstract))[0], timing="separate" if separate else "prefix",
             cfs_ops=int(sum(sympy.count_ops(e) for e in A)), values=values(system, top, points))


def run_naive(system, degrees, points, budget):
    x = sympy.Matrix(system.states)
    G = system.concrete(system.fields)
    basis = HallBasis(system.m, max(degrees))
    fields = []
    t0 = time.perf_counter()
    for k, (tree, d) in enumerate(zip(basis.elements, basis.degrees)):
        if isinstance(tree, int):
            fields.append(G[:, tree])
        else:
            f, g = fields[basis.index[tree[0]]], fields[basis.index[tree[1]]]
            raw = g.jacobian(x) * f - f.jacobian(x) * g
            entries = []
            for e in raw:
                entries.append(sympy.simplify(e))
                if time.perf_counter() - t0 > budget:
                    emit(event="exceeded", degree=d, elapsed=time.perf_counter() - t0,
                         bracket=basis.labels[k], brackets_done=k - system.m)
                    return
            fields.append(sympy.Matrix(len(entries), 1, entries))
        last_of_degree = k + 1 == len(basis) or basis.degrees[k + 1] != d
        if last_of_degree and d in degrees:
            elapsed = time.perf_counter() - t0
            top = [fields[i] for i in basis.of_degree(d)]
            total, nonzero = ops(system, top, False)
            emit(event="degree", degree=d, seconds=elapsed, basis_size=k + 1,
                 brackets_of_degree=len(top), ops=total, nonzero_entries=nonzero,
                 ops_all=ops(system, fields, False)[0], values=values(system, top, points))
            t0 = time.perf_counter() - elapsed  # computing the check values above is not timed


def main(argv):
    approach, spec_path, degrees, budget = argv[0], argv[1], argv[2], float(argv[3])
    degrees = sorted(int(d) for d in degrees.split(","))
    t0 = time.perf_counter()
    system = build_system(load_spec(spec_path))
    points = sample_states(system.state_boxes(), SAMPLES, seed=1)
    warm_up()
    emit(event="system", name=system.name, n=system.n, m=system.m, inputs=list(system.inputs),
         abstract=bool(system.abstract), build_seconds=time.perf_counter() - t0,
         G_ops=int(sum(sympy.count_ops(e) for e in system.concrete(system.fields))))
    if approach in ("nhgen", "nhgen-separate"):
        run_nhgen(system, degrees, points, separate=approach == "nhgen-separate")
    elif approach == "naive":
        run_naive(system, degrees, points, budget)
    else:
        raise SystemExit(f"unknown approach {approach!r}")
    emit(event="done")


if __name__ == "__main__":
    main(sys.argv[1:])
