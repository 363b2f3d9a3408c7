"""Flows on the strata of a generated grasp module (``grasp:`` specs; Goodwine n.d.-a, §2.3).

A *step* is ``(field, tau)``: flow along the vector field ``field(x) -> (n,)`` for the signed
time ``tau`` (``tau < 0`` flows along −field for |tau|). A *sequence* is a list of steps in
time order (the first acts first), e.g. Goodwine (n.d.-a) eq. (4) for fingers i then j::

    [(lift(k, i), t1), (stratum_field(k, S_i, {...}), t2), (lift(k, i), -t1),
     (lift(k, j), t4), (stratum_field(k, S_j, {...}), t5), (lift(k, j), -t4)]

numpy/scipy and the generated kernels only (no sympy).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["stratum_field", "lift", "flow", "flow_samples", "flow_sequence", "extended_rank"]


def stratum_field(k, stratum: str, weights: dict, p=None, check=True):
    """The field ``Σ weights[label] · g_label`` of stratum ``stratum`` (labels from
    ``k.STRATA[stratum]['inputs']``) as a function of x; ``check=False`` skips the kernel's
    domain check (the caller checks the states it keeps)."""
    labels = k.STRATA[stratum]["inputs"]
    unknown = sorted(set(weights) - set(labels))
    if unknown:
        raise KeyError(f"{stratum} has no input {unknown[0]!r} (its inputs: {', '.join(labels)})")
    u = np.zeros(len(labels))
    for label, value in weights.items():
        u[labels.index(label)] = value
    fields = getattr(k, f"vector_fields_{stratum}")
    return lambda x: fields(x, p, check=check) @ u


def lift(k, finger: str, p=None):
    """The lift field ∂/∂h of ``finger`` (``k.lift_fields`` column); flow it for −t to lower."""
    i = list(k.FINGERS).index(finger)
    return lambda x: k.lift_fields(x, p)[:, i]


def flow(field, x0, tau: float, rtol=1e-13, atol=1e-14) -> np.ndarray:
    """``φ_field^tau(x0)`` by DOP853."""
    x0 = np.asarray(x0, dtype=float)
    if tau == 0.0:
        return x0.copy()
    sign = 1.0 if tau > 0 else -1.0
    sol = solve_ivp(lambda t, x: sign * field(x), (0.0, abs(tau)), x0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"flow failed: {sol.message}")
    return sol.y[:, -1]


def flow_samples(field, x0, tau: float, samples: int = 5, rtol=1e-13, atol=1e-14):
    """``(φ_field^tau(x0), states)``: the end point by DOP853 and ``states`` (samples, n) at
    ``samples`` equally spaced times of the flow, both ends included (the interior ones from
    the integrator's dense output)."""
    x0 = np.asarray(x0, dtype=float)
    if tau == 0.0:
        return x0.copy(), np.repeat(x0[None], samples, axis=0)
    sign = 1.0 if tau > 0 else -1.0
    sol = solve_ivp(lambda t, x: sign * field(x), (0.0, abs(tau)), x0, method="DOP853", rtol=rtol, atol=atol,
                    dense_output=True)
    if not sol.success:
        raise RuntimeError(f"flow failed: {sol.message}")
    end = sol.y[:, -1]
    states = sol.sol(np.linspace(0.0, abs(tau), samples)).T
    states[0], states[-1] = x0, end
    return end, states


def flow_sequence(steps, x0, rtol=1e-13, atol=1e-14, states=False):
    """The end point of the sequence ``steps`` (time order) from ``x0``; with ``states``, also
    the list of the points after each step (x0 first)."""
    points = [np.asarray(x0, dtype=float)]
    for field, tau in steps:
        points.append(flow(field, points[-1], tau, rtol, atol))
    return (points[-1], points) if states else points[-1]


def extended_rank(k, x, p=None, tol=1e-9, columns=None) -> tuple[int, float]:
    """``(rank, smallest singular value)`` of the extended stratified system's fields at x
    (``columns``: a subset, by index), in the coordinates of S_B (the gap rows dropped; the
    fields are tangent to the unit quaternions). Full rank is ``k.EXTENDED_DIMENSION``."""
    B = np.asarray(k.extended_fields(x, p))
    if columns is not None:
        B = B[:, list(columns)]
    keep = [i for i, name in enumerate(k.STATE) if not name.startswith("h_")]
    s = np.linalg.svd(B[keep], compute_uv=False)
    rank = int(np.sum(s > tol * max(1.0, s[0])))
    return rank, float(s[min(rank, len(s)) - 1]) if rank else 0.0
