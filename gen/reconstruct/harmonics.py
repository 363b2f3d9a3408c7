"""Numpy evaluation of nhgen's real spherical harmonics (docs/theory.md §2.4), no sympy.

The basis is exactly :func:`gen.geometry.harmonics.real_harmonic`: radial chart
``ρ(u, v)(cos v cos u, cos v sin u, sin v)`` with u the azimuth and v the elevation,

    Y_ls = U_ls cos(s u)   P_l^s(sin v)      s > 0
    Y_l0 = U_l0            P_l(sin v)
    Y_ls = U_ls sin(|s| u) P_l^|s|(sin v)    s < 0

``P_l^m`` without the Condon–Shortley phase (−1)^m, ``U_ls`` orthonormal on the unit sphere
(or 1 for ``normalization: unnormalized``). The orthonormal functions are computed by the
standard three-term recurrence on the *normalised* Legendre functions, which stays in range
for any degree (no factorials, no (2m−1)!! overflow).

Coefficient order (:func:`indices`): l = 0 … N, and for each l, s = −l … l.
"""

from __future__ import annotations

import math

import numpy as np

MAX_DEGREE = 40  # (N+1)^2 = 1681 columns; far beyond what a rolling exploration determines


def indices(degree: int) -> list[tuple[int, int]]:
    """``[(l, s)]`` for l = 0 … degree, s = −l … l (the column order of :func:`design_matrix`)."""
    if degree < 0 or int(degree) != degree:
        raise ValueError(f"degree must be a whole number >= 0; got {degree!r}")
    return [(l, s) for l in range(int(degree) + 1) for s in range(-l, l + 1)]


def _normalised_legendre(degree: int, t: np.ndarray) -> dict:
    """``{(l, m): N_lm P_l^m(t)}`` with ``N_lm = √((2l+1)/(4π) (l−m)!/(l+m)!)`` (no (−1)^m)."""
    c = np.sqrt(np.clip(1.0 - t * t, 0.0, None))  # cos v ≥ 0 for v in [−π/2, π/2]
    out = {}
    diag = np.full_like(t, math.sqrt(1.0 / (4.0 * math.pi)))
    for m in range(degree + 1):
        if m > 0:
            diag = diag * c * math.sqrt((2 * m + 1) / (2 * m))
        out[m, m] = diag
        if m + 1 <= degree:
            out[m + 1, m] = t * math.sqrt(2 * m + 3) * diag
        for l in range(m + 2, degree + 1):
            a = math.sqrt((4 * l * l - 1) / (l * l - m * m))
            b = math.sqrt(((l - 1) ** 2 - m * m) / (4 * (l - 1) ** 2 - 1))
            out[l, m] = a * (t * out[l - 1, m] - b * out[l - 2, m])
    return out


def _norm(l: int, m: int) -> float:
    """``N_lm`` of :func:`_normalised_legendre` (float, for the unnormalized basis)."""
    return math.sqrt((2 * l + 1) / (4 * math.pi) * math.exp(math.lgamma(l - m + 1) - math.lgamma(l + m + 1)))


def design_matrix(u, v, degree: int, normalization: str = "orthonormal") -> np.ndarray:
    """``X[i, j] = Y_{l_j s_j}(u_i, v_i)``, shape (k, (degree+1)²), columns in :func:`indices` order.

    ``v`` is the elevation in [−π/2, π/2]: the functions use ``cos v ≥ 0`` (outside that
    range the chart point is the same as at (u + π, π − v), and that is what is evaluated).
    """
    if normalization not in ("orthonormal", "unnormalized"):
        raise ValueError(f"unknown harmonic normalization {normalization!r}")
    if degree > MAX_DEGREE:
        raise ValueError(f"degree {degree} exceeds the limit {MAX_DEGREE}")
    u = np.asarray(u, dtype=float).ravel()
    v = np.asarray(v, dtype=float).ravel()
    if u.shape != v.shape:
        raise ValueError(f"u and v must have the same length; got {u.shape} and {v.shape}")
    sv, cv = np.sin(v), np.cos(v)
    t = sv
    legendre = _normalised_legendre(degree, t)
    if np.any(cv < 0):  # continued chart: cos v < 0 flips the sign of the odd powers of cos v
        sign = np.where(cv < 0, -1.0, 1.0)
        legendre = {(l, m): val * sign ** m for (l, m), val in legendre.items()}
    # cos(m u), sin(m u) as e^{imu} = (e^{iu})^m by repeated products: one cos and sin of u
    # instead of 2N; the rounding grows like m·eps (≤ 40 eps at MAX_DEGREE)
    power = [np.ones(u.shape, complex), np.cos(u) + 1j * np.sin(u)]
    while len(power) <= degree:
        power.append(power[-1] * power[1])
    cos_m, sin_m = [z.real for z in power], [z.imag for z in power]
    # filled as rows of Xᵀ (contiguous writes), returned as X: a column-major (k, M) view
    out = np.empty(((degree + 1) ** 2, u.size))
    for j, (l, s) in enumerate(indices(degree)):
        m = abs(s)
        p = legendre[l, m]
        if normalization == "unnormalized":
            p = p / _norm(l, m)
        elif m > 0:
            p = p * math.sqrt(2.0)
        if s == 0:
            out[j] = p
        else:
            np.multiply(p, cos_m[m] if s > 0 else sin_m[m], out=out[j])
    return out.T


def radius(coefficients, u, v, scale: float = 1.0, normalization: str = "orthonormal") -> np.ndarray:
    """``ρ(u, v) = scale · Σ f_ls Y_ls(u, v)`` for ``coefficients`` = {(l, s): f} (or triples)."""
    items = coefficients.items() if isinstance(coefficients, dict) else [((l, s), f) for l, s, f in coefficients]
    items = [((int(l), int(s)), float(f)) for (l, s), f in items]
    if not items:
        return np.zeros(np.shape(u))
    degree = max(l for (l, _), _ in items)
    columns = {ls: j for j, ls in enumerate(indices(degree))}
    f = np.zeros(len(columns))
    for ls, value in items:
        f[columns[ls]] = value
    shape = np.broadcast_shapes(np.shape(u), np.shape(v))
    u, v = np.broadcast_to(u, shape), np.broadcast_to(v, shape)
    return scale * (design_matrix(u, v, degree, normalization) @ f).reshape(shape)
