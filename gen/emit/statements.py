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


def _dependency_order(statements):
    """Stable topological order: each statement after the statements whose names it uses."""
    pending = list(statements)
    defined = {name for name, _ in statements}
    done: set = set()
    ordered = []
    while pending:
        for i, (name, expr) in enumerate(pending):
            if not (expr.free_symbols & defined) - done:
                ordered.append(pending.pop(i))
                done.add(name)
                break
        else:  # pragma: no cover - definitions form a DAG, so this cannot happen
            raise ValueError("cyclic kernel definitions: " + ", ".join(str(n) for n, _ in pending))
    return ordered


def kernel_body(kernel: Kernel, pool: ConstantPool) -> KernelBody:
    """One CSE over the definitions and the outputs together; the temporaries and the named
    definitions are then ordered so that each comes after what it uses."""
    temps = sympy.numbered_symbols("_t", real=True)
    names = [name for name, _ in kernel.definitions]
    values = [hoist_constants(sympy.sympify(v), pool) for _, v in kernel.definitions]
    entries = [hoist_constants(sympy.sympify(e), pool) for e in kernel.entries()]
    replacements, reduced = sympy.cse(values + entries, symbols=temps, order="canonical")
    statements = _dependency_order(list(replacements) + list(zip(names, reduced[:len(values)])))
    reduced = reduced[len(values):]
    return KernelBody(kernel, tuple(statements), tuple(reduced))
