"""The ``contact_dynamics:`` spec kind: a planar arm, one free body, frictional contacts (Robotics 2010, chapter A, §4–5).

    name: push_block
    contact_dynamics:
      dt: 0.02                                   # time step Δt [s] of eq. (49)
      gravity: 9.81                              # along −y
      arm:                                       # optional: a planar n-R arm (n ≤ 3), joint 1 at the origin
        links: [{length, mass, com, inertia, viscous}, …]
        q_min: [...]  q_max: [...]               # optional joint limits [rad] (null: none for that joint)
        tau_min: [...] tau_max: [...]            # optional torque limits [N m]
      body:                                      # the free body
        shape: box | disc
        mass: 1.0
        width: 0.336   height: 0.336             # box
        radius: 0.1                              # disc
        rotates: false                           # a disc may rotate (inertia, default m r²/2)
        inertia: 0.004
        force: [0, 0]                            # a constant applied force on the body [N]
      contacts:                                  # one or more
        - {name: hand_block, kind: hand_on_face, face: top, mu: 0.6}
        - {name: block_floor, kind: body_on_ground, mu: 0.2, angle: 0, height: 0}
      task: {...}                                # optional: what `nhgen simulate` runs (ContactTask)

``hand_on_face``: the arm's tip (a point) against a face (top, bottom, left, right) of a box
body that does not rotate; the normal is the face's outward normal. ``body_on_ground``: the
body on a fixed line through ``(0, height)`` inclined by ``angle`` [rad] (normal
``(−sin α, cos α)``); a box rests on its face (taken aligned with the line), a disc on its
rim. Every number is a constant; the numbers become run-time parameters of the kernels (p).
Errors name file:line and the key path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import SpecBase, constant_number, parameter_values, positive_number, read_common, read_links

SHAPES = ("box", "disc")
CONTACT_KINDS = ("hand_on_face", "body_on_ground")
FACES = ("top", "bottom", "left", "right")
MAX_LINKS = 3  # the arm's mass matrix is inverted symbolically (LU): n ≤ 3 keeps it small


@dataclass(frozen=True)
class ArmSpec:
    """``links``: per link ``(length, mass, com, inertia, viscous)``; limits per joint
    (``None``: no limit on that side)."""

    links: tuple[tuple[float, ...], ...]
    q_min: tuple
    q_max: tuple
    tau_min: tuple
    tau_max: tuple


@dataclass(frozen=True)
class BodySpec:
    shape: str
    mass: float
    width: float
    height: float
    radius: float
    rotates: bool
    inertia: float
    force: tuple[float, float]


@dataclass(frozen=True)
class ContactSpec:
    name: str
    kind: str
    mu: float
    face: str | None = None      # hand_on_face
    angle: float = 0.0           # body_on_ground
    height: float = 0.0


@dataclass(frozen=True)
class ContactTask:
    """What ``nhgen simulate`` runs (gen.planners.hybrid): initial arm ``(q, q̇)`` and body
    ``(x, y, ẋ, ẏ)`` states, the hand's contact ``contact`` (a hand_on_face contact) and its
    start position ``l`` along that face, the ``goal`` ``(x, l)``, the desired normal forces
    ``press`` (dragging the body, sliding over it) [N], the hand's speed [m/s], the PD gains
    and the number of steps at most."""

    arm: tuple[float, ...]
    body: tuple[float, ...]
    contact: str
    l: float
    goal: tuple[float, float]
    press: tuple[float, float]
    speed: float
    kp: float
    kd: float
    max_steps: int


@dataclass(frozen=True)
class ContactProblem:
    dt: float
    gravity: float
    arm: ArmSpec | None
    body: BodySpec
    contacts: tuple[ContactSpec, ...]
    task: ContactTask | None


@dataclass(frozen=True, kw_only=True)
class ContactDynamicsSpec(SpecBase):
    """A ``contact_dynamics:`` spec; ``contact`` holds the system and its task."""

    kind = "contact_dynamics"

    contact: ContactProblem


def read_contact_dynamics_spec(reader, data: dict, text: str) -> ContactDynamicsSpec:
    common = read_common(reader, data, ("contact_dynamics",), (),
                         "a contact_dynamics spec (object, fingers, system and lie are not used with it)")
    problem = read_problem(reader, data["contact_dynamics"])
    return ContactDynamicsSpec(**common, parameters=parameter_values(reader), source_text=text, contact=problem)


def _vector(reader, value, path, n, what, allow_null=False):
    items = reader.sequence(value, path, f"a list of {n} numbers ({what})", n)
    out = []
    for i, item in enumerate(items):
        out.append(None if (allow_null and item is None) else constant_number(reader, item, path + (i,)))
    return tuple(out)


def read_problem(reader, value, path=("contact_dynamics",)) -> ContactProblem:
    body = reader.mapping(value, path, "a mapping with dt, body and contacts")
    reader.check_keys(body, path, ("dt", "body", "contacts"), ("gravity", "arm", "task"), "contact_dynamics")
    dt = positive_number(reader, body["dt"], path + ("dt",), "a time step")
    gravity = constant_number(reader, body.get("gravity", 9.81), path + ("gravity",))
    arm = _read_arm(reader, body["arm"], path + ("arm",)) if "arm" in body else None
    free = _read_body(reader, body["body"], path + ("body",))
    contacts = _read_contacts(reader, body["contacts"], path + ("contacts",), arm, free)
    task = (_read_task(reader, body["task"], path + ("task",), arm, free, contacts) if "task" in body else None)
    return ContactProblem(dt, gravity, arm, free, contacts, task)


def _read_arm(reader, value, path) -> ArmSpec:
    arm = reader.mapping(value, path, "a mapping with links (and optional limits)")
    reader.check_keys(arm, path, ("links",), ("q_min", "q_max", "tau_min", "tau_max"), "contact_dynamics.arm")
    where = path + ("links",)
    items = reader.sequence(arm["links"], where, f"a list of 1 to {MAX_LINKS} links")
    if not 1 <= len(items) <= MAX_LINKS:
        raise reader.error(where, f"a list of 1 to {MAX_LINKS} links", f"{len(items)} links")
    links = read_links(reader, items, where)
    n = len(links)
    limits = {}
    for key in ("q_min", "q_max", "tau_min", "tau_max"):
        limits[key] = (_vector(reader, arm[key], path + (key,), n, "one per joint, null for none", True)
                       if key in arm else (None,) * n)
    for lo_key, hi_key in (("q_min", "q_max"), ("tau_min", "tau_max")):
        for j, (lo, hi) in enumerate(zip(limits[lo_key], limits[hi_key])):
            if lo is not None and hi is not None and not lo < hi:
                raise reader.error(path + (hi_key, j), f"{lo_key} < {hi_key} for joint {j + 1}", f"[{lo:g}, {hi:g}]")
    return ArmSpec(tuple(links), limits["q_min"], limits["q_max"], limits["tau_min"], limits["tau_max"])


def _read_body(reader, value, path) -> BodySpec:
    body = reader.mapping(value, path, "a mapping with shape, mass and its size")
    shape = reader.choice(body.get("shape"), path + ("shape",), SHAPES) if "shape" in body else None
    if shape is None:
        raise reader.missing(path, "shape", "contact_dynamics.body")
    size = ("width", "height") if shape == "box" else ("radius",)
    reader.check_keys(body, path, ("shape", "mass", *size), ("rotates", "inertia", "force"),
                      f"contact_dynamics.body of shape {shape}")
    mass = positive_number(reader, body["mass"], path + ("mass",), "a mass")
    rotates = reader.boolean(body.get("rotates", False), path + ("rotates",))
    if rotates and shape != "disc":
        raise reader.error(path + ("rotates",), "false for a box (only a disc may rotate)", "true")
    width = positive_number(reader, body["width"], path + ("width",), "a width") if shape == "box" else 0.0
    height = positive_number(reader, body["height"], path + ("height",), "a height") if shape == "box" else 0.0
    radius = positive_number(reader, body["radius"], path + ("radius",), "a radius") if shape == "disc" else 0.0
    if "inertia" in body and not rotates:
        raise reader.error(path + ("inertia",), "no inertia for a body that does not rotate (rotates: false)",
                           "an inertia")
    inertia = (positive_number(reader, body["inertia"], path + ("inertia",), "an inertia") if "inertia" in body
               else mass * radius ** 2 / 2)
    force = _vector(reader, body.get("force", [0, 0]), path + ("force",), 2, "(f_x, f_y) [N]")
    return BodySpec(shape, mass, width, height, radius, rotates, inertia, force)


def _read_contacts(reader, value, path, arm, body) -> tuple[ContactSpec, ...]:
    items = reader.sequence(value, path, "a non-empty list of contacts")
    if not items:
        raise reader.error(path, "a non-empty list of contacts", "an empty list")
    out = []
    for i, item in enumerate(items):
        at = path + (i,)
        c = reader.mapping(item, at, "a contact: {name, kind, mu, ...}")
        kind = reader.choice(c.get("kind"), at + ("kind",), CONTACT_KINDS) if "kind" in c else None
        if kind is None:
            raise reader.missing(at, "kind", "a contact")
        extra = ("face",) if kind == "hand_on_face" else ()
        optional = ("angle", "height") if kind == "body_on_ground" else ()
        reader.check_keys(c, at, ("name", "kind", "mu", *extra), optional, f"a {kind} contact")
        name = reader.identifier(c["name"], at + ("name",), "a contact name", reserved=True)
        if name in [o.name for o in out]:
            raise reader.error(at + ("name",), "a contact name used once", repr(name))
        mu = constant_number(reader, c["mu"], at + ("mu",))
        if mu < 0:
            raise reader.error(at + ("mu",), "a friction coefficient mu >= 0", f"{mu:g}")
        if kind == "hand_on_face":
            if arm is None:
                raise reader.error(at + ("kind",), "a body_on_ground contact (hand_on_face needs an arm:)",
                                   "hand_on_face")
            if body.shape != "box":
                raise reader.error(at + ("kind",), "body_on_ground (hand_on_face needs a box body)", "hand_on_face")
            face = reader.choice(c["face"], at + ("face",), FACES)
            out.append(ContactSpec(name, kind, mu, face=face))
        else:
            angle = constant_number(reader, c.get("angle", 0), at + ("angle",))
            if not abs(angle) < math.pi / 2:
                raise reader.error(at + ("angle",), "an incline angle with |angle| < pi/2", f"{angle:g}")
            out.append(ContactSpec(name, kind, mu, angle=angle, height=constant_number(reader, c.get("height", 0),
                                                                               at + ("height",))))
    return tuple(out)


def _read_task(reader, value, path, arm, body, contacts) -> ContactTask:
    task = reader.mapping(value, path, "a mapping with arm, body, contact, l and goal")
    reader.check_keys(task, path, ("arm", "body", "contact", "l", "goal"),
                      ("press", "speed", "kp", "kd", "max_steps"), "contact_dynamics.task")
    if arm is None:
        raise reader.error(path, "no task without an arm (the task drives the arm)", "a task")
    n = len(arm.links)
    nb = 6 if body.rotates else 4
    arm_state = _vector(reader, task["arm"], path + ("arm",), 2 * n, "joint positions, then velocities")
    body_state = _vector(reader, task["body"], path + ("body",), nb, "body position, then velocity")
    names = [c.name for c in contacts if c.kind == "hand_on_face"]
    if not names:
        raise reader.error(path + ("contact",), "the name of a hand_on_face contact", "a spec without one")
    contact = reader.choice(task["contact"], path + ("contact",), names)
    l = constant_number(reader, task["l"], path + ("l",))
    goal = _vector(reader, task["goal"], path + ("goal",), 2, "(x, l): body x and hand position along the face")
    press = _vector(reader, task.get("press", [10.0, 1.0]), path + ("press",), 2,
                    "desired normal forces (dragging, sliding) [N]")
    for i, f in enumerate(press):
        if not f > 0:
            raise reader.error(path + ("press", i), "a force > 0", f"{f:g}")
    speed = positive_number(reader, task.get("speed", 0.2), path + ("speed",), "a hand speed")
    kp = positive_number(reader, task.get("kp", 400.0), path + ("kp",), "a gain")
    kd = positive_number(reader, task.get("kd", 40.0), path + ("kd",), "a gain")
    steps = reader.integer(task.get("max_steps", 1000), path + ("max_steps",), "a number of steps", 1)
    if steps > 100_000:
        raise reader.error(path + ("max_steps",), "at most 100000 steps", str(steps))
    return ContactTask(arm_state, body_state, contact, l, goal, press, speed, kp, kd, steps)
