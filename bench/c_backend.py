"""Compiled C backend benchmark against every baseline, one command:

    python bench/c_backend.py [--sizes 100000,1000000] [--repeat 5] [--textbook-points 10000]
                              [--out bench/out] [--scaling]

For sphere_on_sphere ``vector_fields`` and ``extended_fields`` and harmonic_on_plane
``vector_fields``, on the same (N, n) state buffer:

* ``numpy``: the generated numpy kernel (``check=False``);
* ``lambdify``: plain ``sympy.lambdify`` of nhgen's expression matrix (definitions
  substituted), no cse; ``lambdify_cse``: the same with ``cse=True``;
* ``textbook``: Montana's equations derived in plain sympy by the textbook formulas
  (bench/textbook.py, no simplification, nothing from gen/), lambdified. It is far too slow
  to run on 10^5-10^6 states, so it is timed on the first ``--textbook-points`` states of the
  same buffer and its time scaled by N / points (at 10^4 points its numpy temporaries stay
  in cache: the scaling favours the baseline);
* ``c_1thread`` / ``c_2threads``: the C backend (``--backend c``);
* ``c_source_1thread`` (extended_fields only, a what-if): the C kernel it selects columns of
  (``hall_fields``), without the column selection's copy of the result;
* ``casadi_map_c``: CasADi's C of ``f.map(N, "serial")`` (parameters passed once), compiled
  with ``cc -O3 -march=native`` and called through ``Function.buffer()`` (no copies);
  ``casadi_compile_c``: the CasADi module's documented path, ``evaluator(compile_c(...))``;
* ``copy_floor``: ``np.copyto`` of as many bytes as x plus the output into a preallocated
  array (memory traffic); ``copy_floor_fresh``: the same into a freshly allocated array, as
  every kernel call allocates its result (first-touch page faults; on this VM they cost more
  than the copy at 10^6 points).

With ``--scaling`` only the C backend's thread scaling is measured instead: ``threads=1``
against ``threads=2`` on the same buffer, the calls alternated (1, 2, 1, 2, …) so that a
change of the machine's load hits both alike, medians of ``--repeat``; each with a fresh
result per call and into one preallocated result (``out=``); for the cases above
and for the regrasp Ψ of examples/planar3r_regrasp.yaml through the nested entry (σ (N/257,
1, 13) against 257 shared λ: threads split the samples).

Every method is checked against the numpy kernel before it is timed (relative 1e-12).
Medians of ``--repeat`` calls after a warm-up; ratios are within one run. Generation
(numpy, c, casadi) goes to a temporary folder, libraries to a temporary cache. The 1-min
load average is recorded before and after every row.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import casadi as ca  # noqa: E402
import sympy  # noqa: E402

import textbook  # noqa: E402
from gen.emit import write_tree_atomic  # noqa: E402
from gen.pipeline import generate  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402

CASES = (("sphere_on_sphere", "vector_fields"), ("sphere_on_sphere", "extended_fields"),
         ("harmonic_on_plane", "vector_fields"))
RANGE = {"sphere_on_sphere": [(-1.2, 1.2), (-3, 3), (-1.2, 1.2), (-3, 3), (-3, 3)],
         "harmonic_on_plane": [(-2, 2), (-2, 2), (-3, 3), (-1.2, 1.2), (-3, 3)]}


def median_time(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def lambdified(kernel, params, cse):
    """lambdify of the kernel's expression matrix (definitions substituted), x columns in."""
    expr = kernel.output
    for s, d in reversed(kernel.definitions):
        expr = expr.subs(s, d)
    args = list(kernel.state.symbols) + (list(kernel.parameter.symbols) if kernel.parameter else [])
    return _columns_call(sympy.lambdify(args, list(expr), "numpy", cse=cse), params, tuple(kernel.shape))


def _columns_call(f, params, shape):
    """fn(x) → (N, *shape) from a lambdified list of row-major entries of x's columns."""
    pv = list(params.values())

    def call(x):
        out = np.empty((x.shape[0],) + shape)
        flat = out.reshape(x.shape[0], -1)
        cols = [x[:, i] for i in range(x.shape[1])]
        for i, e in enumerate(f(*cols, *pv)):  # arrays or constants
            flat[:, i] = e
        return out

    return call


# The textbook user's extended system is out of reach: for sphere_on_sphere the first bracket
# [g1,g2] of the textbook G alone has 6.2 million operations (130 s to derive, 200 s to
# count, on a loaded machine), and extended_fields needs two brackets of it.
TEXTBOOK_KERNELS = ("vector_fields",)


def textbook_call(name, kname):
    """The textbook user's lambdified G: (fn, shape, count_ops, derive s, lambdify s), or None."""
    if kname not in TEXTBOOK_KERNELS:
        return None
    t0 = time.perf_counter()
    states, params, G = textbook.system(name)
    derive = time.perf_counter() - t0
    ops = sum(sympy.count_ops(e) for e in G)
    t0 = time.perf_counter()
    f = sympy.lambdify(states + params, list(G), "numpy")
    return f, G.shape, ops, derive, time.perf_counter() - t0


def casadi_map_c(function, parameter, n, build, tag):
    """CasADi C of ``function.map(n, "serial")`` (parameter passed once), cc -O3 -march=native,
    called through Function.buffer() on the caller's buffers: fn(x, p) → (N, rows, cols) view."""
    shared = [] if parameter is None else [parameter]
    mapped = function.map(f"{tag}_map", "serial", n, shared, [])
    folder = build / f"{tag}_{n}"
    folder.mkdir(parents=True, exist_ok=True)
    generator = ca.CodeGenerator(f"{tag}_map.c")
    generator.add(mapped)
    source = generator.generate(str(folder) + os.sep)
    importer = ca.Importer(source, "shell", {"directory": str(folder) + os.sep, "extra_suffixes": [".so"],
                                             "compiler": os.environ.get("CC") or "cc",
                                             "compiler_flags": ["-O3", "-march=native"]})
    ext = ca.external(f"{tag}_map", importer)
    buf, evaluate = ext.buffer()
    rows, cols = function.size_out(0)

    def call(x, params):
        out = np.empty((x.shape[0], cols, rows))
        buf.set_arg(0, memoryview(x.reshape(-1)))
        buf.set_arg(1, memoryview(params))
        buf.set_res(0, memoryview(out.reshape(-1)))
        evaluate()
        return out.transpose(0, 2, 1)

    call.keep = (ext, importer, buf, evaluate)  # the buffer holds raw pointers into these
    return call


def single_point(nk, ck, cas, repeat=20000):
    """µs per single-point vector_fields call: numpy and C as called by default (with their
    domain check), CasADi through DM, evaluator() and the bare buffer() evaluation (arguments
    already set), which do not check the domain."""
    x = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    p = np.array(list(nk.PARAMS.values()), dtype=float)
    ev = cas.evaluator("vector_fields")
    buf, evaluate = cas.vector_fields.buffer()
    out = np.empty(10)
    buf.set_arg(0, memoryview(x))
    buf.set_arg(1, memoryview(p))
    buf.set_res(0, memoryview(out))
    calls = {"numpy": lambda: nk.vector_fields(x), "c": lambda: ck.vector_fields(x),
             "casadi_dm": lambda: cas.vector_fields(x, p), "casadi_evaluator": lambda: ev(x),
             "casadi_buffer_evaluate": evaluate}
    result = {}
    for name, fn in calls.items():
        fn()
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in range(repeat):
                fn()
            best = min(best, (time.perf_counter() - t0) / repeat)
        result[name] = best * 1e6
    return result


def machine():
    def run(cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True).stdout
        except OSError:
            return ""
    model = next((l.split(":", 1)[1].strip() for l in run(["lscpu"]).splitlines() if l.startswith("Model name")), "?")
    return {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": model, "nproc": os.cpu_count(),
            "gcc": run(["gcc", "--version"]).splitlines()[0], "uptime_start": run(["uptime"]).strip(),
            "top_start": "\n".join(run(["top", "-b", "-n", "1", "-w", "120"]).splitlines()[:15])}


METHODS = ("numpy", "lambdify", "lambdify_cse", "textbook", "c_1thread", "c_2threads", "c_source_1thread",
           "casadi_map_c",
           "casadi_compile_c", "copy_floor", "copy_floor_fresh")


def _ms(seconds):
    return "—" if seconds is None else f"{seconds * 1e3:.3g}"


def _ratio(a, b, fmt):
    return "—" if a is None else format(a / b, fmt) + "×"


def table(rows):
    """Markdown: times in ms, then the ratios the targets are stated in."""
    head = ("| example / kernel | N | " + " | ".join(METHODS) + " | C1 ÷ lambdify | ÷ cse | ÷ textbook "
            "| ÷ numpy | C1 / floor | C1 / fresh floor | 2 thr ÷ 1 | casadi_map_c ÷ C1 | load |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        t = r["seconds"]
        cells = [_ms(t[m]) for m in METHODS]
        lines.append(f"| {r['example']} {r['kernel']} | {r['N']:.0e} | " + " | ".join(cells)
                     + f" | {t['lambdify'] / t['c_1thread']:.1f}× | {t['lambdify_cse'] / t['c_1thread']:.1f}×"
                     f" | {_ratio(t['textbook'], t['c_1thread'], '.0f')} | {t['numpy'] / t['c_1thread']:.1f}×"
                     f" | {t['c_1thread'] / t['copy_floor']:.2f} | {t['c_1thread'] / t['copy_floor_fresh']:.2f}"
                     f" | {t['c_1thread'] / t['c_2threads']:.2f}×"
                     f" | {t['casadi_map_c'] / t['c_1thread']:.1f} | {r['load'][0]:.1f}–{r['load'][1]:.1f} |")
    return "\n".join(lines)


def alternated(one, two, repeat):
    """Medians of ``one`` and ``two`` called alternately ``repeat`` times each (after a warm-up)."""
    one(), two()
    times = ([], [])
    for _ in range(repeat):
        for fn, out in zip((one, two), times):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    return statistics.median(times[0]), statistics.median(times[1])


def scaling(cases, sizes, repeat, tmp):
    """``--scaling``: C at 1 and 2 threads, alternated, per case and size; then the regrasp Ψ."""
    rows = []
    for name in sorted({c[0] for c in cases}):
        write_tree_atomic(tmp / name, generate(ROOT / "examples" / f"{name}.yaml", ("numpy", "c")).files)
    regrasp = "planar3r_regrasp"
    write_tree_atomic(tmp / regrasp, generate(ROOT / "examples" / f"{regrasp}.yaml", ("numpy", "c")).files)
    for name, kname in list(cases) + [(regrasp, "psi")]:
        nk, ck = load_kernels(tmp / name, "numpy"), load_kernels(tmp / name, "c")
        f = getattr(ck, kname)
        for n in sizes:
            rng = np.random.default_rng(0)
            if name == regrasp:
                import yaml

                box = yaml.safe_load((ROOT / "examples" / f"{regrasp}.yaml").read_text(encoding="utf-8"))["regrasp"]["box"]
                lower, upper = (np.array([float(box[s][i]) for s in nk.SIGMA]) for i in (0, 1))
                sigma = rng.uniform(lower, upper, (max(1, n // 257), 1, lower.size))
                lam = np.linspace(0.0, 1.0, 257)[None, :, None]
                args, kw, points = (lam, sigma), {}, sigma.shape[0] * 257
            else:
                args = (np.stack([rng.uniform(lo, hi, n) for lo, hi in RANGE[name]], axis=-1),)
                kw, points = {"check": False}, n
            assert np.array_equal(f(*args, **kw, threads=2), f(*args, **kw, threads=1))
            load0 = os.getloadavg()[0]
            t1, t2 = alternated(lambda: f(*args, **kw, threads=1), lambda: f(*args, **kw, threads=2), repeat)
            # the same into one preallocated result (out=): no allocation, no first touch of fresh pages
            buf = np.empty_like(f(*args, **kw, threads=1))
            o1, o2 = alternated(lambda: f(*args, **kw, threads=1, out=buf), lambda: f(*args, **kw, threads=2, out=buf),
                                repeat)
            rows.append({"example": name, "kernel": kname, "N": points, "c_1thread": t1, "c_2threads": t2,
                         "c_1thread_out": o1, "c_2threads_out": o2, "load": (load0, os.getloadavg()[0])})
            print(f"{name:18} {kname:16} N={points:>8}  1 thread {t1 * 1e3:.3g} ms, 2 threads {t2 * 1e3:.3g} ms, "
                  f"2 thr / 1 = {t1 / t2:.2f}x; into out=: {o1 * 1e3:.3g} / {o2 * 1e3:.3g} ms, {o1 / o2:.2f}x "
                  f"(load {load0:.2f}-{os.getloadavg()[0]:.2f})", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="100000,1000000")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--textbook-points", type=int, default=10_000)
    ap.add_argument("--out", default=str(ROOT / "bench" / "out"))
    ap.add_argument("--cases", default=",".join(f"{e}.{k}" for e, k in CASES),
                    help="comma-separated example.kernel (default: all three)")
    ap.add_argument("--scaling", action="store_true",
                    help="only the C backend at 1 and 2 threads, alternated (and the regrasp psi)")
    args = ap.parse_args()
    cases = [tuple(c.split(".")) for c in args.cases.split(",") if c]
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    info = machine()
    print(info["uptime_start"], flush=True)
    tmp = Path(tempfile.mkdtemp(prefix="nhgen-cbench-"))
    os.environ["XDG_CACHE_HOME"] = str(tmp / "cache")
    if args.scaling:
        rows = scaling(cases, sizes, args.repeat, tmp)
        info["uptime_end"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
        print(info["uptime_end"])
        print(info["top_start"])
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / "c_backend_scaling.json").write_text(json.dumps({"machine": info, "rows": rows}, indent=2))
        return
    mods, setup = {}, {}
    for name in sorted({c[0] for c in cases}):
        result = generate(ROOT / "examples" / f"{name}.yaml", ("numpy", "c", "casadi"))
        write_tree_atomic(tmp / name, result.files)
        mods[name] = (result.module, load_kernels(tmp / name, "numpy"), load_kernels(tmp / name, "c"),
                      load_kernels(tmp / name, "casadi"))
    rows = []
    for name, kname in cases:
        module, nk, ck, cas = mods[name]
        kernel = module.kernel(kname)
        plain, cse = lambdified(kernel, nk.PARAMS, False), lambdified(kernel, nk.PARAMS, True)
        tb = textbook_call(name, kname)
        textbook_fn = None
        if tb is not None:
            tb_f, tb_shape, tb_ops, tb_derive, tb_lambdify = tb
            textbook_fn = _columns_call(tb_f, nk.PARAMS, tuple(tb_shape))
            setup[f"{name}.{kname}"] = {"textbook_count_ops": tb_ops, "textbook_derive_s": tb_derive,
                                        "textbook_lambdify_s": tb_lambdify}
            print(f"{name} {kname}: textbook G {tb_ops} operations (derived in {tb_derive:.1f} s, lambdified in "
                  f"{tb_lambdify:.1f} s)", flush=True)
        f_cas = getattr(cas, kname)
        parameter = cas.LAYOUT[kname][1]
        p_vec = np.array(list(nk.PARAMS.values()), dtype=float)
        ext = cas.evaluator(cas.compile_c(tmp / "casadi" / name, (kname,), ("-O3", "-march=native"))[kname])
        for n in sizes:
            rng = np.random.default_rng(0)
            x = np.stack([rng.uniform(lo, hi, n) for lo, hi in RANGE[name]], axis=-1)
            ref = getattr(nk, kname)(x, check=False)
            src = np.empty(ref.size + x.size)
            dst = np.empty_like(src)
            k_tb = min(n, args.textbook_points)
            x_tb = x[:k_tb]
            mapped = casadi_map_c(f_cas, parameter, n, tmp / "casadi_map", f"{name}_{kname}")
            methods = {
                "numpy": lambda: getattr(nk, kname)(x, check=False),
                "lambdify": lambda: plain(x),
                "lambdify_cse": lambda: cse(x),
                "textbook": (lambda: textbook_fn(x_tb)) if textbook_fn else None,
                "c_1thread": lambda: getattr(ck, kname)(x, check=False, threads=1),
                "c_2threads": lambda: getattr(ck, kname)(x, check=False, threads=2),
                "c_source_1thread": None if kernel.select is None else
                    (lambda: getattr(ck, kernel.select[0])(x, check=False, threads=1)),
                "casadi_map_c": lambda: mapped(x, p_vec),
                "casadi_compile_c": lambda: ext(x),
                "copy_floor": lambda: np.copyto(dst, src),
                "copy_floor_fresh": lambda: np.copyto(np.empty_like(src), src),
            }
            errors = {}
            methods = {m: fn for m, fn in methods.items() if fn is not None}
            for m in methods:
                if m.startswith("copy_floor"):
                    continue
                got, want = methods[m](), (ref[:k_tb] if m == "textbook" else ref)
                if m == "c_source_1thread":
                    got = got[..., list(kernel.select[1])]
                errors[m] = float(np.max(np.abs(got - want) / np.maximum(1, np.abs(want))))
                assert errors[m] < 1e-12, (name, kname, m, errors[m])
            load0 = os.getloadavg()[0]
            seconds = {}
            for m, fn in methods.items():
                if m == "textbook":  # seconds per call: the check call above was the warm-up
                    t0 = time.perf_counter()
                    fn()
                    seconds[m] = (time.perf_counter() - t0) * n / k_tb  # per state at k_tb points, × N
                    continue
                seconds[m] = median_time(fn, 3 if m.startswith("lambdify") and n >= 10**6 else args.repeat)
            for m in METHODS:
                seconds.setdefault(m, None)
            row = {"example": name, "kernel": kname, "N": n, "seconds": seconds, "max_rel_error": errors,
                   "textbook_points": k_tb, "load": (load0, os.getloadavg()[0])}
            rows.append(row)
            t = seconds
            print(f"{name:18} {kname:16} N={n:>8}  " + "  ".join(f"{m} {_ms(t[m])}" for m in METHODS)
                  + f" ms | C1 vs lambdify {t['lambdify'] / t['c_1thread']:.1f}x, cse {t['lambdify_cse'] / t['c_1thread']:.1f}x,"
                  f" textbook {_ratio(t['textbook'], t['c_1thread'], '.0f')}, numpy {t['numpy'] / t['c_1thread']:.1f}x,"
                  f" C1/floor {t['c_1thread'] / t['copy_floor']:.2f}, 2thr/1 {t['c_1thread'] / t['c_2threads']:.2f}x"
                  f" (load {row['load'][0]:.2f}-{row['load'][1]:.2f})", flush=True)
    points = {}
    for name in mods:
        module, nk, ck, cas = mods[name]
        points[name] = single_point(nk, ck, cas)
        print(f"single-point vector_fields, µs a call, {name}: "
              + ", ".join(f"{k} {v:.2f}" for k, v in points[name].items()), flush=True)
    info["uptime_end"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(info["uptime_end"])
    print(table(rows))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "c_backend.json").write_text(json.dumps({"machine": info, "setup": setup, "rows": rows,
                                                                 "single_point_us": points},
                                                              indent=2))


if __name__ == "__main__":
    main()
