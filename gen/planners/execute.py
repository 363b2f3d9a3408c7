"""Execute a plan made on one model on another, and replan until the goal is reached.

The closed loop of Bicchi et al. (1995), §4, with an estimated object (``nhgen reconstruct``):

    from gen.planners.execute import close_loop
    rounds = close_loop(lambda x: PLANNERS["triangular"].plan(est, x, xf, options),
                        true_kernels, est, x0, xf, tol=1e-6)
    rounds[-1].error                         # goal error on the true object

How a plan is executed on the true object (the only model a real gripper "runs"):

* **triangular** plans are written in the feedback inputs ``w = (u̇, v̇)``: the controller
  holds each interval's ``w`` and applies the finger's relative angular velocity
  ``ω = L̂(x) w`` computed, from the *measured* contact state ``x``, with the estimate's
  ``input_map`` ``L̂`` (the plan is ``w``; ``L̂`` is how the estimate turns it into motor
  commands). The true object then moves by ``ẋ = G(x) L̂(x) w`` — integrated by
  :func:`gen.planners.triangular.simulate_plan` with the true kernels, the same pole handling.
* **ls** plans are open-loop inputs in ``INPUTS`` order: simulated on the true kernels as they are.

Each round plans on the estimate from the state the previous round reached on the true object
(the state is measured; only the model is wrong), so the miss of round j + 1 is about the
model error times the (already small) distance left: the error shrinks geometrically while
the estimate is good enough.

Nothing here imports sympy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .simulate import simulate
from .triangular import chart_error, simulate_plan

__all__ = ["Round", "close_loop", "execute", "nearest_goal", "state_error"]


@dataclass
class Round:
    """One plan-and-execute round.

    Attributes:
        start: (n,) state the round planned from (measured on the true object).
        plan: the :class:`gen.planners.plan.Plan` made on the estimate.
        reached: (n,) state the true object reached executing it.
        error: goal error of ``reached`` (:func:`state_error`).
        t, x: the executed trajectory, (N,) and (N, n).
    """

    start: np.ndarray
    plan: object
    reached: np.ndarray
    error: float
    t: np.ndarray
    x: np.ndarray

    def as_json(self) -> dict:
        return {"from": [float(v) for v in self.start], "durations": [float(d) for d in self.plan.durations],
                "inputs": [[float(v) for v in u] for u in self.plan.inputs],
                "planned_error": None if self.plan.final_error is None else float(self.plan.final_error),
                "reached": [float(v) for v in self.reached], "error": float(self.error)}


def state_error(k, x, xf) -> float:
    """Max-norm distance of two states; for a triangular module the angles u and ψ modulo 2π."""
    if getattr(k, "Z_STATE", None):
        return chart_error(k, x, xf)
    return float(np.max(np.abs(np.asarray(x, float) - np.asarray(xf, float))))


def nearest_goal(k, x, xf) -> np.ndarray:
    """``xf`` with the angles u and ψ of a triangular module shifted by multiples of 2π to
    lie within π of ``x``'s: the same physical goal, the shortest way for a local planner."""
    goal = np.array(xf, float)
    names = getattr(k, "Z_STATE", None)
    if names:
        for name in names[0:3:2]:
            i = k.STATE.index(name)
            goal[i] = x[i] + (goal[i] - x[i] + np.pi) % (2 * np.pi) - np.pi
    return goal


def _same_system(true_k, est_k):
    for what in ("STATE", "INPUTS"):
        a, b = tuple(getattr(true_k, what)), tuple(getattr(est_k, what))
        if a != b:
            raise ValueError(f"the plan's model and the executing model differ in {what}: {b} vs {a}")


def execute(plan, true_k, est_k, x0, p_true=None, p_est=None):
    """Run ``plan`` (made on ``est_k``) on ``true_k`` from ``x0``; returns ``(t, x)``, x (N, n),
    x[-1] the state reached (triangular: in the physical chart)."""
    _same_system(true_k, est_k)
    x0 = np.asarray(x0, float)
    if plan.method == "triangular":
        L_est = lambda y: est_k.input_map(y, p_est, check=False)  # noqa: E731  the estimate's motor map
        return simulate_plan(true_k, x0, plan.raw, p_true, input_map=L_est)
    if plan.method == "ls":
        traj = simulate(true_k, x0, list(zip(plan.durations, plan.inputs)), p_true)
        return traj.t, traj.x
    raise ValueError(f"executing a {plan.method!r} plan on another model is not supported (triangular, ls)")


def close_loop(plan_from: Callable, true_k, est_k, x0, xf, tol: float = 1e-6, max_rounds: int = 8,
               p_true=None, p_est=None, say=None) -> tuple[list, bool]:
    """Plan on the estimate, execute on the truth, replan from the reached state.

    Arguments:
        plan_from: ``x -> Plan``, a plan on ``est_k`` from state x to the goal.
        true_k, est_k: kernel modules of the true object and of the estimate (same STATE, INPUTS).
        x0, xf: (n,) start and goal.
        tol: stop when the true object's goal error is below this.
        max_rounds: at most this many plans.
        say: optional progress callback (one line a round).

    Returns:
        ``(rounds, converged)``: every :class:`Round`, and whether the last error is < tol.
        The loop also stops (not converged) when a round does not halve the error: the
        estimate is then too poor for replanning to help.
    """
    x = np.asarray(x0, float)
    rounds = []
    for j in range(max_rounds):
        plan = plan_from(x)
        t, xs = execute(plan, true_k, est_k, x, p_true, p_est)
        reached = np.asarray(xs[-1], float)
        error = state_error(true_k, reached, xf)
        rounds.append(Round(x, plan, reached, error, np.asarray(t), np.asarray(xs)))
        if say:
            say(f"round {j + 1}: planned on the estimate (its own error {plan.final_error:.2e}), "
                f"executed on the true object: goal error {error:.3e}")
        if error < tol:
            return rounds, True
        if j and error > 0.5 * rounds[-2].error:
            break
        x = reached
    return rounds, False
