"""Human-readable (or LaTeX) summary of a spec's derived model, for ``nhgen describe``."""

from __future__ import annotations

import sympy

from .contact import build_system
from .spec import load_spec


def describe(spec_path, latex: bool = False) -> str:
    spec = load_spec(spec_path)
    system = build_system(spec)
    show = sympy.latex if latex else (lambda e: sympy.pretty(e, use_unicode=True, wrap_line=False))
    lines = [f"{spec.name}: {spec.description}".rstrip(": "), ""]
    lines.append("state x   = (" + ", ".join(s.name for s in system.states) + ")")
    lines.append("inputs u  = (" + ", ".join(system.inputs) + f")   [{system.convention}]")
    params = ", ".join(f"{s.name}={v:g}" for s, v in system.params.items()) or "none"
    lines.append(f"params p  = {params}")
    for label, forms in system.forms.items():
        lines.append("")
        lines.append(f"{label} ({forms.surface.kind}), chart ({', '.join(c.name for c in forms.surface.coordinates)}):")
        for name, matrix in (("metric form M", forms.metric_form), ("curvature form K", forms.curvature_form),
                             ("torsion form T", forms.torsion_form)):
            lines.append(f"  {name} =")
            lines.extend("    " + row for row in show(system.concrete(matrix)).splitlines())
        for applied, value in forms.surface.abstract:
            lines.append(f"  where {show(applied)} = {show(value)}")
    lines.append("")
    lines.append("vector fields G(x) (columns g_i):")
    if sum(sympy.count_ops(e) for e in system.fields) > 400:
        lines.append("  (large: see the generated kernels; shown with ρ abstract)")
    lines.extend("  " + row for row in show(system.fields).splitlines())
    lines.append("")
    lines.append("singular set / domain (each must stay > 0):")
    for d in system.domain:
        lines.append(f"  {d.description}: {show(system.concrete(d.expr)) if not latex else sympy.latex(d.expr)}")
    return "\n".join(lines)
