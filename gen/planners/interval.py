"""Interval arithmetic over the generated numpy kernels, at run time and without sympy: a
kernel's emitted block function is executed with :class:`Interval` values in place of
arrays, so its output encloses every value the kernel takes over a box of arguments.

    from gen.planners.interval import Interval, interval_kernel
    f = interval_kernel(k, "dpsi_dlam")                  # k: a loaded numpy module
    out = f([lam_lo, lam_hi], sigma, p)                  # list of Interval, one per entry

How: the numpy template emits, for each kernel ``name``, a block function
``_<name>_block(arg1, …, params)`` whose arguments are batch-last arrays ``(size, B)`` and
whose body is straight-line code over ``np.sin``, ``np.cos``, ``np.arctan2``, ``np.sqrt``,
``abs``, ``np.sign``, ``+ − × ÷`` and powers, writing entries into ``out = np.empty(...)``.
:func:`interval_kernel` rebinds that function's ``np`` to :data:`INTERVAL_NUMPY`, whose
functions take and return :class:`Interval`, and whose ``empty`` collects the entries.

Soundness: every operation rounds its lower end down and its upper end up
(``np.nextafter``; IEEE arithmetic is correctly rounded, so one step suffices), and the
libm functions (sin, cos, atan2, sqrt) are widened by four ulps — their error is within
one ulp on glibc (libmvec's bound is four). Division by an interval that contains 0, and
a function applied outside its domain, give the whole line (or NaN ends, which the caller
treats as unbounded): the enclosure is then useless but never wrong.
"""

from __future__ import annotations

import math
import types

import numpy as np

__all__ = ["Interval", "INTERVAL_NUMPY", "interval_kernel", "hull"]

_INF = np.inf
TWO_PI = 2.0 * math.pi


def _down(x):
    return np.nextafter(x, -_INF)


def _up(x):
    return np.nextafter(x, _INF)


def _widen(lo, hi, ulps=4):
    return lo - ulps * np.spacing(np.abs(lo)), hi + ulps * np.spacing(np.abs(hi))


def _ends(x):
    """``(lo, hi)`` of an Interval or a number/array (a point: exact, no widening)."""
    if isinstance(x, Interval):
        return x.lo, x.hi
    x = np.asarray(x, float)
    return x, x


class Interval:
    """``[lo, hi]`` elementwise (numpy arrays or floats of one broadcast shape)."""

    __slots__ = ("lo", "hi")
    __array_priority__ = 1000  # numpy defers to our reflected operators

    def __init__(self, lo, hi=None):
        self.lo = np.asarray(lo, float)
        self.hi = self.lo if hi is None else np.asarray(hi, float)

    def __repr__(self):
        return f"Interval({self.lo!r}, {self.hi!r})"

    # ---- arithmetic
    def __add__(self, other):
        a, b = _ends(other)
        return Interval(_down(self.lo + a), _up(self.hi + b))

    __radd__ = __add__

    def __neg__(self):
        return Interval(-self.hi, -self.lo)

    def __pos__(self):
        return self

    def __sub__(self, other):
        a, b = _ends(other)
        return Interval(_down(self.lo - b), _up(self.hi - a))

    def __rsub__(self, other):
        a, b = _ends(other)
        return Interval(_down(a - self.hi), _up(b - self.lo))

    def __mul__(self, other):
        a, b = _ends(other)
        with np.errstate(invalid="ignore"):
            p = (self.lo * a, self.lo * b, self.hi * a, self.hi * b)
            lo = np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))
            hi = np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))
        return Interval(_down(lo), _up(hi))

    __rmul__ = __mul__

    def reciprocal(self):
        zero = (self.lo <= 0) & (self.hi >= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            lo, hi = _down(1.0 / self.hi), _up(1.0 / self.lo)
        return Interval(np.where(zero, -_INF, lo), np.where(zero, _INF, hi))

    def __truediv__(self, other):
        return self * (other.reciprocal() if isinstance(other, Interval) else Interval(other).reciprocal())

    def __rtruediv__(self, other):
        return Interval(other) * self.reciprocal()

    def __pow__(self, exponent):
        if isinstance(exponent, Interval):
            raise TypeError("interval exponents are not supported")
        e = float(exponent)
        if e == int(e):
            n = int(e)
            if n == 0:
                return Interval(np.ones_like(self.lo))
            if n < 0:
                return (self ** (-n)).reciprocal()
            a, b = self.lo ** n, self.hi ** n
            if n % 2:  # odd: increasing
                return Interval(_down(a), _up(b))
            lo = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(a, b))
            # x**n for n > 2 is a chain of roundings: widen by n ulps
            lo, hi = _widen(lo, np.maximum(a, b), n)
            return Interval(np.maximum(lo, 0.0), hi)
        # a non-integral exponent: defined for x >= 0, monotone
        with np.errstate(invalid="ignore", divide="ignore"):
            lo_b, hi_b = np.maximum(self.lo, 0.0), self.hi
            a, b = lo_b ** e, hi_b ** e
        lo, hi = (a, b) if e > 0 else (b, a)
        lo, hi = _widen(lo, hi)
        bad = self.hi < 0
        return Interval(np.where(bad, np.nan, lo), np.where(bad, np.nan, hi))

    def __abs__(self):
        lo = np.where(self.lo >= 0, self.lo, np.where(self.hi <= 0, -self.hi, 0.0))
        return Interval(lo, np.maximum(np.abs(self.lo), np.abs(self.hi)))

    def magnitude(self):
        """``max(|lo|, |hi|)``: the largest absolute value in the interval (NaN → inf)."""
        m = np.maximum(np.abs(self.lo), np.abs(self.hi))
        return np.where(np.isnan(m), _INF, m)


def _cos(x):
    lo, hi = _ends(x)
    a, b = np.cos(lo), np.cos(hi)
    out_lo, out_hi = np.minimum(a, b), np.maximum(a, b)
    with np.errstate(invalid="ignore"):
        has_max = np.ceil(lo / TWO_PI) * TWO_PI <= hi                  # 2πk inside
        has_min = np.ceil((lo - math.pi) / TWO_PI) * TWO_PI + math.pi <= hi  # π + 2πk inside
        wide = (hi - lo) >= TWO_PI
    out_hi = np.where(has_max | wide, 1.0, out_hi)
    out_lo = np.where(has_min | wide, -1.0, out_lo)
    out_lo, out_hi = _widen(out_lo, out_hi)
    return Interval(np.maximum(out_lo, -1.0), np.minimum(out_hi, 1.0))


def _sin(x):
    # sin x = cos(x − π/2); the shift is rounded outward first
    lo, hi = _ends(x)
    return _cos(Interval(_down(lo - math.pi / 2), _up(hi - math.pi / 2)))


def _sqrt(x):
    lo, hi = _ends(x)
    with np.errstate(invalid="ignore"):
        a, b = np.sqrt(np.maximum(lo, 0.0)), np.sqrt(hi)
    a, b = _widen(a, b)
    return Interval(np.maximum(a, 0.0), b)


def _arctan2(y, x):
    """atan2 over a box: the corners' extremes when the box avoids the origin and the branch
    cut (the negative x axis); ``[−π, π]`` otherwise."""
    ylo, yhi = _ends(y)
    xlo, xhi = _ends(x)
    corners = [np.arctan2(a, b) for a in (ylo, yhi) for b in (xlo, xhi)]
    lo = np.minimum(np.minimum(corners[0], corners[1]), np.minimum(corners[2], corners[3]))
    hi = np.maximum(np.maximum(corners[0], corners[1]), np.maximum(corners[2], corners[3]))
    cut = (xlo <= 0) & (ylo <= 0) & (yhi >= 0)  # touches the cut or contains the origin
    lo, hi = _widen(lo, hi)
    return Interval(np.where(cut, -math.pi - 1e-15, lo), np.where(cut, math.pi + 1e-15, hi))


def _sign(x):
    lo, hi = _ends(x)
    return Interval(np.sign(lo), np.sign(hi))


def _abs(x):
    return abs(x) if isinstance(x, Interval) else np.abs(x)


class _Rows:
    """What ``np.empty((n, B))`` returns inside an interval kernel: it collects ``out[i] = e``."""

    def __init__(self, shape):
        self.shape = shape
        self.rows = [None] * shape[0]

    def __setitem__(self, i, value):
        self.rows[i] = value


def _monotone(fn):
    """An increasing libm function on intervals (widened by four ulps)."""
    def apply(x):
        lo, hi = _ends(x)
        with np.errstate(invalid="ignore", divide="ignore"):
            a, b = _widen(fn(lo), fn(hi))
        return Interval(a, b)
    return apply


class _IntervalNumpy(types.SimpleNamespace):
    def __getattr__(self, name):
        raise AttributeError(f"the interval evaluator has no np.{name}: a kernel using it cannot be "
                             "enclosed (add it to gen/planners/interval.py, or use the grid S_max)")


INTERVAL_NUMPY = _IntervalNumpy(
    sin=_sin, cos=_cos, sqrt=_sqrt, arctan2=_arctan2, sign=_sign, abs=_abs, absolute=_abs,
    tanh=_monotone(np.tanh), exp=_monotone(np.exp), log=_monotone(np.log), arctan=_monotone(np.arctan),
    empty=lambda shape, *a, **k: _Rows(shape), pi=math.pi, e=math.e)


class _Args:
    """A batch-last argument ``(size, B)`` of intervals: ``args[i]`` is entry i's Interval."""

    def __init__(self, lo, hi):
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.shape = self.lo.shape

    def __getitem__(self, i):
        return Interval(self.lo[i], self.hi[i])


def interval_kernel(module, name):
    """``f(*args, params) → list of Interval`` (one per output entry, each (B,)): the block
    function of kernel ``name`` of a loaded numpy module, run on intervals. Each argument is
    a pair ``(lo, hi)`` of batch-last arrays ``(size, B)``; ``params`` a tuple of floats or
    (B,) arrays (points)."""
    block = getattr(module, f"_{name}_block", None)
    if block is None:
        raise AttributeError(f"{module.__name__} has no block function _{name}_block (a numpy kernel module?)")
    namespace = dict(block.__globals__)
    namespace["np"] = INTERVAL_NUMPY
    fn = types.FunctionType(block.__code__, namespace, block.__name__, block.__defaults__, block.__closure__)

    def run(*arguments):
        *args, params = arguments
        wrapped = [_Args(lo, hi) for lo, hi in args]
        out = fn(*wrapped, tuple(params))
        B = wrapped[0].shape[1]
        rows = []
        for r in out.rows:
            if isinstance(r, Interval):
                rows.append(Interval(np.broadcast_to(r.lo, (B,)), np.broadcast_to(r.hi, (B,))))
            else:
                v = np.broadcast_to(np.asarray(r, float), (B,))
                rows.append(Interval(v, v))
        return rows
    return run


def hull(rows):
    """``(lo, hi)`` arrays (n, B) of a list of Interval rows."""
    return np.stack([r.lo for r in rows]), np.stack([r.hi for r in rows])
