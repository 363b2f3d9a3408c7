"""The triangular-form planner for a body of revolution rolling on a plane (Bicchi et al.
1995 §3, docs/theory.md §7), on the generated kernels only (``triangular_fields``, ``flow_w1``,
``w2_rates``, ``input_map``, ``rhs``).

Inputs w = (u̇, v̇) alternate over intervals of length T: ``[λ_k, 0]`` for even k and
``[0, λ_k]`` for odd k. The plan of Bicchi et al. (1995) — step 1 (u, v), step 2 (a commutator for ψ),
step 3 (a commutator of commutators for x, y) — is compressed as its Remark 1:

* 1-A (``v_f ≠ v_0``): μ2 = −μ1, μ4 = μ3, μ5 = μ6 merge the 22 intervals into 12,
  ``(μ0+μ3, μ1+μ5, −μ3+μ7, −μ5, −μ7, μ5, μ3, −μ5, −μ3+μ7, μ5, −μ7, −μ5)``;
* 1-B (``v_f = v_0``): μ1 = 0 and μ4 = μ3, μ5 = μ6 with μ2 free give 14 intervals,
  ``(μ0, μ2, μ3, −μ2+μ5, −μ3+μ7, −μ5, −μ7, μ5, μ3, −μ5, −μ3+μ7, μ5, −μ7, −μ5)``.

(Both sequences are derived here from the 22-interval plan by merging the intervals that a
void input separates; the paper's OCR of them is damaged.) μ0, μ1 follow from (u_f, v_f), μ3
from ψ_f in closed form, and (μ5, μ7) solve the two nonlinear equations for (x_f, y_f).
Those have several roots: the planner searches from a grid of starts and returns the root
with the least total input Σ|λ_k|, reporting how many distinct roots it found.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(48)
ROOT_TOL = 1e-11
ELEVATION_LIMIT = np.pi / 2 - 1e-3   # the old search ("grid-lm") keeps v inside the chart
POLE_MARGIN = 1e-3                   # w_1 motion needs |cos v| >= this (the chart's pole)
# The dense search's lattice in (μ5 T, μ7 T), and the largest region it will search.
GRID_STEP = (0.05, 0.2)
SEARCH_CAP = (4 * np.pi, 100.0)
FIRST_BOX = (np.pi, 20.0)


class PlanningError(RuntimeError):
    """No admissible plan: the data violate the method's conditions or no root was found."""


@dataclass
class TriangularPlan:
    """A plan: ``lambdas[k]`` is w_1 (k even) or w_2 (k odd) on interval k of length T."""

    method: str
    variant: str
    T: float
    lambdas: list
    mu: dict
    roots_found: int
    final_state: list = field(default_factory=list)
    final_error: float = float("nan")
    planning_time: float = 0.0
    trajectory: object = None
    search: dict = field(default_factory=dict)
    crossings: int = 0

    def as_json(self) -> dict:
        return {"method": self.method, "variant": self.variant, "T": self.T,
                "intervals": len(self.lambdas),
                "lambdas": [float(v) for v in self.lambdas],
                "mu": {k: float(v) for k, v in self.mu.items()},
                "roots_found": self.roots_found, "total_input": float(np.sum(np.abs(self.lambdas))),
                "final_state": [float(v) for v in self.final_state], "final_error": float(self.final_error),
                "planning_time_s": self.planning_time, "search": self.search,
                "pole_crossings": self.crossings}


class Flows:
    """Exact flows of the two input directions of one generated module, in STATE order."""

    def __init__(self, k, p=None):
        if not getattr(k, "TRIANGULAR", False):
            raise PlanningError("this module has no triangular form (see its manifest.json: triangular_form)")
        self.k, self.p = k, p
        self.index = [k.STATE.index(name) for name in k.Z_STATE]  # z position → STATE position

    def z(self, x):
        return np.asarray(x, float)[self.index]

    def sigma(self, x):
        return float(self.k.triangular_fields(x, self.p)[2, 0])

    def w1(self, x, lam, T):
        return self.k.flow_w1(x, [lam, T], self.p, check=False)

    def w2(self, x, lam, T):
        """v moves by λT; (x, y) by Gauss–Legendre quadrature of w2_rates over v."""
        iv = self.index[1]
        v0, v1 = x[iv], x[iv] + lam * T
        nodes = 0.5 * (v1 - v0) * GAUSS_NODES + 0.5 * (v1 + v0)
        batch = np.repeat(x[None, :], len(nodes), axis=0)
        batch[:, iv] = nodes
        gain = 0.5 * (v1 - v0) * GAUSS_WEIGHTS @ self.k.w2_rates(batch, self.p, check=False)
        out = np.array(x, float)
        out[iv] = v1
        out[self.index[3]] += gain[0]
        out[self.index[4]] += gain[1]
        return out

    def run(self, x, lambdas, T):
        for i, lam in enumerate(lambdas):
            x = self.w1(x, lam, T) if i % 2 == 0 else self.w2(x, lam, T)
        return x

    # -- batched flows (the dense search) --------------------------------------------------

    def _harmonic_w2(self):
        """True when w2_rates is a first harmonic in ψ without constant term,
        b(v, ψ) = b(v, 0) cos ψ + b(v, π/2) sin ψ (a plane finger: (ẋ, ẏ) = R(ψ)·…),
        checked at seeded points; then the w_2 flow's integral needs two quadratures per
        elevation interval, whatever ψ."""
        if not hasattr(self, "_harmonic"):
            rng = np.random.default_rng(0)
            X = rng.uniform(-1.2, 1.2, (6, 5))
            ip = self.index[2]
            zero, quarter = X.copy(), X.copy()
            zero[:, ip], quarter[:, ip] = 0.0, np.pi / 2
            b = self.k.w2_rates(X, self.p, check=False)
            b0 = self.k.w2_rates(zero, self.p, check=False)
            b1 = self.k.w2_rates(quarter, self.p, check=False)
            c, s = np.cos(X[:, ip])[:, None], np.sin(X[:, ip])[:, None]
            self._harmonic = bool(np.allclose(b, b0 * c + b1 * s, rtol=1e-12, atol=1e-13))
        return self._harmonic

    def w2_integrals(self, x, v0, v1):
        """(I0, I1), each (N, 2): ∫_{v0}^{v1} b(s, 0) ds and ∫ b(s, π/2) ds (48-point
        Gauss–Legendre, as ``w2``), with the other coordinates from x (N, 5)."""
        iv, ip = self.index[1], self.index[2]
        h, c = 0.5 * (v1 - v0), 0.5 * (v1 + v0)
        nodes = h[:, None] * GAUSS_NODES + c[:, None]
        batch = np.repeat(x[:, None, :], len(GAUSS_NODES), axis=1)
        batch[..., iv] = nodes
        out = []
        for angle in (0.0, np.pi / 2):
            batch[..., ip] = angle
            rates = self.k.w2_rates(batch.reshape(-1, batch.shape[-1]), self.p, check=False)
            out.append(h[:, None] * np.einsum("j,njk->nk", GAUSS_WEIGHTS, rates.reshape(batch.shape[:2] + (2,))))
        return out

    def run_batch(self, x0, lambdas, T, rows=None):
        """Final states (N, 5) for N plans at once: ``lambdas[i]`` is an array (N,) for the
        w_1 intervals; for the w_2 intervals an array (R,) over ``rows`` (N,) indices —
        plans that share their w_2 inputs share their elevation path, so the quadratures are
        done once per row. ``rows=None``: one row per plan."""
        if rows is None:
            rows = np.arange(max(np.size(lam) for lam in lambdas))
        rows = np.asarray(rows)
        n = len(rows)
        X = np.repeat(np.asarray(x0, float)[None, :], n, axis=0)
        iv, ip, ix, iy = self.index[1], self.index[2], self.index[3], self.index[4]
        first = np.unique(rows, return_index=True)[1]
        for i, lam in enumerate(lambdas):
            if i % 2 == 0:
                lam = np.broadcast_to(lam, (n,))
                X = self.k.flow_w1(X, np.stack([lam, np.full(n, T)], -1), self.p, check=False)
                continue
            lam = np.broadcast_to(np.asarray(lam, float), (int(rows.max()) + 1,))
            if self._harmonic_w2():
                ref = np.zeros((len(lam), X.shape[1]))
                ref[rows[first]] = X[first]
                v0 = ref[:, iv]
                I0, I1 = self.w2_integrals(ref, v0, v0 + lam * T)
                c, s = np.cos(X[:, ip])[:, None], np.sin(X[:, ip])[:, None]
                gain = I0[rows] * c + I1[rows] * s
            else:  # the general quadrature, point by point
                v0 = X[:, iv]
                v1 = v0 + lam[rows] * T
                nodes = 0.5 * (v1 - v0)[:, None] * GAUSS_NODES + 0.5 * (v1 + v0)[:, None]
                batch = np.repeat(X[:, None, :], len(GAUSS_NODES), axis=1)
                batch[..., iv] = nodes
                rates = self.k.w2_rates(batch.reshape(-1, X.shape[1]), self.p, check=False)
                gain = 0.5 * (v1 - v0)[:, None] * np.einsum("j,njk->nk", GAUSS_WEIGHTS,
                                                            rates.reshape(n, len(GAUSS_NODES), 2))
            X = X.copy()
            X[:, iv] += lam[rows] * T
            X[:, ix] += gain[:, 0]
            X[:, iy] += gain[:, 1]
        return X


def sequence(variant: str, mu: dict) -> list:
    """The interval inputs λ_0 … λ_{N−1}: the paper's steps 1–3 (22 intervals, with
    μ4 = μ3 and μ6 = μ5 unless given), Remark 1-A (12) or Remark 1-B (14)."""
    m0, m1, m2, m3, m5, m7 = (mu[k] for k in ("mu0", "mu1", "mu2", "mu3", "mu5", "mu7"))
    if variant == "steps":
        m4, m6 = mu.get("mu4", m3), mu.get("mu6", m5)
        return [m0, m1,                                   # step 1: u, v
                0.0, m2, m3, -m2, -m3,                    # step 2: a commutator (first void)
                0.0, m4, m5, -m4, -m5 + m6, m7, -m6, -m7,  # step 3: commutator of commutators
                m5, m4, -m5, -m4 + m7, m6, -m7, -m6]
    if variant == "1-A":
        return [m0 + m3, m1 + m5, -m3 + m7, -m5, -m7, m5, m3, -m5, -m3 + m7, m5, -m7, -m5]
    return [m0, m2, m3, -m2 + m5, -m3 + m7, -m5, -m7, m5, m3, -m5, -m3 + m7, m5, -m7, -m5]


def _z_of(k, x):
    return np.asarray(x, float)[[k.STATE.index(name) for name in k.Z_STATE]]


def _elevation_path_ok(v0, lambdas, T):
    """The elevation stays inside the chart: it moves monotonically within each interval,
    so checking the interval ends suffices."""
    v = v0
    for i, lam in enumerate(lambdas):
        if i % 2 == 1:
            v += lam * T
            if abs(v) >= ELEVATION_LIMIT:
                return False
    return True


def _pole_problem(v0, lambdas, T, margin=POLE_MARGIN):
    """None if every w_1 interval runs at |cos v| >= margin, else a message. The w_2
    intervals may roll over the pole (along a meridian: smooth physically; the continued
    chart v ↦ π − v, u ↦ u + π, ψ ↦ ψ + π carries on, docs/theory.md §7.4)."""
    v = v0
    for i, lam in enumerate(lambdas):
        if i % 2 == 1:
            v += lam * T
        elif lam != 0 and abs(np.cos(v)) < margin:
            return (f"interval {i} moves w_1 = {lam:.6g} at the chart's pole (v = {v:.6g}, "
                    f"|cos v| = {abs(np.cos(v)):.2e} < {margin:g}): the contact would spin on the pole")
    return None


def _crossings(v0, lambdas, T):
    """How many times the elevation passes a pole (v = ±π/2 + 2πn) over the plan."""
    v, count = v0, 0
    for i, lam in enumerate(lambdas):
        if i % 2 == 1:
            a, b = sorted((v, v + lam * T))
            count += int(np.floor((b - np.pi / 2) / np.pi) - np.floor((a - np.pi / 2) / np.pi))
            v += lam * T
    return count


def _affine(variant, base):
    """λ = l0 + b5 μ5 + b7 μ7 (each λ_k uses μ5 or μ7, never both: μ5 only in w_2
    intervals, μ7 only in w_1 ones), so Σ|λ| = F(μ5) + G(μ7), both convex and piecewise linear."""
    l0 = np.array(sequence(variant, {**base, "mu5": 0.0, "mu7": 0.0}), float)
    b5 = np.array(sequence(variant, {**base, "mu5": 1.0, "mu7": 0.0}), float) - l0
    b7 = np.array(sequence(variant, {**base, "mu5": 0.0, "mu7": 1.0}), float) - l0
    assert not np.any(b5[0::2]) and not np.any(b7[1::2])
    return l0, b5, b7


def _abs_sum(a, b, mu):
    return np.sum(np.abs(a[:, None] + b[:, None] * np.atleast_1d(mu)[None, :]), axis=0)


def _sublevel(a, b, level):
    """[lo, hi] where Σ|a_k + b_k μ| <= level (convex, piecewise linear), or None."""
    used = b != 0
    if not np.any(used):
        return (-np.inf, np.inf) if np.sum(np.abs(a)) <= level else None
    knots = np.sort(-a[used] / b[used])
    values = _abs_sum(a, b, knots)
    best = int(np.argmin(values))
    if values[best] > level:
        return None
    slope = float(np.sum(np.abs(b)))  # beyond the outermost knots every term grows
    # f is linear between knots: on each monotone branch find the first knot above the
    # level and solve the linear piece before it (or the outer ray)
    above = np.flatnonzero(values[best:] > level)
    if len(above):
        j = best + int(above[0])
        hi = knots[j - 1] + (level - values[j - 1]) * (knots[j] - knots[j - 1]) / (values[j] - values[j - 1])
    else:
        hi = knots[-1] + (level - values[-1]) / slope
    above = np.flatnonzero(values[:best + 1] > level)
    if len(above):
        j = int(above[-1])
        lo = knots[j + 1] - (level - values[j + 1]) * (knots[j + 1] - knots[j]) / (values[j] - values[j + 1])
    else:
        lo = knots[0] - (level - values[0]) / slope
    return float(lo), float(hi)


def _newton(residual, P, cell, iterations=12, converged=1e-13):
    """Newton's method on the (x, y) residual for N starts P (N, 2) at once: the residual
    and its forward-difference Jacobian in one batched call of 3 plans per active start;
    steps limited to 4 lattice cells ``cell``. A start leaves the batch once converged
    (max |R| <= ``converged``, near the rounding floor and far below ROOT_TOL) or when its
    step vanishes. Returns (P, max |R| per start)."""
    P = np.array(P, float)
    err = np.full(len(P), np.inf)
    active = np.arange(len(P))
    for _ in range(iterations):
        if not len(active):
            break
        Q, n = P[active], len(active)
        d = 1e-7 * (1 + np.abs(Q))
        both = residual(np.concatenate([Q, Q + d * [1, 0], Q + d * [0, 1]]))
        R = both[:n]
        J0, J1 = (both[n:2 * n] - R) / d[:, :1], (both[2 * n:] - R) / d[:, 1:]
        with np.errstate(all="ignore"):
            err[active] = np.max(np.abs(R), axis=1)
            det = J0[:, 0] * J1[:, 1] - J1[:, 0] * J0[:, 1]
            dP = -np.stack([J1[:, 1] * R[:, 0] - J1[:, 0] * R[:, 1],
                            -J0[:, 1] * R[:, 0] + J0[:, 0] * R[:, 1]], -1) / det[:, None]
        dP[~np.all(np.isfinite(dP), axis=1)] = 0.0
        size = np.max(np.abs(dP / cell), axis=1)
        dP *= np.minimum(1.0, 4.0 / np.maximum(size, 1e-300))[:, None]  # at most 4 cells a step
        done = (err[active] <= converged) | ~np.any(np.abs(dP) > 1e-15 * (1 + np.abs(Q)), axis=1)
        keep = active[~done]
        P[keep] = Q[~done] + dP[~done]
        active = keep
    if len(active):  # the last step's residual
        with np.errstate(all="ignore"):
            err[active] = np.max(np.abs(residual(P[active])), axis=1)
    return P, err


@dataclass
class _Search:
    """What the dense search did for one option (fixed μ2, μ4)."""

    roots: list          # (mu, lambdas, admissible problem or None)
    points: int          # residuals evaluated on the lattice
    region: dict         # evaluated bounding box in μ5, μ7
    bound: float         # every lattice point with Σ|λ| <= bound was evaluated
    polished: int        # Newton starts


def _dense_search(flows, x0, zf, variant, base, T, say=lambda m: None, step=GRID_STEP, cap=SEARCH_CAP,
                  first=FIRST_BOX, pole_margin=POLE_MARGIN):
    """Every root of the (x, y) equations in (μ5, μ7) that can beat the best admissible one:
    the residual on a lattice (spacing ``step`` in μT) over the region where Σ|λ| <= the
    best so far (first the box ``first``; all of ``cap`` while nothing is found),
    candidates at its local minima, Newton-polished and deduplicated."""
    l0, b5, b7 = _affine(variant, base)
    h5, h7 = step[0] / T, step[1] / T
    n5, n7 = int(round(cap[0] / step[0])), int(round(cap[1] / step[1]))
    m5 = np.arange(-n5, n5 + 1) * h5
    m7 = np.arange(-n7, n7 + 1) * h7
    F = _abs_sum(np.where(b7 == 0, l0, 0) * (b7 == 0), b5, m5)  # includes the constant intervals
    G = _abs_sum(np.where(b7 != 0, l0, 0), b7, m7)
    r = np.full((len(m5), len(m7)), np.nan)
    tried = np.zeros(r.shape, bool)
    seen = np.zeros(r.shape, bool)
    target = zf[3:5]
    roots, best = [], np.inf
    box = (first[0] / T, first[1] / T)
    slack = np.sum(np.abs(b5)) * h5 + np.sum(np.abs(b7)) * h7  # one lattice cell
    points = polished = 0

    def residual(P):
        """(x, y) residuals of the plans P (N, 2); plans with the same μ5 share their w_2
        quadratures (μ5 only enters the w_2 intervals, μ7 only the w_1 ones)."""
        u5, rows = np.unique(P[:, 0], return_inverse=True)
        lam = [l0[q] + b7[q] * P[:, 1] if q % 2 == 0 else l0[q] + b5[q] * u5 for q in range(len(l0))]
        return flows.run_batch(x0, lam, T, rows=rows)[:, flows.index[3:5]] - target

    while True:
        want = (np.abs(m5)[:, None] <= box[0] + 1e-12) & (np.abs(m7)[None, :] <= box[1] + 1e-12)
        want &= (F[:, None] + G[None, :]) <= best + slack
        new = want & ~seen
        if not np.any(new):
            break
        for chunk in np.array_split(np.flatnonzero(np.any(new, axis=1)), max(1, int(new.sum()) // 40000 + 1)):
            i, j = np.nonzero(new[chunk])
            i = chunk[i]
            rows, inverse = np.unique(i, return_inverse=True)
            lam = [l0[q] + b7[q] * m7[j] if q % 2 == 0 else l0[q] + b5[q] * m5[rows] for q in range(len(l0))]
            z = flows.run_batch(x0, lam, T, rows=inverse)
            with np.errstate(all="ignore"):
                r[i, j] = np.hypot(*(z[:, flows.index[3:5]] - target).T)
            seen[i, j] = True
            points += len(i)
        say(f"dense search (variant {variant}): {points} lattice points, {len(roots)} root(s)")
        # candidates: local minima of |r| that a root could sit next to, looked for in the
        # bounding box of the evaluated points (outside it r is NaN: never a candidate, and
        # a neighbour that counts as +inf, like the padding)
        i0, i1 = (int(q) for q in np.flatnonzero(np.any(seen, axis=1))[[0, -1]])
        j0, j1 = (int(q) for q in np.flatnonzero(np.any(seen, axis=0))[[0, -1]])
        box_r = r[i0:i1 + 1, j0:j1 + 1]
        padded = np.pad(np.where(np.isfinite(box_r), box_r, np.inf), 1, constant_values=np.inf)
        neigh = np.stack([padded[1 + a:padded.shape[0] - 1 + a, 1 + b:padded.shape[1] - 1 + b]
                          for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b])
        finite_neigh = np.where(np.isfinite(neigh), neigh, -np.inf)
        cand = (np.isfinite(box_r) & (box_r <= neigh.min(axis=0)) & (box_r <= (finite_neigh.max(axis=0) - box_r))
                & ~tried[i0:i1 + 1, j0:j1 + 1])
        cand &= (F[i0:i1 + 1, None] + G[None, j0:j1 + 1]) <= best + slack
        ci, cj = np.nonzero(cand)
        ci, cj = ci + i0, cj + j0
        tried[ci, cj] = True
        polished += len(ci)
        if len(ci):
            P, err = _newton(residual, np.stack([m5[ci], m7[cj]], -1), np.array([h5, h7]))
            for q in np.flatnonzero(err <= ROOT_TOL):
                mu = {**base, "mu5": float(P[q, 0]), "mu7": float(P[q, 1])}
                if any(abs(mu["mu5"] - o["mu5"]) < 1e-7 and abs(mu["mu7"] - o["mu7"]) < 1e-7 for o, _, _ in roots):
                    continue
                lam = sequence(variant, mu)
                problem = _pole_problem(flows.z(x0)[1], lam, T, pole_margin)
                roots.append((mu, lam, problem))
                if problem is None:
                    best = min(best, float(np.sum(np.abs(lam))))
        if np.isfinite(best):
            a5 = _sublevel(np.where(b7 == 0, l0, 0), b5, best + slack - G.min())
            a7 = _sublevel(np.where(b7 != 0, l0, 0), b7, best + slack - F.min())
            box = (min(max(abs(a5[0]), abs(a5[1])), cap[0] / T), min(max(abs(a7[0]), abs(a7[1])), cap[1] / T))
        else:
            box = (min(2 * box[0], cap[0] / T), min(2 * box[1], cap[1] / T))
    i, j = np.nonzero(seen)
    region = {"mu5": [float(m5[i].min()), float(m5[i].max())], "mu7": [float(m7[j].min()), float(m7[j].max())]} \
        if len(i) else {}
    return _Search(roots, points, region, best, polished)


# Starts for (μ5 T, μ7 T): μ5 moves the elevation, which must stay inside (−π/2, π/2);
# μ7 rolls along the azimuth and may need many turns for a small body.
MU5_STARTS = tuple(np.linspace(-2.5, 2.5, 11))
MU7_STARTS = (-40.0, -20.0, -10.0, -3.0, -1.0, 0.0, 1.0, 3.0, 10.0, 20.0, 40.0)


def plan_triangular(k, x0, xf, T=1.0, p=None, variant="auto", mu5_starts=MU5_STARTS,
                    mu7_starts=MU7_STARTS, mu2_choices=(0.5, -0.5, 1.0, -1.0),
                    mu4_choices=(1.0, -1.0, 3.0, -3.0), simulate=True, progress=None, search="dense",
                    pole_margin=POLE_MARGIN) -> TriangularPlan:
    """Plan from ``x0`` to ``xf`` (both in the module's STATE order).

    ``variant``: ``"auto"`` (1-A when v_f ≠ v_0, else 1-B), ``"1-A"``, ``"1-B"`` or
    ``"steps"`` (the paper's steps 1–3 in 22 intervals, μ2 = −μ1 when v_f ≠ v_0). The
    (μ5, μ7) equations are solved by Levenberg–Marquardt from every start of
    ``mu5_starts`` × ``mu7_starts`` (scaled by 1/T); where μ2 is free (1-B, or steps with
    v_f = v_0) each of ``mu2_choices`` (scaled by 1/T) is tried. The compact variants tie
    step 3's amplitude μ4 to step 2's μ3, which can leave (x_f, y_f) out of reach when μ3 is
    small; ``steps`` then also tries μ4 from ``mu4_choices`` (scaled by 1/T), and ``auto``
    falls back to it when the compact variant finds no root.
    """
    if variant == "auto":
        moves = abs(_z_of(k, xf)[1] - _z_of(k, x0)[1]) > 1e-12
        try:
            return plan_triangular(k, x0, xf, T, p, "1-A" if moves else "1-B", mu5_starts, mu7_starts,
                                   mu2_choices, mu4_choices, simulate, progress, search, pole_margin)
        except PlanningError as compact_failure:
            try:
                if progress:
                    progress(f"no root with variant {'1-A' if moves else '1-B'}; trying steps 1–3")
                return plan_triangular(k, x0, xf, T, p, "steps", mu5_starts, mu7_starts,
                                       mu2_choices, mu4_choices, simulate, progress, search, pole_margin)
            except PlanningError as err:
                raise PlanningError(f"{compact_failure}; and with steps 1–3: {err}") from None
    say = progress or (lambda message: None)
    began = time.perf_counter()
    flows = Flows(k, p)
    x0, xf = np.asarray(x0, float), np.asarray(xf, float)
    k.check_domain(x0, p, "plan start")
    k.check_domain(xf, p, "plan goal")
    z0, zf = flows.z(x0), flows.z(xf)
    moves_v = abs(zf[1] - z0[1]) > 1e-12
    if search not in ("dense", "grid-lm"):
        raise PlanningError(f"unknown search {search!r}; expected dense or grid-lm")
    if variant not in ("1-A", "1-B", "steps"):
        raise PlanningError(f"unknown variant {variant!r}; expected auto, 1-A, 1-B or steps")
    if variant == "1-A" and not moves_v:
        raise PlanningError("Remark 1-A needs v_f ≠ v_0 (its ψ commutator runs between v_0 and v_f); use 1-B")
    if variant == "1-B" and moves_v:
        raise PlanningError("Remark 1-B is for v_f = v_0; use 1-A or steps")
    mu0 = (zf[0] - z0[0]) / T
    mu1 = (zf[1] - z0[1]) / T
    iv = flows.index[1]

    def sigma_at(v):
        probe = x0.copy()
        probe[iv] = v
        return flows.sigma(probe)

    psi2 = z0[2] + sigma_at(z0[1]) * mu0 * T  # after step 1's u-move at v_0
    choices = [-mu1] if moves_v else [c / T for c in mu2_choices]
    starts = [(a / T, b / T) for a in mu5_starts for b in mu7_starts]
    roots = []
    searches, refused = [], []
    options = [(mu2, None) for mu2 in choices]
    if variant == "steps":
        options += [(mu2, c / T) for mu2 in choices for c in mu4_choices]
    report_every = max(1, len(starts) // 10)
    for option, (mu2, mu4) in enumerate(options, 1):
        # Step 2's commutator runs at v_f and v_f + μ2 T (1-A: v_f and v_0).
        gap = sigma_at(zf[1] + mu2 * T) - sigma_at(zf[1])
        if abs(gap) < 1e-9:
            continue
        base = {"mu0": mu0, "mu1": mu1, "mu2": mu2, "mu3": (zf[2] - psi2) / (T * gap)}
        if mu4 is not None:
            base["mu4"] = mu4

        if search == "dense":
            found = _dense_search(flows, x0, zf, variant, base, T, say, pole_margin=pole_margin)
            searches.append({"mu2": float(mu2), **({"mu4": float(mu4)} if mu4 is not None else {}),
                             "region": found.region, "bound": found.bound, "points": found.points,
                             "newton_starts": found.polished,
                             "roots": [{"mu5": m["mu5"], "mu7": m["mu7"], "total_input": float(np.sum(np.abs(l))),
                                        **({"refused": why} if why else {})} for m, l, why in found.roots]})
            roots += [(m, l) for m, l, why in found.roots if why is None]
            refused += [why for m, l, why in found.roots if why]
            continue

        def residual(m, base=base):
            z = flows.z(flows.run(x0.copy(), sequence(variant, {**base, "mu5": m[0], "mu7": m[1]}), T))
            return z[3:5] - zf[3:5]

        for count, start in enumerate(starts, 1):
            if count % report_every == 0 or count == len(starts):
                say(f"root search (variant {variant}"
                    + (f", option {option} of {len(options)}" if len(options) > 1 else "")
                    + f"): start {count} of {len(starts)}, {len(roots)} root(s) so far")
            with np.errstate(all="ignore"):
                fit = least_squares(residual, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
            if not np.all(np.isfinite(fit.fun)) or np.max(np.abs(fit.fun)) > ROOT_TOL:
                continue
            mu = {**base, "mu5": float(fit.x[0]), "mu7": float(fit.x[1])}
            lam = sequence(variant, mu)
            if not _elevation_path_ok(z0[1], lam, T):
                continue
            if any(np.allclose([mu["mu2"], mu.get("mu4", mu["mu3"]), mu["mu5"], mu["mu7"]],
                               [r["mu2"], r.get("mu4", r["mu3"]), r["mu5"], r["mu7"]], atol=1e-7)
                   for r, _ in roots):
                continue
            roots.append((mu, lam))
    if not roots:
        if search == "dense":
            extra = f"; {len(refused)} root(s) refused, e.g. {refused[0]}" if refused else ""
            raise PlanningError(f"no admissible root of the (x, y) equations in the searched region "
                                f"(variant {variant}, |μ5 T| <= {SEARCH_CAP[0]:.4g}, |μ7 T| <= {SEARCH_CAP[1]:.4g}, "
                                f"lattice {GRID_STEP}){extra}")
        raise PlanningError(f"no admissible root of the (x, y) equations from {len(starts)} starts "
                            f"(variant {variant})")
    mu, lam = min(roots, key=lambda item: float(np.sum(np.abs(item[1]))))
    full = dict(mu)
    full.setdefault("mu4", mu["mu3"])
    full["mu6"] = mu["mu5"]
    plan = TriangularPlan("triangular", variant, T, [float(v) for v in lam],
                          dict(sorted(full.items(), key=lambda kv: int(kv[0][2:]))), len(roots))
    plan.search = ({"method": "dense", "grid_step_muT": list(GRID_STEP), "cap_muT": list(SEARCH_CAP),
                    "pole_margin": pole_margin, "options": searches} if search == "dense"
                   else {"method": "grid-lm", "starts": len(starts)})
    plan.crossings = _crossings(z0[1], lam, T)
    plan.planning_time = time.perf_counter() - began
    if simulate:
        say(f"simulating the plan ({len(lam)} intervals)")
        t, xs = simulate_plan(k, x0, plan, p)
        plan.trajectory = (t, xs)
        final = xs[-1].copy()
        for name in k.Z_STATE[0:3:2]:  # u and ψ: the representative nearest the goal
            j = k.STATE.index(name)
            final[j] = xf[j] + (final[j] - xf[j] + np.pi) % (2 * np.pi) - np.pi
        plan.final_state = list(final)
        plan.final_error = chart_error(k, xs[-1], xf)
    return plan


def _pole_condition(k):
    for c, text in enumerate(getattr(k, "DOMAIN_CONDITIONS", ())):
        if "pole" in text:
            return c
    return None


def to_physical_chart(k, x):
    """The state in the physical chart: elevation v folded into [−π/2, π/2]; past a pole
    (the continued chart, v ↦ π − v) the point is (u + π, π − v) and the contact angle
    ψ + π (docs/theory.md §7.4). Azimuth and ψ are wrapped into (−π, π]."""
    x = np.array(x, float)
    iu, iv, ip = (k.STATE.index(name) for name in k.Z_STATE[:3])
    v = (x[..., iv] + np.pi) % (2 * np.pi) - np.pi
    over = np.abs(v) > np.pi / 2
    x[..., iv] = np.where(over, np.sign(v) * np.pi - v, v)
    x[..., iu] = x[..., iu] + np.where(over, np.pi, 0.0)
    x[..., ip] = x[..., ip] + np.where(over, np.pi, 0.0)
    for i in (iu, ip):
        x[..., i] = (x[..., i] + np.pi) % (2 * np.pi) - np.pi
    return x


def chart_error(k, x, xf):
    """Max-norm distance of two states with the angles u and ψ compared modulo 2π."""
    d = np.asarray(x, float) - np.asarray(xf, float)
    for name in k.Z_STATE[0:3:2]:
        i = k.STATE.index(name)
        d[..., i] = (d[..., i] + np.pi) % (2 * np.pi) - np.pi
    return float(np.max(np.abs(d)))


def simulate_plan(k, x0, plan, p=None, rtol=1e-12, atol=1e-13, samples=25, input_map=None):
    """Independent check: integrate the generated ODE ẋ = G(x) L(x) w interval by interval
    with :func:`gen.planners.simulate.simulate` (DOP853, tight tolerances, the singular-set
    events; the generated ``input_map`` as the feedback law — or ``input_map(x) -> (m, 2)``,
    another model's, to execute on ``k`` a plan made on an estimate), in the physical chart. A w_2
    interval that rolls over the pole is integrated in the continued chart with the pole
    condition unwatched (w_1 = 0 there, the w_2 column of L is regular) and folded back at
    its end. Returns ``(t, x)`` sampled along the plan, in the physical chart."""
    from .simulate import simulate

    pole = _pole_condition(k)
    iv = k.STATE.index(k.Z_STATE[1])
    ts, xs = [0.0], [np.asarray(x0, float)]
    x, t0 = np.asarray(x0, float), 0.0
    v_plan = float(x[iv])  # the planner's (continued) elevation
    for i, lam in enumerate(plan.lambdas):
        side = 1.0 if np.cos(v_plan) > 0 else -1.0  # the physical chart runs v backwards past a pole
        w = np.array([lam, 0.0]) if i % 2 == 0 else np.array([0.0, side * lam])
        skip = ()
        if i % 2 == 1:
            crossing = _crossings(v_plan, [0.0, lam], plan.T) > 0
            v_plan += lam * plan.T
            skip = (pole,) if crossing and pole is not None else ()
        traj = simulate(k, x, [(plan.T, w)], p, rtol=rtol, atol=atol, feedback=input_map or "input_map",
                        skip_conditions=skip, watch_minima=False)
        pick = np.linspace(0, len(traj.t) - 1, min(samples, len(traj.t))).astype(int)[1:]
        ts += list(t0 + traj.t[pick])
        xs += list(to_physical_chart(k, traj.x[pick]) if skip else traj.x[pick])
        x, t0 = to_physical_chart(k, traj.final) if skip else traj.final, t0 + plan.T
        xs[-1] = x
    return np.array(ts), np.array(xs)
