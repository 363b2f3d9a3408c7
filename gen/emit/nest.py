"""Loop-invariant hoisting: a kernel body split into what is evaluated once per group of
points and what is evaluated at every point.

A kernel with inner arguments (:attr:`gen.ir.Kernel.inner_arguments`, e.g. ``psi(lam, sigma,
p)`` swept along λ for one sample σ) is often called on batches where the other arguments
are the same for many consecutive points: σ (B, 1, k) against λ (1, T, 1). Every CSE
statement that depends on none of the inner arguments' entries (directly or through earlier
statements) has one value per group; the C backend's nested entry computes those once per
group and only the rest per point (the numpy kernels get the same saving from broadcasting).

The split is a pure function of the CSE'd body (:class:`gen.emit.statements.KernelBody`): it
changes no expression, so the nested and the flat evaluation print the same statements.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NestSplit:
    """Indices into a :class:`~gen.emit.statements.KernelBody`.

    ``group``: temporaries (in body order) that depend on no inner entry; ``point``: the
    other temporaries, in body order; ``hoisted``: the symbols computed per group that the
    per-point part reads (argument entries and group temporaries, in body order: first the
    argument entries in argument order, then temporaries); ``group_outputs`` /
    ``point_outputs``: output entries (row-major indices) constant within a group, or not.
    """

    group: tuple[int, ...]
    point: tuple[int, ...]
    hoisted: tuple
    group_outputs: tuple[int, ...]
    point_outputs: tuple[int, ...]


def split_body(body, inner_symbols, argument_symbols) -> NestSplit:
    """Split ``body`` by dependence on ``inner_symbols`` (the inner arguments' entries).

    ``argument_symbols``: every argument entry of the kernel in argument order (the hoisted
    argument entries keep that order)."""
    varying = set(inner_symbols)
    group, point = [], []
    free = body.free_symbols  # memoised (gen.emit.statements.KernelBody): the renderer asks again
    for i, (name, expr) in enumerate(body.temporaries):
        if free(expr) & varying:
            varying.add(name)
            point.append(i)
        else:
            group.append(i)
    group_outputs, point_outputs = [], []
    for i, expr in enumerate(body.outputs):
        (point_outputs if free(expr) & varying else group_outputs).append(i)
    read = set()  # what the per-point part reads
    for i in point:
        read |= free(body.temporaries[i][1])
    for i in point_outputs:
        read |= free(body.outputs[i])
    read -= varying
    group_names = [body.temporaries[i][0] for i in group]
    hoisted = [s for s in argument_symbols if s in read and s not in varying]
    hoisted += [s for s in group_names if s in read]
    return NestSplit(tuple(group), tuple(point), tuple(hoisted), tuple(group_outputs), tuple(point_outputs))
