"""Run-time planners for generated nonholonomic systems (numpy/scipy and the generated kernels only).

- :mod:`gen.planners.plan`: :class:`Plan`, the one result type of every planner, and the
  ``plan.json`` schema (``nhgen.plan/1``).
- :mod:`gen.planners.registry`: :data:`PLANNERS` (name → ``applies(kernels)``,
  ``plan(kernels, x0, xf, options)``), which ``nhgen plan`` / ``nhgen regrasp`` dispatch on.
- :mod:`gen.planners.simulate`: :func:`simulate` piecewise-constant or callable controls on
  ``k.rhs`` with exact breaks, stopping with :class:`PlannerSingularity` at the singular set.
- :mod:`gen.planners.motions`: Lie bracket motions (Goodwine n.d.-a, eq. (11)) for P. Hall trees.
- :mod:`gen.planners.ls`: Lafferriere–Sussmann steering :func:`steer_ls`.
- :mod:`gen.planners.triangular`, :mod:`gen.planners.skip`: the triangular-form planner, SKIP.

Nothing here imports sympy (nor ``gen.lie``, whose package imports it): the P. Hall trees
are parsed from the generated ``HALL_BASIS`` labels, and ``--from``/``--to`` states are read
by a small numeric evaluator (:mod:`gen.planners.states`); ``tests/test_planners_no_sympy.py``
checks it.
"""

# Imported on first use (PEP 562): building the command line needs only the registry, and
# importing scipy.integrate on every `nhgen` start cost ~0.45 s of CPU.
_WHERE = {
    "LSPass": "ls", "LSResult": "ls", "flows_coordinates": "ls", "hall_structure": "ls",
    "nominal_coordinates": "ls", "phall_coordinates": "ls", "realize_coordinates": "ls", "steer_ls": "ls",
    "bracket_flows": "motions", "bracket_motion": "motions", "flows_to_segments": "motions",
    "hall_trees": "motions", "inverse_flows": "motions", "merge_flows": "motions", "parse_tree": "motions",
    "tree_degree": "motions", "tree_label": "motions",
    "Plan": "plan", "PLANNERS": "registry",
}


# simulate is imported now (it needs no scipy until it integrates): the package attribute
# `simulate` must be the function, and importing the submodule would otherwise rebind it.
from .simulate import PlannerSingularity, Trajectory, normalize_controls, simulate  # noqa: E402


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "PlannerSingularity", "Trajectory", "simulate", "normalize_controls",
    "parse_tree", "tree_label", "tree_degree", "hall_trees", "bracket_flows", "inverse_flows",
    "merge_flows", "flows_to_segments", "bracket_motion",
    "LSPass", "LSResult", "steer_ls", "nominal_coordinates", "realize_coordinates",
    "phall_coordinates", "flows_coordinates", "hall_structure", "Plan", "PLANNERS",
]
