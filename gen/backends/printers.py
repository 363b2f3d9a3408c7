"""Expression printers, one per backend of :mod:`gen.backends` (each backend file names its printer)."""

from __future__ import annotations

import sympy
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from ..ir import RESERVED, local_name  # noqa: F401  (RESERVED re-exported)


class _Names:
    def _print_Symbol(self, expr):
        return local_name(expr)


class NumpyExprPrinter(_Names, NumPyPrinter):
    """numpy spelling: ``np.sin``; reciprocal powers as divisions."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "allow_unknown_functions": False})

    def _print_Pow(self, expr, rational=False):
        if expr.exp == -1:
            return f"1/{self.parenthesize(expr.base, 1000)}"
        if expr.exp.is_Integer and expr.exp > 0:
            return f"{self.parenthesize(expr.base, 1000)}**{int(expr.exp)}"
        return super()._print_Pow(expr, rational=rational)

    def doprint(self, expr, assign_to=None):
        return super().doprint(expr, assign_to).replace("numpy.", "np.")


class CasadiExprPrinter(_Names, PythonCodePrinter):
    """CasADi spelling: ``ca.sin`` on SX symbols."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True})

    def _print_Pow(self, expr, rational=False):
        if expr.exp == -1:
            return f"1/{self.parenthesize(expr.base, 1000)}"
        return super()._print_Pow(expr, rational=rational)

    def _print_sign(self, expr):
        # the Python printer's `0.0 if x == 0 else copysign(1, x)` cannot branch on an SX
        return f"ca.sign({self._print(expr.args[0])})"

    def _print_sinc(self, expr):
        # sin(s)/s with its limit 1 at s = 0 (if_else discards the unselected 0/0).
        s = self._print(expr.args[0])
        return f"ca.if_else(ca.fabs({s}) < 1e-8, 1 - ({s})**2/6, ca.sin({s})/({s}))"

    def doprint(self, expr, assign_to=None):
        return super().doprint(expr, assign_to).replace("math.", "ca.")


# Names a C kernel must not use for a spec symbol: C keywords, the <math.h> functions the
# printer calls and the template's own locals; such a symbol gets a trailing underscore.
C_RESERVED = frozenset("""
auto break case char const continue default do double else enum extern float for goto if inline int
long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while _Bool _Complex _Imaginary bool true false NULL
sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 sqrt cbrt pow fabs floor ceil fmod hypot
fmin fmax copysign erf erfc tgamma lgamma round trunc
b n nb i j k start stop in_t out_t p_stride
""".split())


def c_name(name: str) -> str:
    """A generated-code name (``gen.ir.local_name``) made safe for C."""
    return name + "_" if name in C_RESERVED else name


MAX_PRODUCT_POWER = 64  # integer powers up to this are printed as products (relative error < n ulp)


def _power_product(b: str, n: int) -> str:
    """``b**n`` (n >= 1) as a parenthesised product by squaring: n = 5 → ``((b*b)*(b*b)*b)``."""
    if n <= 4:
        return b if n == 1 else "(" + "*".join([b] * n) + ")"
    half = _power_product(b, n // 2)
    return f"({half}*{half}*{b})" if n % 2 else f"({half}*{half})"


class CExprPrinter(C99CodePrinter):
    """C99 spelling for the compiled backend: nhgen's local names, reciprocal powers as
    divisions, small integer powers as products, ``sinc`` with its limit at 0."""

    def __init__(self):
        super().__init__({"allow_unknown_functions": False})

    def _print_Symbol(self, expr):
        return c_name(local_name(expr))

    def _print_Pow(self, expr, rational=False):
        base, e = expr.base, expr.exp
        b = self.parenthesize(base, PRECEDENCE["Mul"])  # a product or sum in parentheses
        if e.is_Integer and 1 <= abs(int(e)) <= 4:
            n = int(e)
            prod = b if abs(n) == 1 else "(" + "*".join([b] * abs(n)) + ")"
            return prod if n > 0 else f"1.0/{prod}"
        if e.is_Integer and abs(int(e)) <= MAX_PRODUCT_POWER:
            # as products by squaring, (b*b)*(b*b)*b: like b**(k/2) below, a pow() call would
            # keep GCC from vectorising the whole block loop (λ**5 of the regrasp polynomials)
            prod = _power_product(b, abs(int(e)))
            return prod if e > 0 else f"1.0/{prod}"
        if e.is_Rational and e.q == 2 and abs(e.p) <= 9:
            # b**(k/2) as sqrt(b) times an integer power: pow() has no SIMD variant, and one
            # pow call keeps GCC from vectorising the whole block loop; sqrt is a vector
            # instruction (and GCC merges it with a sqrt(b) the kernel already computes)
            root = f"sqrt({self._print(base)})"
            k = abs(int(e.p)) // 2
            prod = root if k == 0 else "(" + "*".join([b] * k + [root]) + ")"
            return prod if e > 0 else f"1.0/{prod}"
        return f"pow({self._print(base)}, {self._print(sympy.Float(float(e), 17))})"

    def _print_sinc(self, expr):
        s = self.parenthesize(expr.args[0], PRECEDENCE["Mul"])
        return f"(fabs({s}) < 1e-8 ? 1.0 - {s}*{s}/6.0 : sin({s})/{s})"

    def _print_Rational(self, expr):
        return f"{float(expr.p)!r}/{float(expr.q)!r}"

    def _print_Integer(self, expr):
        return f"{float(expr.p)!r}"
