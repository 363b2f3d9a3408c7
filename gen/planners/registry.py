"""The planner registry: ``PLANNERS[name]`` with ``applies(kernels)`` and ``plan(kernels, x0, xf, options)``.

Each entry adapts one planner module to :class:`gen.planners.plan.Plan`; the planners'
own modules (``triangular``, ``ls``, ``skip``) keep their result types. ``nhgen plan``
takes its ``--method`` choices from :data:`PLANNERS` (entries of ``kind == "motion"``, in
order: ``auto`` tries them in that order) and ``nhgen regrasp`` uses ``PLANNERS["skip"]``.

``applies(kernels, spec_path=None)`` returns None when the planner can run on the loaded
numpy kernels, else why not in plain words (it reads the ``manifest.json`` beside the
kernels for the generator's reasons; ``spec_path`` only names the spec in advice).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from .plan import COMMON_KEYS, Plan


def kernel_manifest(kernels) -> dict:
    """The manifest.json beside a loaded generated module ({} when there is none)."""
    where = getattr(kernels, "__file__", None)
    path = Path(where).parent / "manifest.json" if where else None
    if path is None or not path.is_file():
        return {}
    return json.loads(path.read_text(encoding="utf-8"))


def _progress(options):
    return options.get("progress")


class TriangularPlanner:
    name = "triangular"
    kind = "motion"
    help = ("the planner of Bicchi, Prattichizzo & Sastry (1995) for a body of revolution on a plane")

    def applies(self, kernels, spec_path=None):
        if hasattr(kernels, "Z_STATE"):
            return None
        return (kernel_manifest(kernels).get("triangular_form") or {}).get("unavailable") or "no triangular form"

    def why(self, kernels) -> str:
        """Why ``auto`` picked this planner."""
        return f"triangular form in z = ({', '.join(kernels.Z_STATE)})"

    def plan(self, kernels, x0, xf, options) -> Plan:
        from .triangular import plan_triangular

        T = float(options.get("T", 1.0))
        began = time.perf_counter()
        result = plan_triangular(kernels, x0, xf, T=T, p=options.get("p"), variant=options.get("variant", "auto"),
                                 progress=_progress(options))
        total = time.perf_counter() - began
        lambdas = [float(v) for v in result.lambdas]
        data = result.as_json()
        for key in COMMON_KEYS:
            data.pop(key, None)
        lines = [f"triangular plan ({result.variant}), {len(lambdas)} intervals of T = {T:g}"]
        lines += [f"  {name} = {value:.10g}" for name, value in data["mu"].items()]
        lines.append(f"  distinct roots found: {data['roots_found']} (kept the least total input "
                     f"Σ|λ| = {data['total_input']:.6g})")
        return Plan("triangular", durations=[result.T] * len(lambdas),
                    inputs=[[lam, 0.0] if i % 2 == 0 else [0.0, lam] for i, lam in enumerate(lambdas)],
                    final_state=result.final_state, final_error=result.final_error,
                    planning_s=result.planning_time, simulation_s=max(total - result.planning_time, 0.0),
                    extra=data, summary_lines=lines, trajectory=result.trajectory, interval=result.T,
                    raw=result)


class LSPlanner:
    name = "ls"
    kind = "motion"
    help = "Lafferriere–Sussmann steering (needs lie: in the spec and a controllable system)"

    def applies(self, kernels, spec_path=None):
        if getattr(kernels, "BASIS", ()):
            return None
        spec = spec_path or "SPEC"
        lie = kernel_manifest(kernels).get("lie")
        if lie is None:
            return "it needs an extended system and the spec has no lie: section (add lie: {depth: N})"
        if not lie.get("controllable"):
            rank = (lie.get("growth_vector") or [0])[-1]
            return (f"the system is not controllable: the brackets up to degree {lie.get('depth')} span rank "
                    f"{rank} of {len(kernels.STATE)}, so there is no extended system "
                    f"(see `nhgen analyze {spec}`)")
        return (f"no extended system was emitted: the spec's lie.basis does not span the tangent space "
                f"(see `nhgen analyze {spec}`)")

    def why(self, kernels) -> str:
        return f"no triangular form: {PLANNERS['triangular'].applies(kernels)}"

    def plan(self, kernels, x0, xf, options) -> Plan:
        from .ls import plan_json, steer_ls
        import numpy as np

        result = steer_ls(kernels, x0, xf, p=options.get("p"), T=float(options.get("T", 1.0)),
                          progress=_progress(options))
        data = plan_json(result, kernels.HALL_BASIS)
        for key in COMMON_KEYS:
            data.pop(key, None)
        lines = [f"LS plan, {len(data['lambdas'])} piecewise-constant segments, total time "
                 f"{data['T']:.4g}, {data['iterations']} passes over {data['waypoints']} waypoint(s)"]
        lines += [f"  {name} = {value:.10g}" for name, value in data["mu"].items()]
        trajectory = ((result.trajectory.t, result.trajectory.x) if result.trajectory is not None
                      else (np.array([0.0]), np.atleast_2d(np.asarray(x0, float))))
        return Plan("ls", durations=[float(d) for d, _ in result.controls], inputs=data["lambdas"], final_state=result.final,
                    final_error=result.error, planning_s=float(result.wall_time), simulation_s=None,
                    extra=data, summary_lines=lines, trajectory=trajectory, raw=result)


class SkipPlanner:
    """SKIP (Sintov & Shapiro 2014) for ``regrasp:`` specs: ``x0``/``xf`` are the box's lower
    and upper corners; options: ``p`` (parameters), ``cost``, ``seed``, ``box`` (for the
    json), and :class:`gen.planners.skip.SkipOptions` overrides under ``overrides``."""

    name = "skip"
    kind = "regrasp"
    help = "SKIP sampling and descent over a regrasp spec's box"

    def applies(self, kernels, spec_path=None):
        return None if hasattr(kernels, "psi") and hasattr(kernels, "SIGMA") else "not a regrasp module (no psi)"

    def plan(self, kernels, x0, xf, options) -> Plan:
        from .skip import skip
        import numpy as np

        p = options["p"]
        cost, seed = options.get("cost", "time"), options.get("seed", 0)
        began = time.perf_counter()
        result = skip(kernels, np.asarray(x0, float), np.asarray(xf, float), p, cost=cost, seed=seed,
                      progress=_progress(options), **options.get("overrides", {}))
        if not result.success:
            raise PlanFailed(result.message)
        planning = time.perf_counter() - began
        sigma = result.sigma
        names = list(kernels.SIGMA)
        t_r, t_f = float(sigma[names.index("t_r")]), float(sigma[names.index("t_f")])
        t_s = float(sigma[names.index("t_s")]) if "t_s" in names else 0.0
        data = {"seed": seed, "cost_kind": cost, "cost": float(result.cost),
                "sigma": {name: float(v) for name, v in zip(names, sigma)},
                "t_r": t_r, "t_f": t_f, "t_g": t_r + t_f, "t_s": t_s, "t_rest": t_r + t_f + t_s,
                "n_samples": result.n_samples, "n_feasible": result.n_feasible,
                "start_cost": float(result.start_cost), "iterations": result.iterations, "stop": result.stop,
                "smax": options.get("overrides", {}).get("smax", "certified"),
                "message": result.message,
                "box": {name: list(b) for name, b in zip(names, options.get("box", zip(x0, xf)))},
                "params": dict(zip(kernels.PARAMS, np.asarray(p, float).tolist()))}
        lines = [f"regrasp plan (SKIP, seed {seed}, cost {cost})", "  sigma* ="]
        lines += [f"    {name:>5} = {value:.10g}" for name, value in data["sigma"].items()]
        lines.append(f"  t_r = {t_r:.6g} s, t_g = {t_r + t_f:.6g} s, at rest at {t_r + t_f + t_s:.6g} s, "
                     f"cost ({cost}) = {result.cost:.6g}")
        lines.append(f"  N = {result.n_samples} samples, {result.n_feasible} feasible; {result.message}")
        smax = options.get("overrides", {}).get("smax", "certified")
        lines.append(f"  S_max: {smax}; {result.stats.get('mean_steps', 0.0):.1f} adaptive steps per sample "
                     f"(at most {result.stats.get('max_steps', 0)})")
        durations = [t_r, t_f] + ([t_s] if "t_s" in names else [])  # release, flight, stop
        return Plan("skip", durations=durations, inputs=[[] for _ in durations], planning_s=planning,
                    simulation_s=None, extra=data, summary_lines=lines, raw=result)


class PlanFailed(RuntimeError):
    """A planner ran and found no plan (the message says why)."""


PLANNERS = {planner.name: planner for planner in (TriangularPlanner(), LSPlanner(), SkipPlanner())}


def motion_planners() -> dict:
    """The planners ``nhgen plan --method`` offers, in the order ``auto`` tries them."""
    return {name: planner for name, planner in PLANNERS.items() if planner.kind == "motion"}


def problems(kernels, spec_path=None) -> dict:
    """{name: why the planner does not apply, or None} for every motion planner."""
    return {name: planner.applies(kernels, spec_path) for name, planner in motion_planners().items()}


def choose(method, kernels, spec_name, spec_path=None):
    """``(name, why)`` of the planner to run, or ``(None, message)`` when it does not apply.

    ``method``: a motion planner's name or ``"auto"`` (the first that applies; ``why`` says why).
    """
    found = problems(kernels, spec_path)
    if method == "auto":
        for name, problem in found.items():
            if problem is None:
                return name, PLANNERS[name].why(kernels)
        reasons = "; ".join(f"{name}: {problem}" for name, problem in found.items())
        return None, f"no planner applies to {spec_name}: {reasons}"
    problem = found[method]
    if problem is None:
        return method, None
    others = [name for name, other in found.items() if name != method and other is None]
    advice = f"; use --method {others[0]}" if others else ""
    return None, f"the {method} planner does not apply to {spec_name}: {problem}{advice}"
