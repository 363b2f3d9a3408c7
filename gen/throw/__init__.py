"""Throwing (docs/theory.md §12, after Senoo, Namiki & Ishikawa): a planar arm swings a hand in
which a ball rolls between two fingers until the pads' normal force reaches zero.

    from gen.throw import build_module          # the builder of the ``throw`` kind (gen.kinds)
    module, notes = build_module(load_spec("examples/throw_ball.yaml"))

Derivation: :mod:`gen.throw.rolling` (the rolling constraint from the spine's contact
equations), :mod:`gen.throw.ball` (Newton–Euler in the hand frame), :mod:`gen.throw.hand`
(the arm's hand motion); the simulation is :mod:`gen.planners.throw` (no sympy).
"""

from __future__ import annotations

import hashlib

import sympy

from ..ir import (AUXILIARY, STATE, Argument, Kernel, KernelModule, ModuleMetadata, column, parameter_argument,
                  prune_definitions)
from ..symbols import symbol
from .ball import HAND_NAMES, ball_in_hand
from .hand import hand_motion
from .rolling import two_finger_rolling

KERNEL_NAMES = ("ball_in_hand", "hand_motion", "hand_pose", "rhs", "contact_forces", "ball_world")
STATE_NAMES = ("y", "y_dot")


def throw_module(spec, spec_hash: str, progress=None) -> KernelModule:
    """The kernels of a :class:`gen.spec.throw.ThrowSpec`, vectorised over leading batch axes:

    - ``ball_in_hand(x, hand, p)`` → (..., 4): (ÿ, F_lat, F_t, N) for any hand motion
      ``hand`` (..., 12) = (a′, ω′, ω̇′, g′) in hand components
    - ``hand_motion(time, p)`` → (..., 12): that ``hand`` vector along the spec's arm motion
    - ``hand_pose(time, p)`` → (..., 9): end effector (x, y, φ, ẋ, ẏ, ẍ, ÿ, φ̇, φ̈), world frame
    - ``rhs(time, x, p)`` → (..., 2): (ẏ, ÿ) of the rolling ball along the arm motion
    - ``contact_forces(time, x, p)`` → (..., 3): (F_lat, F_t, N) along the arm motion
    - ``ball_world(time, x, p)`` → (..., 7): the ball's centre (x, y, z), velocity and spin ω_z, world frame
    """
    say = progress or (lambda message: None)
    problem = spec.throw
    t = symbol("t")
    m, a, s, g = (symbol(n) for n in ("ball_mass", "ball_radius", "finger_spacing", "g"))
    say("the rolling constraint of a ball on two fingers (Montana's sphere-on-plane equations)")
    rolling = two_finger_rolling(a, s)
    say("the ball in the hand frame: Newton–Euler with the rolling constraint")
    ball = ball_in_hand(m, a, rolling)
    say(f"the hand motion of a planar {len(problem.links)}-R arm along q(t)")
    motion = hand_motion(problem.links, problem.joints, t, g)
    params = {symbol(k): v for k, v in spec.parameters.items()}
    params.update(motion.params)
    mass, radius, start = problem.ball
    params.update({m: mass, a: radius, s: problem.fingers[0], g: problem.gravity})
    p = parameter_argument(params)
    x = Argument("x", ball.state, "ball state, last axis (y, y_dot): position [m] and speed along the fingers", STATE)
    hand = Argument("hand", ball.hand, "hand motion in hand components, last axis (" + ", ".join(HAND_NAMES) + ")",
                    AUXILIARY)
    time = Argument("time", (t,), "time t [s], last axis (1)", AUXILIARY)
    along = motion.definitions + tuple(zip(ball.hand, motion.hand))

    y, yd = ball.state
    d = rolling.radius
    e_y, e_z = motion.frame
    pose = motion.pose
    centre = sympy.Matrix([pose[0], pose[1], 0]) + y * e_y + d * e_z
    velocity = (sympy.Matrix([pose[3], pose[4], 0]) + yd * e_y + pose[7] * (y * e_z - d * e_y))
    spin = pose[7] + rolling.axis[0] * yd

    def kernel(name, args, entries, defs, doc):
        entries = list(entries)
        return Kernel(name, args, column(entries), (len(entries),), name, doc, definitions=prune_definitions(defs, entries))

    force = list(ball.force)
    kernels = (
        kernel("ball_in_hand", (x, hand, p), [ball.accel] + force, (),
               "(ÿ, F_lat, F_t, N): the ball's acceleration along the fingers and the fingers' total contact "
               "force (hand x′, y′, z′; N the normal force) for the hand motion `hand`. Shape (..., 4)."),
        kernel("hand_motion", (time, p), motion.hand, motion.definitions,
               "(a′, ω′, ω̇′, g′) of the arm's hand at t, hand components (the `hand` of ball_in_hand). "
               "Shape (..., 12)."),
        kernel("hand_pose", (time, p), pose, motion.definitions,
               "End effector (x, y, φ, ẋ, ẏ, ẍ, ÿ, φ̇, φ̈) at t, world frame (y up). Shape (..., 9)."),
        kernel("rhs", (time, x, p), [yd, ball.accel], along,
               "(ẏ, ÿ) of the ball rolling between the fingers along the arm motion. Shape (..., 2)."),
        kernel("contact_forces", (time, x, p), force, along,
               "(F_lat, F_t, N): the fingers' total contact force on the ball along the arm motion, hand "
               "components; the ball leaves when N reaches 0. Shape (..., 3)."),
        kernel("ball_world", (time, x, p), list(centre) + list(velocity) + [spin], motion.definitions,
               "The ball's centre (x, y, z) and velocity at t in the world frame, and its spin ω_z (rolling "
               "included). Shape (..., 7)."),
    )
    distance, height, net = problem.target
    sigma, trials, seed = problem.noise
    constants = {
        "THROW": {"open": problem.open, "duration": problem.duration, "start": start,
                  "finger_length": problem.fingers[1], "links": len(problem.links),
                  "limits": {"speed": problem.limits[0], "acceleration": problem.limits[1]},
                  "target": {"distance": distance, "height": height, "radius": net},
                  "noise": {"timing": sigma, "trials": trials, "seed": seed}},
        "HAND": HAND_NAMES,
        "JOINTS": tuple(str(j) for j in problem.joints),
    }
    say("assembling the kernels")
    return KernelModule(
        name=spec.name,
        description=spec.description or f"A planar {len(problem.links)}-R arm throwing a ball that rolls between two fingers",
        state=STATE_NAMES,
        inputs=(),
        params={sym.name: float(v) for sym, v in params.items()},
        domain=(),
        kernels=kernels,
        spec_hash=spec_hash,
        metadata=ModuleMetadata(convention="x (..., 2) = (y, y_dot) along the fingers; t (..., 1) the time; "
                                           "hand (..., 12) = (a', omega', omegad', g') in hand components"),
        constants=constants,
        kind="throw",
    )


def build_module(spec, progress=None, force=False):
    """The builder of the ``throw`` kind (gen.kinds): ``(KernelModule, notes)``."""
    digest = hashlib.sha256(spec.source_text.encode("utf-8")).hexdigest()
    return throw_module(spec, digest, progress), ()
