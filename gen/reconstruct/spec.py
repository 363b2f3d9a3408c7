"""The fitted object as a ``radial_harmonics`` spec (a plane finger, as examples/harmonic_on_plane)."""

from __future__ import annotations

import re

from ..spec.limits import MAX_DESCRIPTION_CHARS


def summary(fit, drift=None) -> list[str]:
    cov = fit.coverage
    lines = [f"fit: N = {fit.degree}, lambda = {fit.lam:.4g}, r = {fit.r:g}, k = {fit.k} points, "
             f"effective parameters {fit.dof:.1f}, RMS radial residual {fit.rms_residual:.3g}",
             f"coefficient standard deviations (least-squares covariance): max {fit.sigma.max():.2g}, "
             + ", ".join(f"f_{l}_{s} {f:+.4f} ± {sd:.1g}" for (l, s), f, sd in
                         zip(fit.index, fit.coefficients, fit.sigma) if l <= 2),
             f"coverage: {100 * cov['fraction']:.0f} % of {cov['cells']} equal-area cells touched, "
             f"elevation v {cov['v_range_deg'][0]:+.0f}..{cov['v_range_deg'][1]:+.0f} deg"]
    if cov["untouched"]:
        lines.append("never touched: " + "; ".join(cov["untouched"]))
    if drift:
        lines.append(f"dead reckoning vs simulation truth: origin drift max {drift['origin_max']:.2g}, "
                     f"orientation {drift['orientation_rad_max']:.2g} rad, body points RMS {drift['body_point_rms']:.2g}")
    return lines


NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}")  # a spec name (gen/spec: identifier, <= 64 characters)


def spec_text(name: str, fit, source: str, drift=None) -> str:
    """The text of a ``radial_harmonics`` spec of ``fit``; ``name`` must match :data:`NAME`
    (it is written into the YAML as is)."""
    if not NAME.fullmatch(name):
        raise ValueError(f"expected a spec name (a letter, then letters, digits or _, at most 64); got {name!r}")
    desc = (f"Reconstructed by nhgen reconstruct from {source}: regularised spherical-harmonic fit "
            f"(orthonormal, no Condon-Shortley phase{', zonal: s = 0 only' if fit.zonal else ''}; "
            "objective (1/k) sum res^2 + (lambda/4pi) sum [l(l+1)]^r f_ls^2). "
            + " ".join(line + "." for line in summary(fit, drift)))
    if len(desc) > MAX_DESCRIPTION_CHARS:
        desc = desc[:MAX_DESCRIPTION_CHARS - 20] + " … (truncated)"
    coefficients = "\n".join(f"    f_{l}_{s}: {f:.12g}" for (l, s), f in zip(fit.index, fit.coefficients))
    import json
    return (f"name: {name}\n"
            f"description: {json.dumps(desc, ensure_ascii=False)}\n"
            "object:\n  surface: radial_harmonics\n  normalization: orthonormal\n  coefficients:\n"
            f"{coefficients}\n"
            "fingers:\n  - {name: f, surface: plane, contact: soft_finger}\n"
            "inputs: finger_relative_to_object\n"
            "lie: {depth: 3}\n")
