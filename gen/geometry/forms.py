"""Gauss frame and Montana's metric, curvature and torsion forms (docs/theory.md §2).

The general (Gram–Schmidt) construction is used for every chart; it reduces to the
orthogonal-chart formulas of the papers when ``c_a · c_b = 0``:

    x = c_a/|c_a|,   y = w/|w| with w = c_b − (x·c_b) x,   N = x × y
    M = [x y]ᵀ [c_a c_b] = [[|c_a|, x·c_b], [0, |w|]]
    K = [x y]ᵀ [N_a N_b] M⁻¹
    T = yᵀ [x_a x_b] M⁻¹

Two identities keep the expressions small without any global ``simplify``:

* Weingarten: since [c_a c_b] = [x y] M, ``K = −M⁻ᵀ II M⁻¹`` with the second fundamental
  form ``II_ij = c_ij · N``;
* ``y ⟂ c_a`` gives ``yᵀ x_a = yᵀ c_aa / |c_a|`` and ``yᵀ x_b = yᵀ c_ab / |c_a|``.

Tests check the results against finite differences of the definitions above.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from .surface import Surface
from .tidy import positive_sqrt, tidy, tidy_fraction


@dataclass(frozen=True)
class SurfaceForms:
    """Frame and forms of one surface; every entry is a sympy expression in its chart."""

    surface: Surface
    frame_x: sympy.Matrix  # 3×1
    frame_y: sympy.Matrix  # 3×1
    normal: sympy.Matrix  # 3×1, outward
    metric_form: sympy.Matrix  # 2×2, upper triangular
    curvature_form: sympy.Matrix  # 2×2, symmetric
    torsion_form: sympy.Matrix  # 1×2

    def concrete(self) -> "SurfaceForms":
        """The same forms with the surface's abstract radius functions substituted."""
        sub = self.surface.concretize
        return SurfaceForms(self.surface, *(m.applyfunc(sub) for m in (
            self.frame_x, self.frame_y, self.normal, self.metric_form,
            self.curvature_form, self.torsion_form)))

    def matrices(self) -> dict:
        """Name → matrix, for the kernels that expose the frame and forms."""
        return {"frame": sympy.Matrix.hstack(self.frame_x, self.frame_y, self.normal),
                "metric_form": self.metric_form, "curvature_form": self.curvature_form,
                "torsion_form": self.torsion_form}


def _inverse_upper_2x2(m: sympy.Matrix) -> sympy.Matrix:
    a, b, d = m[0, 0], m[0, 1], m[1, 1]
    return sympy.Matrix([[1 / a, -b / (a * d)], [0, 1 / d]])


def _tidied(matrix: sympy.Matrix, say, what: str) -> sympy.Matrix:
    """``tidy_matrix`` entry by entry, saying "what: entry k of n" before each one."""
    entries = list(matrix)
    out = []
    for k, e in enumerate(entries, 1):
        say(f"{what}: entry {k} of {len(entries)}")
        out.append(tidy(e))
    return sympy.Matrix(matrix.rows, matrix.cols, out)


def surface_forms(surface: Surface, progress=None) -> SurfaceForms:
    """Derive the Gauss frame and the three forms of ``surface``.

    The result may still contain the surface's abstract radius function (e.g. ``ρ(v)``);
    call :meth:`SurfaceForms.concrete` for expressions in the chart coordinates only.
    ``progress`` (a callable taking a message) hears each step and entry.
    """
    step = progress or (lambda message: None)

    def say(message):
        step(f"{surface.label} ({surface.kind}): {message}")

    a, b = surface.coordinates
    c = surface.position
    pos = surface.positive
    c_a, c_b = c.diff(a), c.diff(b)
    say(f"frame: |c_{a}|")
    norm_a = positive_sqrt(tidy(c_a.dot(c_a)), pos)
    x = _tidied(c_a / norm_a, say, "frame x")
    say(f"frame: x · c_{b} and |w|")
    x_dot_cb = tidy(c_a.dot(c_b) / norm_a)
    w = c_b - x_dot_cb * x
    # An orthogonal chart (x · c_b = 0) tidies |c_b|² as it always has; a non-orthogonal
    # one's |w|² is a fraction in sin/cos that the polynomial reduction handles fast.
    norm_w_sq = c_b.dot(c_b) - x_dot_cb**2
    norm_w = positive_sqrt(tidy(norm_w_sq) if x_dot_cb == 0 else tidy_fraction(norm_w_sq), pos)
    y = _tidied(w / norm_w, say, "frame y")
    normal = _tidied(c_a.cross(c_b) / (norm_a * norm_w), say, "normal N")
    say("metric form M")
    metric = sympy.Matrix([[norm_a, x_dot_cb], [0, norm_w]])
    metric_inv = _inverse_upper_2x2(metric)
    c_aa, c_ab, c_bb = c_a.diff(a), c_a.diff(b), c_b.diff(b)
    second = _tidied(sympy.Matrix([[c_aa.dot(normal), c_ab.dot(normal)],
                                   [c_ab.dot(normal), c_bb.dot(normal)]]), say, "second fundamental form")
    curvature = _tidied(-metric_inv.T * second * metric_inv, say, "curvature form K")
    torsion = _tidied(sympy.Matrix([[y.dot(c_aa), y.dot(c_ab)]]) / norm_a * metric_inv, say, "torsion form T")
    return SurfaceForms(surface, x, y, normal, metric, curvature, torsion)


SIMPLE_OPS = 6


def opaque_forms(forms: SurfaceForms, owner: str):
    """Replace the non-trivial entries of M, K, T by abstract functions of the coordinates.

    Montana's equations and the Lie brackets then stay small and CSE-friendly (a form
    entry is differentiated as ``K_o_11(v_o)``, once); the returned ``(f(a, b), value)``
    pairs give the values, to be substituted or bound as definitions. Entries of at most
    ``SIMPLE_OPS`` operations (a sphere's ``1/r``, ``r cos u``) stay explicit.
    """
    pairs = []

    def entry(name, value):
        value = sympy.sympify(value)
        args = tuple(c for c in forms.surface.coordinates if c in value.free_symbols)
        if sympy.count_ops(value) <= SIMPLE_OPS or not args:
            return value
        applied = sympy.Function(name, real=True)(*args)
        pairs.append((applied, value))
        return applied

    def opaque(matrix, letter, symmetric=False):
        out = sympy.zeros(matrix.rows, matrix.cols)
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                if symmetric and j < i:
                    out[i, j] = out[j, i]
                    continue
                index = f"{i + 1}{j + 1}" if matrix.rows > 1 else f"{j + 1}"
                out[i, j] = entry(f"{letter}_{owner}_{index}", matrix[i, j])
        return out

    metric = opaque(forms.metric_form, "M")
    curvature = opaque(forms.curvature_form, "K", symmetric=True)
    torsion = opaque(forms.torsion_form, "T")
    return SurfaceForms(forms.surface, forms.frame_x, forms.frame_y, forms.normal,
                        metric, curvature, torsion), tuple(pairs)
