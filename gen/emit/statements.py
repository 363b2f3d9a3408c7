"""One CSE per kernel: a kernel's output entries → ordered assignment statements.

Numeric constants (``√5/(4√π)``) are folded to 17-significant-digit floats and hoisted to
module level, so kernels never recompute them and printing is exact and deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..ir import Kernel


@dataclass(frozen=True)
class KernelBody:
    """Printable pieces of a kernel, still as sympy expressions.

    ``temporaries``: ``(name, expr)`` in evaluation order; ``outputs``: the output entries
    (row-major) in terms of the arguments, temporaries and hoisted constants.
    """

    kernel: Kernel
    temporaries: tuple[tuple[sympy.Symbol, sympy.Expr], ...]
    outputs: tuple[sympy.Expr, ...]


class ConstantPool:
    """Module-level numeric constants shared by every kernel of one module."""

    def __init__(self):
        self._by_value: dict[str, sympy.Symbol] = {}

    def symbol_for(self, expr: sympy.Expr) -> sympy.Symbol:
        text = repr(float(sympy.N(expr, 30)))
        if text not in self._by_value:
            self._by_value[text] = sympy.Symbol(f"_C{len(self._by_value)}", real=True)
        return self._by_value[text]

    def items(self) -> list[tuple[str, str]]:
        return [(s.name, value) for value, s in self._by_value.items()]


def _is_folded_constant(e: sympy.Expr) -> bool:
    return (not e.free_symbols and not e.is_Integer and not e.is_Rational
            and not isinstance(e, sympy.NumberSymbol) and e.is_real is not False)


def hoist_constants(expr: sympy.Expr, pool: ConstantPool) -> sympy.Expr:
    """Replace every maximal symbol-free, non-rational subexpression by a pool constant."""
    if _is_folded_constant(expr):
        return pool.symbol_for(expr)
    if isinstance(expr, sympy.NumberSymbol):
        return pool.symbol_for(expr)
    if not expr.args or not expr.free_symbols:
        return expr
    if isinstance(expr, sympy.Pow) and expr.exp.is_Rational:
        return expr.func(hoist_constants(expr.base, pool), expr.exp)
    return expr.func(*[hoist_constants(a, pool) for a in expr.args])


def _independent_groups(definitions):
    """Split ordered definitions into runs whose values use no name defined in the same run,
    so each run can share one CSE and still be evaluated before what depends on it."""
    groups, current, defined = [], [], set()
    for name, value in definitions:
        if sympy.sympify(value).free_symbols & defined:
            groups.append(current)
            current, defined = [], set()
        current.append((name, value))
        defined.add(name)
    if current:
        groups.append(current)
    return groups


def kernel_body(kernel: Kernel, pool: ConstantPool) -> KernelBody:
    """CSE the definitions, then the outputs (which may use the definitions' names)."""
    temps = sympy.numbered_symbols("_t", real=True)
    statements = []
    for group in _independent_groups(kernel.definitions):
        names = [name for name, _ in group]
        values = [hoist_constants(sympy.sympify(v), pool) for _, v in group]
        replacements, reduced = sympy.cse(values, symbols=temps, order="canonical")
        statements += list(replacements) + list(zip(names, reduced))
    entries = [hoist_constants(sympy.sympify(e), pool) for e in kernel.entries()]
    replacements, reduced = sympy.cse(entries, symbols=temps, order="canonical")
    statements += replacements
    return KernelBody(kernel, tuple(statements), tuple(reduced))
