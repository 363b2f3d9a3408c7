"""The textbook user's baseline: Montana's contact equations derived in plain sympy.

What someone without nhgen would write: the surfaces' charts, the textbook formulas for an
orthogonal chart (Montana 1988) — Gauss frame ``x = c_a/|c_a|``, ``y = c_b/|c_b|``,
``N = x × y``; metric ``M = diag(|c_a|, |c_b|)``; curvature ``K = [x y]ᵀ [N_a/|c_a|, N_b/|c_b|]``;
torsion ``T = yᵀ [x_a/|c_a|, x_b/|c_b|]`` — then the rolling equations

    α̇_f = M_f⁻¹ (K_f + K̃_o)⁻¹ [−ω_y, ω_x]ᵀ,   α̇_o = M_o⁻¹ R_ψ (K_f + K̃_o)⁻¹ [−ω_y, ω_x]ᵀ,
    ψ̇ = T_f M_f α̇_f + T_o M_o α̇_o,            K̃_o = R_ψ K_o R_ψ,
    R_ψ = [[cos ψ, −sin ψ], [−sin ψ, −cos ψ]]

(soft finger, no sliding; docs/theory.md §3), the vector fields as the coefficients of ω_x,
ω_y, and Lie brackets ``[f, g] = (∂g/∂x) f − (∂f/∂x) g`` by Jacobians — with no
simplification anywhere and nothing from ``gen/``. The bench lambdifies the result and checks
it against the generated kernel before timing it.
"""

from __future__ import annotations

import sympy as sp

EXAMPLES = ("sphere_on_sphere", "harmonic_on_plane")


def _norm(v):
    return sp.sqrt(v.dot(v))


def _inv2(a):
    """The 2×2 inverse written out (``Matrix.inv()`` zero-tests the huge determinant and
    does not finish in 15 minutes on these entries)."""
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    return sp.Matrix([[a[1, 1], -a[0, 1]], [-a[1, 0], a[0, 0]]]) / det


def forms(c, a, b):
    """Montana's (M, K, T) of the orthogonal chart ``c(a, b)`` (3-vector), unsimplified."""
    ca, cb = c.diff(a), c.diff(b)
    na, nb = _norm(ca), _norm(cb)
    x, y = ca / na, cb / nb
    n = x.cross(y)
    M = sp.diag(na, nb)
    K = sp.Matrix([[x.dot(n.diff(a)) / na, x.dot(n.diff(b)) / nb],
                   [y.dot(n.diff(a)) / na, y.dot(n.diff(b)) / nb]])
    T = sp.Matrix([[y.dot(x.diff(a)) / na, y.dot(x.diff(b)) / nb]])
    return M, K, T


def rolling_fields(finger, object_, psi, sign=1):
    """G (n × 2) of the soft-finger contact; ``finger``/``object_`` = (chart, a, b).
    ``sign = -1``: the inputs are the object's motion relative to the finger."""
    Mf, Kf, Tf = forms(*finger)
    Mo, Ko, To = forms(*object_)
    R = sp.Matrix([[sp.cos(psi), -sp.sin(psi)], [-sp.sin(psi), -sp.cos(psi)]])
    A = _inv2(Kf + R * Ko * R)
    wx, wy = sp.symbols("omega_x omega_y")
    w = sp.Matrix([-wy, wx])
    af = _inv2(Mf) * A * w
    ao = _inv2(Mo) * R * A * w
    dpsi = Tf * Mf * af + To * Mo * ao
    rates = sp.Matrix([af[0], af[1], ao[0], ao[1], dpsi[0]])
    return sign * rates.jacobian([wx, wy])


def bracket(f, g, x):
    return g.jacobian(x) * f - f.jacobian(x) * g


def system(name):
    """(state symbols, parameter symbols, G) of a bundled example, derived by the formulas above."""
    if name == "sphere_on_sphere":
        u_f, v_f, u_o, v_o, psi, r_o, r_f = sp.symbols("u_f v_f u_o v_o psi r_o r_f")

        def sphere(r, u, v):
            return sp.Matrix([r * sp.cos(u) * sp.cos(v), -r * sp.cos(u) * sp.sin(v), r * sp.sin(u)])

        G = rolling_fields((sphere(r_f, u_f, v_f), u_f, v_f), (sphere(r_o, u_o, v_o), u_o, v_o), psi,
                           sign=-1)  # inputs: object relative to finger
        return [u_f, v_f, u_o, v_o, psi], [r_o, r_f], G
    if name == "harmonic_on_plane":
        x_f, y_f, u_o, v_o, psi = sp.symbols("x_f y_f u_o v_o psi")
        # Bicchi, Prattichizzo & Sastry (1995): ρ = f_00 Y_00 + f_10 Y_10 + f_20 Y_20, orthonormal
        # real harmonics of the elevation v (u the azimuth)
        s = sp.sin(v_o)
        rho = (1.0 * sp.sqrt(1 / (4 * sp.pi)) + 0.4 * sp.sqrt(3 / (4 * sp.pi)) * s
               + 0.1 * sp.sqrt(5 / (4 * sp.pi)) * (3 * s**2 - 1) / 2)
        body = rho * sp.Matrix([sp.cos(v_o) * sp.cos(u_o), sp.cos(v_o) * sp.sin(u_o), sp.sin(v_o)])
        plane = sp.Matrix([x_f, y_f, 0])
        G = rolling_fields((plane, x_f, y_f), (body, u_o, v_o), psi)
        return [x_f, y_f, u_o, v_o, psi], [], G
    raise ValueError(f"no textbook derivation for {name!r}; have {', '.join(EXAMPLES)}")


def extended(states, G, labels):
    """Columns of the Hall-basis fields ``labels`` ('g1', '[g1,g2]', '[g1,[g1,g2]]', …) of G."""
    cols = {"g1": G[:, 0], "g2": G[:, 1]}

    def field(label):
        if label not in cols:
            inner = label[1:-1]
            depth = 0
            for i, ch in enumerate(inner):  # split "[left,right]" at the top-level comma
                depth += ch == "["
                depth -= ch == "]"
                if ch == "," and depth == 0:
                    break
            cols[label] = bracket(field(inner[:i]), field(inner[i + 1:]), sp.Matrix(states))
        return cols[label]

    return sp.Matrix.hstack(*[field(lab) for lab in labels])
