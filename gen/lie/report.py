"""Plain-words controllability report for ``nhgen analyze``."""

from __future__ import annotations

from collections import Counter


def verdict(report) -> str:
    """One sentence: controllable, holonomic, or not shown controllable up to the depth."""
    n, growth, depth = report.n, report.growth, report.basis.depth
    if report.controllable:
        return (f"CONTROLLABLE: the Lie algebra rank condition holds (rank {n} = n from degree "
                f"{report.nonholonomy_degree} on), so by Chow's theorem the system can be steered "
                "between any two configurations in the chart.")
    if len(growth) > 1 and growth[1] == growth[0]:
        return (f"HOLONOMIC (not controllable): every [g_i, g_j] lies in the span of the g_i, so the "
                f"distribution is involutive (Frobenius) and its rank stays {growth[0]} of {n} at every "
                f"degree; the state stays on a {growth[0]}-dimensional integral manifold.")
    return (f"NOT SHOWN CONTROLLABLE: the brackets up to degree {depth} reach rank {growth[-1]} of {n}; "
            "try a larger depth (lie: {depth: N} or --depth N).")


def format_report(report, system) -> str:
    basis = report.basis
    lines = [f"{system.name}: {system.n} states ({', '.join(s.name for s in system.states)}), "
             f"{system.m} inputs ({', '.join(system.inputs)})"]
    lines.append(f"P. Hall basis up to degree {basis.depth} ({len(basis)} elements): {', '.join(basis.labels)}")
    lines.append(f"growth vector ({report.method}): {', '.join(map(str, report.growth))}")
    if report.sample_ranks:
        ranks = Counter(report.sample_ranks)
        lines.append("rank of all brackets at the sample points: " + ", ".join(
            f"{r} at {c} of {len(report.samples)}" for r, c in sorted(ranks.items(), reverse=True)))
    zero = [(label, how) for label, how in zip(basis.labels, report.zero) if how]
    if report.nilpotent_order is not None:
        lines.append(f"nilpotent of order {report.nilpotent_order}: every bracket of degree "
                     f"{report.nilpotent_order + 1}..{basis.depth} vanishes "
                     + ("identically" if all(h == "identically" for _, h in zero) else "(numerically at the samples)"))
    else:
        lines.append(f"not nilpotent up to degree {basis.depth}"
                     + (f" (vanishing: {', '.join(f'{l} {h}' for l, h in zero)})" if zero else
                        ": no P. Hall bracket vanishes"))
    if report.nonholonomy_degree is not None:
        lines.append(f"degree of nonholonomy: {report.nonholonomy_degree}")
    lines.append(verdict(report))
    if report.extended_problem:
        lines.append(f"extended system: none — {report.extended_problem}")
    else:
        lines.append(f"extended basis (spans T_xM): {', '.join(report.extended_labels)}")
        if report.singular_points:
            lines.append(f"singular points of the extended system ({len(report.singular_points)} of "
                         f"{len(report.samples)} samples):")
            for point, rank in report.singular_points[:10]:
                named = ", ".join(f"{s.name}={v:.4g}" for s, v in zip(system.states, point))
                lines.append(f"  rank {rank} at {named}")
        else:
            lines.append(f"singular points of the extended system: none among {len(report.samples)} "
                         "seeded samples in the chart")
    return "\n".join(lines)
