"""The ``throw:`` spec kind: a planar arm throws a ball that rolls between two fingers of its hand.

    name: throw_ball
    parameters: {T_s: 0.3}                   # may be used in the joint expressions
    throw:
      arm:
        links: [0.55, 0.35]                  # link lengths [m]; joint 1 at the origin
        joints: ["expr(t)", "expr(t)"]       # joint angles q_i(t) [rad], expressions in t and parameters
        duration: 0.5                        # the arm motion is defined on [0, duration] [s]
      hand: {open: 0.2}                      # the holding finger lets go at t = open: the ball rolls
      ball: {mass: 0.05, radius: 0.03, start: 0.02}   # start: y' of the centre when the hand opens [m]
      fingers: {spacing: 0.02, length: 0.09}  # distance between the two contact points; finger length [m]
      gravity: 9.81                          # along -y of the arm plane [m/s^2]
      limits: {speed: 6.0, acceleration: 58.0}  # of the end effector (the hand origin) [m/s, m/s^2]
      target: {distance: 3.0, height: 1.0, radius: 0.1}  # a net in the plane x = distance [m]
      noise: {timing: 0.005, trials: 1000, seed: 0}       # defaults of `nhgen throw --trials ...`

Every number is a constant (numbers, pi, E); the joint expressions are expressions in ``t`` and
the declared parameters. Errors name file:line and the key path. The kernels are built from
this by :func:`gen.throw.build_module`; ``nhgen throw`` simulates the throw on them.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..symbols import symbol
from .base import SpecBase, constant_number, parameter_values, positive_number, read_common

TIME = "t"
MAX_LINKS = 4
# Parameters the builder adds to ``p`` after the spec's own (which may not take these names).
BALL_PARAMETERS = ("ball_mass", "ball_radius", "finger_spacing", "g")


def link_parameter(i: int) -> str:
    """The parameter name of link i's length (1-based), as :func:`gen.dynamics.planar_arm` names it."""
    return f"l{i}"


@dataclass(frozen=True)
class ThrowProblem:
    """The ``throw:`` section as plain data.

    ``links``: link lengths; ``joints``: q_i(t) as sympy expressions in ``t`` (symbol
    :data:`TIME`) and the spec's parameters; ``duration``, ``open``: times [s]; ``ball``:
    ``(mass, radius, start)``; ``fingers``: ``(spacing, length)``; ``gravity``; ``limits``:
    ``(speed, acceleration)``; ``target``: ``(distance, height, radius)``; ``noise``:
    ``(timing σ, trials, seed)``.
    """

    links: tuple[float, ...]
    joints: tuple[sympy.Expr, ...]
    duration: float
    open: float
    ball: tuple[float, float, float]
    fingers: tuple[float, float]
    gravity: float
    limits: tuple[float, float]
    target: tuple[float, float, float]
    noise: tuple[float, int, int]
    line: int | None


@dataclass(frozen=True, kw_only=True)
class ThrowSpec(SpecBase):
    """A ``throw:`` spec: ``throw`` holds the arm motion, the ball, the fingers and the target."""

    kind = "throw"

    throw: ThrowProblem


def read_throw_spec(reader, data: dict, text: str) -> ThrowSpec:
    """A spec with ``throw: {arm, hand, ball, fingers, gravity, limits, target, noise}``."""
    common = read_common(reader, data, ("throw",), (),
                         "a throw spec (object, fingers, system, regrasp and lie are not used with throw)")
    for name in reader.parameters:
        if name == TIME or name in BALL_PARAMETERS or _is_link_name(name):
            raise reader.error(("parameters", name),
                               f"a parameter name other than {TIME}, {', '.join(BALL_PARAMETERS)} and l1, l2, … "
                               "(the time and the numbers the throw kind adds to p)", repr(name))
    problem = read_throw(reader, data["throw"])
    return ThrowSpec(**common, parameters=parameter_values(reader), source_text=text, throw=problem)


def _is_link_name(name: str) -> bool:
    return name.startswith("l") and name[1:].isdigit()


def _section(reader, body, key, path, required, optional=()):
    at = path + (key,)
    value = reader.mapping(body[key] if key in body else {}, at, f"a mapping with {', '.join(required + optional)}")
    reader.check_keys(value, at, required, optional, f"throw.{key}")
    return value, at


def read_throw(reader, value, path=("throw",)) -> ThrowProblem:
    body = reader.mapping(value, path, "a mapping with arm, hand, ball, fingers and target")
    reader.check_keys(body, path, ("arm", "hand", "ball", "fingers", "target"),
                      ("gravity", "limits", "noise"), "throw")
    links, joints, duration = _read_arm(reader, body["arm"], path + ("arm",))
    hand, at = _section(reader, body, "hand", path, ("open",))
    t_open = constant_number(reader, hand["open"], at + ("open",))
    if not 0 <= t_open < duration:
        raise reader.error(at + ("open",), f"an opening time in [0, duration) = [0, {duration:g})", f"{t_open:g}")
    ball, at = _section(reader, body, "ball", path, ("mass", "radius", "start"))
    mass = positive_number(reader, ball["mass"], at + ("mass",), "a ball mass")
    radius = positive_number(reader, ball["radius"], at + ("radius",), "a ball radius")
    start = constant_number(reader, ball["start"], at + ("start",))
    fingers, fat = _section(reader, body, "fingers", path, ("spacing", "length"))
    spacing = constant_number(reader, fingers["spacing"], fat + ("spacing",))
    if not 0 <= spacing < 2 * radius:
        raise reader.error(fat + ("spacing",), f"a contact spacing in [0, 2 × ball radius) = [0, {2 * radius:g})",
                           f"{spacing:g}", "the ball rests on both fingers only if it is wider than their spacing")
    length = positive_number(reader, fingers["length"], fat + ("length",), "a finger length")
    if not 0 < start < length:
        raise reader.error(at + ("start",), f"a start position on the fingers, in (0, finger length = {length:g})",
                           f"{start:g}")
    gravity = positive_number(reader, body.get("gravity", 9.81), path + ("gravity",), "gravity")
    limits, at = _section(reader, body, "limits", path, (), ("speed", "acceleration"))
    speed = positive_number(reader, limits.get("speed", 6.0), at + ("speed",), "a speed limit")
    accel = positive_number(reader, limits.get("acceleration", 58.0), at + ("acceleration",), "an acceleration limit")
    target, at = _section(reader, body, "target", path, ("distance", "height", "radius"))
    distance = positive_number(reader, target["distance"], at + ("distance",), "a target distance")
    height = constant_number(reader, target["height"], at + ("height",))
    net = positive_number(reader, target["radius"], at + ("radius",), "a net radius")
    noise, at = _section(reader, body, "noise", path, (), ("timing", "trials", "seed"))
    sigma = constant_number(reader, noise.get("timing", 0.005), at + ("timing",))
    if not sigma >= 0:
        raise reader.error(at + ("timing",), "a timing noise σ >= 0 [s]", f"{sigma:g}")
    trials = reader.integer(noise.get("trials", 1000), at + ("trials",), "a number of trials", 1)
    seed = reader.integer(noise.get("seed", 0), at + ("seed",), "a seed", 0)
    return ThrowProblem(links, joints, duration, t_open, (mass, radius, start), (spacing, length), gravity,
                        (speed, accel), (distance, height, net), (sigma, trials, seed), reader.line(path))


def _read_arm(reader, value, path):
    arm = reader.mapping(value, path, "a mapping with links, joints and duration")
    reader.check_keys(arm, path, ("links", "joints", "duration"), (), "throw.arm")
    where = path + ("links",)
    items = reader.sequence(arm["links"], where, f"a list of 1 to {MAX_LINKS} link lengths [m]")
    if not 1 <= len(items) <= MAX_LINKS:
        raise reader.error(where, f"a list of 1 to {MAX_LINKS} link lengths [m]", f"{len(items)} links")
    links = tuple(positive_number(reader, x, where + (i,), "a link length") for i, x in enumerate(items))
    where = path + ("joints",)
    items = reader.sequence(arm["joints"], where, f"a list of {len(links)} joint angle expressions in {TIME}",
                            len(links))
    joints = []
    for i, item in enumerate(items):
        if isinstance(item, (int, float)) and not isinstance(item, bool):
            item = str(item)
        expr = reader.expr(item, where + (i,), (TIME,), (TIME,))
        if not expr.free_symbols <= {symbol(TIME), *(symbol(n) for n in reader.parameters)}:
            raise reader.error(where + (i,), f"an expression in {TIME} and the parameters", str(expr))
        joints.append(expr)
    duration = positive_number(reader, arm["duration"], path + ("duration",), "a motion duration [s]")
    return links, tuple(joints), duration
