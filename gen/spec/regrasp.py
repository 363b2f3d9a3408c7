"""The ``regrasp:`` spec kind: a planar 3-R arm tossing a bar and catching it at a new grasp.

    name: planar3r_regrasp
    regrasp:
      arm: {links: [{length, mass, com, inertia, viscous}, ×3], gravity: 9.81}
      task: {q0, zeta, tau_max, q_min, q_max, qd_max, floor, tol_release, tol_catch,
             bar_mass, bar_length}         # every key optional (RegraspTask defaults)
      box: {q1_r: [lo, hi], …}             # one interval per σ entry (SIGMA_NAMES)
      cost: time | effort                  # optional, default time

Every number is a constant (``reader.constant``: numbers, pi, E); errors name file:line and
the key path. Everything here is plain data (:class:`RegraspTask` included); the kernels are
built from it by :func:`gen.pipeline.regrasp_kernel_module` with :func:`gen.regrasp.regrasp_module`;
``nhgen regrasp`` plans with SKIP over ``box``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from .base import SpecBase, parameter_values, read_common
from .objects import SHAPE_KEYS, SHAPES, GraspedObject

# σ of regrasp_motion with its default options (3 joints, quintic release, quartic
# interception, release orientation from the construction); tests/test_regrasp_cli.py checks
# it against the generated SIGMA.
SIGMA_NAMES = ("q1_r", "q2_r", "q1_g", "q2_g", "q3_g", "w1_4", "w1_5", "w2_4", "w2_5", "w3_4", "w3_5",
               "t_r", "t_f", "t_s")
COSTS = ("time", "effort")
LINK_KEYS = ("length", "mass", "com", "inertia", "viscous")
N_JOINTS = 3
_VECTORS = {"q0": N_JOINTS, "zeta": 3, "tau_max": N_JOINTS, "q_min": N_JOINTS, "q_max": N_JOINTS,
            "qd_max": N_JOINTS}
_POSITIVE = ("tau_max", "qd_max", "tol_release", "tol_catch", "clearance", "link_radius", "palm", "slip_max")


@dataclass(frozen=True)
class RegraspTask:
    """Numbers of a regrasp that become run-time parameters (``p``) of the generated kernels.

    ``q0``: initial joint configuration (at rest, bar grasped with ξ = 0). ``zeta``:
    ``(ζ_x, ζ_y, ζ_θ)``, the bar's pose in the end-effector frame at the catch. Limits:
    ``tau_max`` (|τ_i| ≤), ``q_min``/``q_max``, ``qd_max`` (|q̇_i| ≤), ``floor`` (both bar ends,
    and the hand during the interception, stay above ``y = floor``). ``tol_release``: allowed
    |sin| of the angle between the last link and the release velocity; ``tol_catch``:
    allowed ‖ξ(t_g) − ζ‖ (metres, radians, m/s, rad/s mixed: the plain Euclidean norm, the
    angle difference as ``2 sin(Δθ/2)``). ``object``: the tossed object
    (:class:`gen.spec.objects.GraspedObject`). Physical limits of the toss:
    ``clearance`` [m] kept between the object's bounding capsule and every link (capsules
    of radius ``link_radius`` [m]; the last link ends ``palm`` [m] behind the jaw centre) from
    the release to the catch; ``sep_margin`` [m/s²]: the least acceleration of the object
    away from the palm along the opening axis at the release; ``slip_max`` [m/s]: the largest
    relative speed of the jaws' contact points and the object's material at the catch.
    """

    q0: tuple = (-1.2, 1.6, 0.6)
    zeta: tuple = (0.0, 0.05, 0.0)
    tau_max: tuple = (40.0, 25.0, 8.0)
    q_min: tuple = (-2.6, 0.15, -2.6)
    q_max: tuple = (2.6, 2.6, 2.6)
    qd_max: tuple = (8.0, 10.0, 15.0)
    floor: float = -0.6
    tol_release: float = 0.02
    tol_catch: float = 1e-3
    object: GraspedObject = GraspedObject()
    clearance: float = 0.005
    link_radius: float = 0.015
    palm: float = 0.07
    sep_margin: float = 0.1
    slip_max: float = 0.02


@dataclass(frozen=True)
class RegraspProblem:
    """The ``regrasp:`` section. ``links``: per link ``(length, mass, com, inertia, viscous)``; ``gravity``; ``task``;
    ``box``: ``(lower, upper)`` tuples in :data:`SIGMA_NAMES` order; ``cost``."""

    links: tuple[tuple[float, ...], ...]
    gravity: float
    task: RegraspTask
    box: tuple[tuple[float, float], ...]
    cost: str
    line: int | None

    @property
    def lower(self) -> tuple[float, ...]:
        return tuple(lo for lo, _ in self.box)

    @property
    def upper(self) -> tuple[float, ...]:
        return tuple(hi for _, hi in self.box)


def _number(reader, value, path) -> float:
    return float(reader.constant(value, path))


def _positive(reader, value, path, what) -> float:
    x = _number(reader, value, path)
    if not x > 0:
        raise reader.error(path, f"{what} > 0", f"{x:g}")
    return x


@dataclass(frozen=True, kw_only=True)
class RegraspSpec(SpecBase):
    """A ``regrasp:`` spec: ``regrasp`` holds the arm, the task, the box and the cost."""

    kind = "regrasp"

    regrasp: RegraspProblem


def read_regrasp_spec(reader, data: dict, text: str) -> RegraspSpec:
    """A spec with ``regrasp: {arm, task, box, cost}`` (a toss and catch planned by SKIP)."""
    common = read_common(reader, data, ("regrasp",), (),
                         "a regrasp spec (object, fingers, system and lie are not used with regrasp)")
    problem = read_regrasp(reader, data["regrasp"])
    return RegraspSpec(**common, parameters=parameter_values(reader), source_text=text, regrasp=problem)


def read_regrasp(reader, value, path=("regrasp",)) -> RegraspProblem:
    body = reader.mapping(value, path, "a mapping with arm, task and box")
    reader.check_keys(body, path, ("arm", "box"), ("task", "object", "cost"), "regrasp")
    links, gravity = _read_arm(reader, body["arm"], path + ("arm",))
    task = _read_task(reader, body.get("task", {}), path + ("task",))
    if "object" in body:
        task = replace(task, object=_read_object(reader, body["object"], path + ("object",)))
    box = _read_box(reader, body["box"], path + ("box",))
    cost = reader.choice(body.get("cost", "time"), path + ("cost",), COSTS)
    return RegraspProblem(links, gravity, task, box, cost, reader.line(path))


def _read_arm(reader, value, path):
    arm = reader.mapping(value, path, "a mapping with links (and optionally gravity)")
    reader.check_keys(arm, path, ("links",), ("gravity",), "regrasp.arm")
    where = path + ("links",)
    items = reader.sequence(arm["links"], where, f"a list of {N_JOINTS} links (a planar 3-R arm)", N_JOINTS)
    links = []
    for i, item in enumerate(items):
        at = where + (i,)
        link = reader.mapping(item, at, "a link: {length, mass, com, inertia, viscous}")
        reader.check_keys(link, at, ("length", "mass", "com", "inertia"), ("viscous",), "a link")
        values = []
        for key in LINK_KEYS:
            if key == "viscous":
                x = _number(reader, link.get(key, 0), at + (key,))
                if x < 0:
                    raise reader.error(at + (key,), "a viscous friction coefficient >= 0", f"{x:g}")
            else:
                x = _positive(reader, link[key], at + (key,), f"a link {key}")
            values.append(x)
        links.append(tuple(values))
    gravity = _positive(reader, arm.get("gravity", 9.81), path + ("gravity",), "gravity")
    return tuple(links), gravity


def _read_task(reader, value, path) -> RegraspTask:
    task = reader.mapping(value, path, "a mapping of task values (RegraspTask fields)")
    names = tuple(f.name for f in fields(RegraspTask) if f.name != "object")
    reader.check_keys(task, path, (), names, "regrasp.task")
    values = {}
    for key, raw in task.items():
        at = path + (key,)
        if key in _VECTORS:
            n = _VECTORS[key]
            items = reader.sequence(raw, at, f"a list of {n} numbers", n)
            xs = tuple(_number(reader, x, at + (i,)) for i, x in enumerate(items))
            if key in _POSITIVE:
                for i, x in enumerate(xs):
                    if not x > 0:
                        raise reader.error(at + (i,), f"{key} > 0", f"{x:g}")
            values[key] = xs
        elif key in _POSITIVE:
            values[key] = _positive(reader, raw, at, key)
        else:
            values[key] = _number(reader, raw, at)
    result = RegraspTask(**values)
    for j, (lo, hi) in enumerate(zip(result.q_min, result.q_max)):
        if not lo < hi:
            raise reader.error(path + ("q_max" if "q_max" in task else "q_min",),
                               f"q_min < q_max for joint {j + 1}", f"[{lo:g}, {hi:g}]")
    return result


def _read_object(reader, value, path) -> GraspedObject:
    """``object: {shape, mass, …}``: a catalogue object (:mod:`gen.spec.objects`)."""
    body = reader.mapping(value, path, "a mapping {shape: bar|cylinder|box|sphere, mass, ...}")
    if "shape" not in body:
        raise reader.error(path, "a 'shape' key: one of " + ", ".join(SHAPES), "no shape")
    shape = reader.choice(body["shape"], path + ("shape",), SHAPES)
    keys = SHAPE_KEYS[shape]
    reader.check_keys(body, path, ("shape",) + keys, (), f"regrasp.object ({shape})")
    values = {}
    for key in keys:
        at = path + (key,)
        if key == "size":
            items = reader.sequence(body[key], at, "a list of 3 lengths [a (across the jaws), b (long axis), c]", 3)
            values[key] = tuple(_positive(reader, x, at + (i,), "a box side") for i, x in enumerate(items))
        else:
            values[key] = _positive(reader, body[key], at, f"an object {key}")
    return GraspedObject(shape=shape, **values)


def _read_box(reader, value, path):
    box = reader.mapping(value, path, "a mapping σ name → [lo, hi], one per σ entry: "
                         + ", ".join(SIGMA_NAMES))
    reader.check_keys(box, path, SIGMA_NAMES, (), "regrasp.box (one interval per σ entry)")
    out = []
    for name in SIGMA_NAMES:
        at = path + (name,)
        lo, hi = (_number(reader, x, at + (i,)) for i, x in enumerate(reader.sequence(box[name], at, "[lo, hi]", 2)))
        if not lo < hi:
            raise reader.error(at, "[lo, hi] with lo < hi", f"[{lo:g}, {hi:g}]")
        if name in ("t_r", "t_f") and not lo > 0:
            raise reader.error(at, f"a positive time interval ({name} > 0)", f"[{lo:g}, {hi:g}]")
        out.append((lo, hi))
    return tuple(out)
