"""A reconstruction study's table (CSV or JSON), its printed summary and its plot.

The files hold the rows of :class:`gen.reconstruct.study.Study` and nothing about where or
how fast they were computed, so the same study gives the same bytes on any cluster.

CSV: one line per (noise, seed, N, λ) in the study's order, columns :data:`COLUMNS`; numbers
written with ``repr`` (the exact double), an empty field where a fit failed (``note`` says
why). JSON (schema ``nhgen.study/1``): ``{"schema", "spec", "grid", "truth": [[l, s, f]],
"rows": [{column: value}], "best": [per noise level]}`` with ``null`` for a failed fit.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

SCHEMA = "nhgen.study/1"
COLUMNS = ("noise", "seed_index", "explore_seed", "degree", "lambda", "lambda_used", "coef_max", "coef_rms",
           "sphere_rms", "residual_rms", "dof", "points", "coverage", "reckon_rms", "note")
FORMATS = (".csv", ".json")


def row_dict(row) -> dict:
    """One row as {column: value} (None where the fit failed)."""
    values = row.values or {}
    return {"noise": row.noise, "seed_index": row.seed_index, "explore_seed": row.explore_seed, "degree": row.degree,
            "lambda": "gcv" if row.lam == "gcv" else float(row.lam), "lambda_used": values.get("lambda_used"),
            "coef_max": values.get("coef_max"), "coef_rms": values.get("coef_rms"),
            "sphere_rms": values.get("sphere_rms"), "residual_rms": values.get("residual_rms"),
            "dof": values.get("dof"), "points": row.points, "coverage": row.coverage,
            "reckon_rms": row.reckon_rms, "note": row.note}


def csv_text(study) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in study.rows:
        d = row_dict(row)
        writer.writerow(["" if d[c] is None else (repr(d[c]) if isinstance(d[c], float) else d[c]) for c in COLUMNS])
    return out.getvalue()


def json_text(study, spec_name: str) -> str:
    data = {"schema": SCHEMA, "spec": spec_name, "grid": study.grid.as_dict(),
            "truth": [[l, s, f] for (l, s), f in sorted(study.truth.items())],
            "rows": [row_dict(r) for r in study.rows], "best": best(study)}
    return json.dumps(data, indent=1) + "\n"


def table_text(study, path, spec_name: str) -> str:
    """The file's text for ``path`` (.csv or .json)."""
    return json_text(study, spec_name) if str(path).lower().endswith(".json") else csv_text(study)


def cells(study) -> dict:
    """``{(noise, N, λ): [rows over seeds]}`` in the grid's orders."""
    out = {}
    for row in study.rows:
        out.setdefault((row.noise, row.degree, row.lam), []).append(row)
    return out


def _mean(rows, key):
    values = [r.values[key] for r in rows if r.values]
    return float(np.mean(values)) if values and len(values) == len(rows) else None


def best(study) -> list[dict]:
    """Per noise level: the (N, λ) of the smallest mean whole-sphere RMS error over the seeds
    (cells where a seed's fit failed are left out), with its mean errors and the seeds' range."""
    out = []
    by_cell = cells(study)
    for sigma in study.grid.noises:
        candidates = [(_mean(rows, "sphere_rms"), N, lam, rows) for (s, N, lam), rows in by_cell.items()
                      if s == sigma and _mean(rows, "sphere_rms") is not None]
        if not candidates:
            out.append({"noise": sigma, "degree": None, "lambda": None, "note": "no fit succeeded at this noise level"})
            continue
        error, N, lam, rows = min(candidates, key=lambda c: c[0])
        spread = [r.values["sphere_rms"] for r in rows]
        out.append({"noise": sigma, "degree": N, "lambda": lam, "sphere_rms": error,
                    "sphere_rms_range": [min(spread), max(spread)], "coef_max": _mean(rows, "coef_max"),
                    "residual_rms": _mean(rows, "residual_rms"), "lambda_used": _mean(rows, "lambda_used")})
    return out


def _g(x, digits=2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def summary_lines(study) -> list[str]:
    """The printed summary: per noise level the best (N, λ) and its errors, then the grid of
    mean whole-sphere RMS errors (rows N, columns λ), then the failed fits, if any."""
    grid = study.grid
    lines = [f"{grid.tasks} explorations ({len(grid.noises)} noise levels x {grid.seeds} seeds, {grid.steps} samples, "
             f"{grid.runs} run(s)), {len(grid.degrees) * len(grid.lambdas)} fits each; errors against the spec's true "
             "object, means over the seeds:"]
    for b in best(study):
        if b["degree"] is None:
            lines.append(f"  noise {b['noise']:g}: {b['note']}")
            continue
        lam = "gcv" if b["lambda"] == "gcv" else f"{b['lambda']:g}"
        chosen = f" (GCV chose {_g(b['lambda_used'])})" if b["lambda"] == "gcv" else ""
        lo, hi = b["sphere_rms_range"]
        lines.append(f"  noise {b['noise']:g}: best N = {b['degree']}, lambda = {lam}{chosen}: whole-sphere RMS error "
                     f"{_g(b['sphere_rms'])} (seeds {_g(lo)}..{_g(hi)}), max coefficient error {_g(b['coef_max'])}, "
                     f"residual RMS {_g(b['residual_rms'])}")
    by_cell = cells(study)
    corner = "N \\ lambda"
    head = f"    {corner:>11} " + "".join(f"{'gcv' if lam == 'gcv' else format(lam, 'g'):>11}" for lam in grid.lambdas)
    for sigma in grid.noises:
        lines.append(f"whole-sphere RMS error at noise {sigma:g} (mean over seeds; — where a fit failed):")
        lines.append(head)
        for N in grid.degrees:
            lines.append(f"    {N:>11d} " + "".join(f"{_g(_mean(by_cell[sigma, N, lam], 'sphere_rms')):>11}"
                                                   for lam in grid.lambdas))
    failed = [r for r in study.rows if r.note]
    if failed:
        reasons = {}  # the reason's head ("degenerate coverage", "exploration failed") → the N it hit
        for r in failed:
            reasons.setdefault(r.note.split(":")[0], set()).add(r.degree)
        lines.append(f"{len(failed)} of {len(study.rows)} fits failed (the table's note says why): "
                     + "; ".join(f"{why} at N = {', '.join(map(str, sorted(Ns)))}" for why, Ns in reasons.items()))
    return lines


def plot_study(path, study, title: str = "") -> None:
    """Whole-sphere RMS error against N, a line per λ (the mean over seeds, bars from the
    smallest to the largest seed), one panel per noise level, the noise σ dashed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = study.grid
    by_cell = cells(study)
    fig, axes = plt.subplots(1, len(grid.noises), figsize=(4.2 * len(grid.noises), 3.8), sharey=True, squeeze=False)
    for ax, sigma in zip(axes[0], grid.noises):
        for lam in grid.lambdas:
            Ns, mean, lo, hi = [], [], [], []
            for N in grid.degrees:
                rows = by_cell[sigma, N, lam]
                m = _mean(rows, "sphere_rms")
                if m is None:
                    continue
                spread = [r.values["sphere_rms"] for r in rows]
                Ns.append(N), mean.append(m), lo.append(m - min(spread)), hi.append(max(spread) - m)
            if Ns:
                label = "λ = GCV" if lam == "gcv" else f"λ = {lam:g}"
                ax.errorbar(Ns, mean, yerr=[lo, hi], marker="o", ms=4, capsize=3, label=label)
        if sigma > 0:
            ax.axhline(sigma, color="k", ls="--", lw=0.8, label=f"noise σ = {sigma:g}")
        ax.set_yscale("log")
        ax.set_xlabel("degree N")
        ax.set_title(f"noise σ = {sigma:g}", fontsize=10)
        ax.set_xticks(list(grid.degrees))
    axes[0, 0].set_ylabel("whole-sphere RMS radius error")
    for ax in axes[0]:
        ax.legend(fontsize=7)
    fig.suptitle(title or f"reconstruction study: {grid.seeds} seeds, {grid.steps} samples, {grid.runs} run(s)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)



def progress_line(total: int, stream=None):
    """The client's progress line of a study: explorations done, the smallest whole-sphere RMS
    error so far, an ETA — a :class:`gen.sweep.ProgressLine` (same pacing: in place on a
    terminal, a line every 2 s in a log) called as ``line(done, best)``."""
    from ..sweep import ProgressLine, format_eta

    class StudyProgress(ProgressLine):
        def text(self, done, best_so_far):
            elapsed = self.clock() - self.began
            eta = (self.total - done) * elapsed / done if done and elapsed > 0 else float("inf")
            share = 100.0 * done / self.total if self.total else 100.0
            return (f"study: {done}/{self.total} explorations ({share:.1f} %), best whole-sphere RMS error "
                    f"{_g(best_so_far)}, ETA {format_eta(eta) if done < self.total else '0 s'}")

    return StudyProgress(total, stream)
