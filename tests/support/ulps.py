"""The numpy kernels' own sensitivity to the last bits of their transcendental values.

glibc's libmvec (the compiled C batch loops) documents at most 4 ulp for sin, cos, tan and
arctan2; libm (numpy) less than 1. Where a kernel cancels such values (ρ cos 2v + ρ ≈ 2ρ cos² v
near a chart pole) a 1-ulp difference moves the result by far more than 1e-13 relative, for
either library: comparisons of C against numpy allow the numpy kernel's own change under
4-ulp moves of those values, measured by re-running it with a perturbed ``np``.
"""

import numpy as np


class UlpNumpy:
    """numpy whose sin, cos, tan and arctan2 results are moved by 4 ulp with random signs:
    glibc's libmvec (the C batch loops) documents at most 4 ulp for these, libm (numpy) < 1.
    Near a chart pole a kernel can cancel two such values (ρ cos 2v + ρ ≈ 2ρ cos²v at
    v → ±π/2): a 1-ulp difference of cos(2v) then moves the result by ~1 %, and the exact
    value (40 digits) differs from numpy's by as much as from C's."""

    def __init__(self, rng):
        self._rng = rng

    def __getattr__(self, name):
        return getattr(np, name)

    def _moved(self, value):
        return value * (1 + 4 * 2.0 ** -52 * self._rng.choice((-1, 1), np.shape(value)))

    def sin(self, a):
        return self._moved(np.sin(a))

    def cos(self, a):
        return self._moved(np.cos(a))

    def tan(self, a):
        return self._moved(np.tan(a))

    def arctan2(self, a, b):
        return self._moved(np.arctan2(a, b))


def function_value_sensitivity(nk, fn, args, kw, expected, rng, draws=3):
    """Largest change of the numpy kernel when its transcendental values move by 4 ulp."""
    real = nk.np
    try:
        nk.np = UlpNumpy(rng)
        return np.max([np.abs(fn(*args, **kw) - expected) for _ in range(draws)], axis=0)
    finally:
        nk.np = real
