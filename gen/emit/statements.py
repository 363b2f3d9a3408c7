"""One CSE per kernel: a kernel's output entries → ordered assignment statements.

Numeric constants (``√5/(4√π)``) are folded to 17-significant-digit floats and hoisted to
module level, so kernels never recompute them and printing is exact and deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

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
    # expression → its free symbols, filled on demand by free_symbols(); one dict may serve
    # all the bodies of a module (their statements repeat), never compared or printed
    free_memo: dict = field(default_factory=dict, compare=False, repr=False)

    def free_symbols(self, expr) -> frozenset:
        """``expr.free_symbols`` of one of the body's expressions, computed once (sympy walks
        the tree at every call, and rendering asks for every statement several times)."""
        hit = self.free_memo.get(expr)
        if hit is None:
            hit = self.free_memo[expr] = frozenset(expr.free_symbols)
        return hit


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


def hoist_constants(expr: sympy.Expr, pool: ConstantPool, memo: dict | None = None) -> sympy.Expr:
    """Replace every maximal symbol-free, non-rational subexpression by a pool constant.

    ``memo`` (subexpression → result, or None) lets a repeated subtree be rebuilt once; the
    pool numbers constants by first appearance either way."""
    hit = memo.get(expr) if memo is not None else None
    if hit is not None:
        return hit
    if _is_folded_constant(expr) or isinstance(expr, sympy.NumberSymbol):
        out = pool.symbol_for(expr)
    elif not expr.args or not expr.free_symbols:
        out = expr
    elif isinstance(expr, sympy.Pow) and expr.exp.is_Rational:
        base = hoist_constants(expr.base, pool, memo)
        out = expr if base is expr.base else expr.func(base, expr.exp)
    else:
        args = [hoist_constants(a, pool, memo) for a in expr.args]
        # nothing hoisted below: the expression itself (a rebuild would give an equal one, at the
        # price of sympy's flattening and assumption queries on every node)
        out = expr if all(a is b for a, b in zip(args, expr.args)) else expr.func(*args)
    if memo is not None:
        memo[expr] = out
    return out


def _dependency_order(statements):
    """Stable topological order: each statement after the statements whose names it uses."""
    defined = {name for name, _ in statements}
    pending = [(statement, statement[1].free_symbols & defined) for statement in statements]
    done: set = set()
    ordered = []
    while pending:
        for i, (statement, needs) in enumerate(pending):
            if not needs - done:
                ordered.append(statement)
                done.add(statement[0])
                del pending[i]
                break
        else:  # pragma: no cover - definitions form a DAG, so this cannot happen
            raise ValueError("cyclic kernel definitions: " + ", ".join(str(s[0]) for s, _ in pending))
    return ordered


def kernel_body(kernel: Kernel, pool: ConstantPool, memo: dict | None = None,
                free_memo: dict | None = None) -> KernelBody:
    """One CSE over the definitions and the outputs together; the temporaries and the named
    definitions are then ordered so that each comes after what it uses. A kernel with
    ``shared_definitions`` keeps its definitions as they are (in their order, constants
    hoisted) and CSEs its outputs only, the temporaries after the definitions.

    ``memo``: a constant-hoisting memo shared by the kernels of one module (the same pool), or
    None for one per kernel; it is used only for kernels without Floats. ``free_memo``: the
    :attr:`KernelBody.free_memo` to share (None: the body's own)."""
    free_memo = {} if free_memo is None else free_memo
    temps = sympy.numbered_symbols("_t", real=True)
    names = [name for name, _ in kernel.definitions]
    values = [sympy.sympify(v) for _, v in kernel.definitions]
    entries = [sympy.sympify(e) for e in kernel.entries()]
    # sympy < 1.13 has Float(2.0) == 2, so a memo would mix up 2*x and 2.0*x; no Floats, no risk
    if any(e.has(sympy.Float) for e in values + entries):
        memo = None
    elif memo is None:
        memo = {}
    values = [hoist_constants(v, pool, memo) for v in values]
    entries = [hoist_constants(e, pool, memo) for e in entries]
    if kernel.shared_definitions:
        replacements, reduced = sympy.cse(entries, symbols=temps, order="canonical")
        statements = list(zip(names, values)) + list(replacements)
        return KernelBody(kernel, tuple(statements), tuple(reduced), free_memo)
    replacements, reduced = sympy.cse(values + entries, symbols=temps, order="canonical")
    statements = _dependency_order(list(replacements) + list(zip(names, reduced[:len(values)])))
    reduced = reduced[len(values):]
    return KernelBody(kernel, tuple(statements), tuple(reduced), free_memo)
