"""The radius function of a turned body, as harmonic coefficients of the same degree (numpy only).

A body whose radius in its body frame is ρ(d) (d a unit direction; nhgen's radial chart
d(u, v) = (cos v cos u, cos v sin u, sin v)), turned by the rotation Q about its origin, has
the radius

    ρ_Q(d) = ρ(Qᵀ d)                 (a body point b moves to Q b)

in the same frame. A rotation maps the degree-l harmonics onto themselves (they are the
eigenspace of the sphere's Laplacian with eigenvalue −l(l+1), which rotations preserve), so
ρ_Q has exactly ρ's degree N and its coefficients are the projections

    g_ls = ∫ ρ(Qᵀ d) Y_ls(d) dΩ      (orthonormal Y_ls, ∫ Y_ls² dΩ = 1)

computed here by a product quadrature that is exact for every integrand of degree ≤ 2N:
N + 1 Gauss–Legendre nodes in t = sin v (exact for polynomials of degree 2N + 1 in t) times
2N + 1 equispaced azimuths (exact for trigonometric polynomials of degree ≤ 2N in u). The
product ρ_Q Y_ls has degree ≤ 2N, so the result is exact up to rounding — no sympy and no
Wigner-D recurrences.
"""

from __future__ import annotations

import numpy as np

from .harmonics import _norm, design_matrix, indices

_CUT = 1e-13  # |g| below this (relative to the largest) is rounding of a coefficient that is zero


def axis_rotation(axis: str, degrees: float) -> np.ndarray:
    """The rotation by ``degrees`` about the body axis ``axis`` ('x', 'y' or 'z'), right-handed."""
    if axis not in ("x", "y", "z"):
        raise ValueError(f"expected a body axis x, y or z; got {axis!r}")
    a = np.radians(float(degrees))
    c, s = np.cos(a), np.sin(a)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    Q = np.eye(3)
    Q[i, i], Q[i, j], Q[j, i], Q[j, j] = c, -s, s, c
    # round the entries of quarter turns to exact 0, ±1 (cos 90° = 6e-17 otherwise)
    return np.where(np.abs(Q) < 1e-15, 0.0, Q)


def _nodes(degree: int):
    """Directions (as u, v) and weights (summing to 4π) of the product rule of the docstring."""
    t, w = np.polynomial.legendre.leggauss(degree + 1)
    count = 2 * degree + 1
    u = -np.pi + 2 * np.pi * (np.arange(count) + 0.5) / count
    U, T = np.meshgrid(u, t)
    W = np.broadcast_to(w[:, None] * (2 * np.pi / count), U.shape)
    return U.ravel(), np.arcsin(T.ravel()), W.ravel()


def rotated_coefficients(coefficients, Q, normalization: str = "orthonormal", scale: float = 1.0) -> dict:
    """``{(l, s): g_ls}`` (orthonormal, scale folded in) of the body ``coefficients`` = {(l, s): f}
    (in ``normalization``, times ``scale``) turned by the 3 × 3 rotation ``Q``: ρ_Q(d) = ρ(Qᵀ d).
    Coefficients that are zero up to rounding are left out."""
    Q = np.asarray(Q, dtype=float)
    if Q.shape != (3, 3) or not np.allclose(Q @ Q.T, np.eye(3), atol=1e-12) or np.linalg.det(Q) < 0:
        raise ValueError(f"Q must be a 3 x 3 rotation (orthogonal, det +1); got {Q.tolist()}")
    items = {(int(l), int(s)): float(f) for (l, s), f in dict(coefficients).items()}
    degree = max(l for l, _ in items)
    index = indices(degree)
    f = np.zeros(len(index))
    for j, (l, s) in enumerate(index):
        value = items.get((l, s), 0.0)
        if normalization == "unnormalized":  # Y_ls = U_ls × (orthonormal Y_ls)/U_ls: rescale to orthonormal
            value = value / (_norm(l, abs(s)) * (np.sqrt(2.0) if s else 1.0))
        elif normalization != "orthonormal":
            raise ValueError(f"unknown harmonic normalization {normalization!r}")
        f[j] = scale * value
    u, v, w = _nodes(degree)
    d = np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])
    back = d @ Q  # rows Qᵀ d
    ub, vb = np.arctan2(back[:, 1], back[:, 0]), np.arcsin(np.clip(back[:, 2], -1.0, 1.0))
    rho = design_matrix(ub, vb, degree) @ f
    g = design_matrix(u, v, degree).T @ (w * rho)
    cut = _CUT * max(np.abs(g).max(), 1.0)
    return {ls: float(x) for ls, x in zip(index, g) if abs(x) > cut}


def turned_spec_text(name: str, shape: dict, Q) -> str:
    """A ``radial_harmonics`` spec (one plane finger, as examples/harmonic_on_plane) of the body
    ``shape`` — {"coefficients": [(l, s, f)], "normalization", "scale"}, a spec's object shape or
    an exploration header's ``object`` — turned by ``Q``. Coefficients orthonormal, printed to
    17 significant digits (exact doubles); ``lie: {depth: 1}``: the simulator needs only the
    rolling equations and the surface, not the brackets (a turned body has no symmetry left,
    and its depth-3 brackets take minutes to derive)."""
    co = rotated_coefficients({(int(l), int(s)): float(f) for l, s, f in shape["coefficients"]}, Q,
                              shape.get("normalization", "orthonormal"), float(shape.get("scale", 1)))
    items = ", ".join(f"f_{l}_{s}: {f!r}" for (l, s), f in sorted(co.items()))
    return (f"name: {name}\n"
            f"description: the exploration's object turned by the rotation {np.round(Q, 12).tolist()} (nhgen explore --runs)\n"
            "object:\n  surface: radial_harmonics\n  normalization: orthonormal\n"
            f"  coefficients: {{{items}}}\n"
            "fingers:\n  - {name: f, surface: plane, contact: soft_finger}\n"
            "inputs: finger_relative_to_object\n"
            "lie: {depth: 1}\n")


def turned_kernels(shape: dict, Q, name: str, folder, progress=None):
    """Generate (numpy backend) and load the kernels of :func:`turned_spec_text` in ``folder``
    (the spec as ``folder/<name>.yaml``, the kernels in ``folder/<name>/``). This derivation
    imports sympy (gen.pipeline); it is the simulator's, never the reconstruction's."""
    from pathlib import Path

    from ..emit import write_tree_atomic
    from ..pipeline import generate
    from ..runtime import load_kernels

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.yaml"
    path.write_text(turned_spec_text(name, shape, Q), encoding="utf-8")
    result = generate(path, ("numpy",), progress)
    write_tree_atomic(folder / name, result.files)
    return load_kernels(folder / name)
