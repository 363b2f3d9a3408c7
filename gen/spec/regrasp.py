"""The ``regrasp:`` spec kind: a planar n-R arm tossing an object and catching it at a new grasp.

    name: planar3r_regrasp
    regrasp:
      arm: {links: [{length, mass, com, inertia, viscous}, ×n], gravity: 9.81}   # 3 ≤ n ≤ 8
      object: {shape: bar, mass, length, radius}   # or cylinder, box {mass, size: [a, b, c]}, sphere
      motion: {release_degree, intercept_degree, release_orientation, catch_velocity,
               direction, turns}                   # optional (MOTION_DEFAULTS)
      task: {q0, zeta, tau_max, q_min, q_max, qd_max, floor, tol_release, tol_catch,
             clearance, link_radius, palm, sep_margin, slip_max}   # optional for n = 3
      box: {q1_r: [lo, hi], t_s: 0.3, …}   # one entry per σ name of sigma_layout(...): an
                                           # interval is sampled, a number is fixed
      cost: time | effort                  # optional, default time

A spatial arm instead (:func:`_read_spatial`): ``arm: {preset: puma560, gravity}``, or six
standard DH rows ``arm: {dh: [{a, alpha, d, com: [x, y, z], mass, inertia: [Ixx, Iyy, Izz]},
×6], gravity}`` (:class:`DHRow`; its spherical wrist is checked when the kernels are built), with
``task`` a :class:`SpatialRegraspTask` (6-joint vectors, ``hold``, ``shift``, ``bar_points``,
``wrist_margin`` …), ``object`` a bar or cylinder, ``motion: {release_degree,
intercept_degree}`` and σ from :func:`spatial_sigma_layout`; built by
:mod:`gen.regrasp.spatial`.

σ's layout follows from the arm and the motion options (:func:`sigma_layout`, the one
definition the motion builds its symbols from), so the box must name exactly its entries.
Every number is a constant (``reader.constant``: numbers, pi, E); errors name file:line and
the key path. Everything here is plain data (:class:`RegraspTask` included); the kernels are
built from it by :func:`gen.pipeline.regrasp_kernel_module` with :func:`gen.regrasp.regrasp_module`;
``nhgen regrasp`` plans with SKIP over ``box``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from .base import SpecBase, constant_number, parameter_values, positive_number, read_common, read_links
from .objects import SHAPE_KEYS, SHAPES, GraspedObject

def sigma_layout(n: int = 3, release_degree: int = 5, intercept_degree: int = 4,
                 release_orientation: str = "solve") -> tuple[str, ...]:
    """σ's names for an n-joint planar arm (the one definition :func:`gen.regrasp.regrasp_motion`
    builds its symbols from), in order: the release joints ``q1_r … q{n−1}_r`` (``… q{n}_r``
    with ``release_orientation="sample"``), the catch joints ``q1_g … q{n}_g``, for ``n > 3``
    the free joint rates ``qd{j}_r``, ``qd{j}_g`` (j ≤ n − 3; the last three follow from the
    3 × 3 Jacobian), the release coefficients ``w{j}_{k}`` (k = 4 … release_degree), the
    interception coefficients ``v{j}_{k}`` (k = 5 … intercept_degree), ``t_r``, ``t_f``, ``t_s``."""
    released = n if release_orientation == "sample" else n - 1
    names = [f"q{j + 1}_r" for j in range(released)] + [f"q{j + 1}_g" for j in range(n)]
    names += [f"qd{j + 1}_r" for j in range(n - 3)] + [f"qd{j + 1}_g" for j in range(n - 3)]
    names += [f"w{j + 1}_{k}" for j in range(n) for k in range(4, release_degree + 1)]
    names += [f"v{j + 1}_{k}" for j in range(n) for k in range(5, intercept_degree + 1)]
    return tuple(names) + ("t_r", "t_f", "t_s")


# σ of regrasp_motion with its default options (3 joints, quintic release, quartic
# interception, release orientation from the construction).
SIGMA_NAMES = sigma_layout()
MOTION_DEFAULTS = {"release_degree": 5, "intercept_degree": 4, "release_orientation": "solve",
                   "catch_velocity": "grasp", "direction": 1, "turns": 0}
COSTS = ("time", "effort")
N_JOINTS = 3  # the defaults' arm (RegraspTask's vectors); other n must state them
MAX_JOINTS = 8
_JOINT_VECTORS = ("q0", "tau_max", "q_min", "q_max", "qd_max")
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
    ``box``: ``(lower, upper)`` tuples in :attr:`sigma_names` order (``lower == upper``: the
    entry is fixed); ``cost``; ``motion``: the options of :func:`gen.regrasp.regrasp_motion`
    (:data:`MOTION_DEFAULTS` where the spec is silent). ``preset``: a spatial arm's name
    (:data:`ARM_PRESETS`), or ``dh``: a spatial arm's six :class:`DHRow` (one of the two; then
    ``links`` is empty, ``task`` a :class:`SpatialRegraspTask` and ``motion`` the options of
    :func:`gen.regrasp.spatial.spatial_regrasp_motion`)."""

    links: tuple[tuple[float, ...], ...]
    gravity: float
    task: RegraspTask
    box: tuple[tuple[float, float], ...]
    cost: str
    line: int | None
    motion: dict = None
    preset: str | None = None  # a spatial arm (ARM_PRESETS): task is a SpatialRegraspTask, links = ()
    dh: tuple | None = None  # or a spatial arm from the spec's DH rows (DHRow, ×6), links = ()

    @property
    def spatial(self) -> bool:
        """A 6-axis spatial arm (a preset or DH rows), not a planar one."""
        return self.preset is not None or self.dh is not None

    @property
    def options(self) -> dict:
        if self.spatial:
            return {**SPATIAL_MOTION_DEFAULTS, **(self.motion or {})}
        return {**MOTION_DEFAULTS, **(self.motion or {})}

    @property
    def sigma_names(self) -> tuple[str, ...]:
        o = self.options
        if self.spatial:
            return spatial_sigma_layout(o["release_degree"], o["intercept_degree"])
        return sigma_layout(len(self.links), o["release_degree"], o["intercept_degree"], o["release_orientation"])

    @property
    def lower(self) -> tuple[float, ...]:
        return tuple(lo for lo, _ in self.box)

    @property
    def upper(self) -> tuple[float, ...]:
        return tuple(hi for _, hi in self.box)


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
    reader.check_keys(body, path, ("arm", "box"), ("task", "object", "motion", "cost"), "regrasp")
    if isinstance(body["arm"], dict) and ("preset" in body["arm"] or "dh" in body["arm"]):
        return _read_spatial(reader, body, path)
    links, gravity = _read_arm(reader, body["arm"], path + ("arm",))
    task = _read_task(reader, body.get("task", {}), path + ("task",), len(links))
    if "object" in body:
        task = replace(task, object=_read_object(reader, body["object"], path + ("object",)))
    motion = _read_motion(reader, body.get("motion", {}), path + ("motion",))
    o = {**MOTION_DEFAULTS, **motion}
    names = sigma_layout(len(links), o["release_degree"], o["intercept_degree"], o["release_orientation"])
    box = _read_box(reader, body["box"], path + ("box",), names)
    cost = reader.choice(body.get("cost", "time"), path + ("cost",), COSTS)
    return RegraspProblem(links, gravity, task, box, cost, reader.line(path), motion)


def _read_motion(reader, value, path) -> dict:
    """``motion: {release_degree, intercept_degree, release_orientation, catch_velocity,
    direction, turns}``, every key optional (:data:`MOTION_DEFAULTS`)."""
    body = reader.mapping(value, path, "a mapping of motion options: " + ", ".join(MOTION_DEFAULTS))
    reader.check_keys(body, path, (), tuple(MOTION_DEFAULTS), "regrasp.motion")
    out = {}
    for key, raw in body.items():
        at = path + (key,)
        if key in ("release_orientation", "catch_velocity"):
            out[key] = reader.choice(raw, at, ("solve", "sample") if key == "release_orientation"
                                     else ("grasp", "centre"))
            continue
        x = constant_number(reader, raw, at)
        low = {"release_degree": 3, "intercept_degree": 4, "turns": -3}.get(key)
        if key == "direction":
            if x not in (1, -1):
                raise reader.error(at, "+1 or -1 (the last link along or against the release velocity)", f"{x:g}")
        elif x != int(x) or x < low or x > (9 if "degree" in key else 3):
            raise reader.error(at, f"a whole number in [{low}, {9 if 'degree' in key else 3}]", f"{x:g}")
        out[key] = int(x)
    return out


def _read_arm(reader, value, path):
    arm = reader.mapping(value, path, "a mapping with links (and optionally gravity), or {preset: "
                         + ", ".join(ARM_PRESETS) + "}, or {dh: [six DH rows]}")
    reader.check_keys(arm, path, ("links",), ("gravity",), "regrasp.arm (a planar arm's links, or a spatial preset or dh rows)")
    where = path + ("links",)
    items = reader.sequence(arm["links"], where, f"a list of 3 to {MAX_JOINTS} links (a planar n-R arm)")
    if not 3 <= len(items) <= MAX_JOINTS:
        raise reader.error(where, f"a list of 3 to {MAX_JOINTS} links (a planar n-R arm: the hand's pose "
                           "x, y, φ needs three joints)", f"{len(items)} links")
    links = read_links(reader, items, where)
    gravity = positive_number(reader, arm.get("gravity", 9.81), path + ("gravity",), "gravity")
    return tuple(links), gravity


def _read_task(reader, value, path, n_joints=N_JOINTS) -> RegraspTask:
    task = reader.mapping(value, path, "a mapping of task values (RegraspTask fields)")
    names = tuple(f.name for f in fields(RegraspTask) if f.name != "object")
    required = _JOINT_VECTORS if n_joints != N_JOINTS else ()  # the defaults are for 3 joints
    reader.check_keys(task, path, required, names, f"regrasp.task (a {n_joints}-R arm states " + ", ".join(
        _JOINT_VECTORS) + ")" if required else "regrasp.task")
    values = {}
    for key, raw in task.items():
        at = path + (key,)
        if key in _JOINT_VECTORS or key == "zeta":
            n = 3 if key == "zeta" else n_joints
            items = reader.sequence(raw, at, f"a list of {n} numbers", n)
            xs = tuple(constant_number(reader, x, at + (i,)) for i, x in enumerate(items))
            if key in _POSITIVE:
                for i, x in enumerate(xs):
                    if not x > 0:
                        raise reader.error(at + (i,), f"{key} > 0", f"{x:g}")
            values[key] = xs
        elif key in _POSITIVE:
            values[key] = positive_number(reader, raw, at, key)
        else:
            values[key] = constant_number(reader, raw, at)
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
            values[key] = tuple(positive_number(reader, x, at + (i,), "a box side") for i, x in enumerate(items))
        else:
            values[key] = positive_number(reader, body[key], at, f"an object {key}")
    return GraspedObject(shape=shape, **values)


def _read_box(reader, value, path, names=SIGMA_NAMES):
    """One entry per σ name of the layout: ``[lo, hi]`` (sampled) or a number (fixed)."""
    box = reader.mapping(value, path, "a mapping σ name → [lo, hi] or a fixed number, one per σ entry: "
                         + ", ".join(names))
    reader.check_keys(box, path, names, (), "regrasp.box (one entry per σ entry of the motion's layout)")
    out = []
    for name in names:
        at = path + (name,)
        if isinstance(box[name], list):
            lo, hi = (constant_number(reader, x, at + (i,))
                      for i, x in enumerate(reader.sequence(box[name], at, "[lo, hi] or a fixed number", 2)))
            if not lo < hi:
                raise reader.error(at, "[lo, hi] with lo < hi (a fixed entry is a number)", f"[{lo:g}, {hi:g}]")
        else:
            lo = hi = constant_number(reader, box[name], at)
        if name in ("t_r", "t_f", "t_s") and not lo > 0:
            raise reader.error(at, f"a positive time ({name} > 0)", f"[{lo:g}, {hi:g}]")
        out.append((lo, hi))
    return tuple(out)


# ---- the spatial arm (regrasp: arm: {preset: puma560}); gen.regrasp.spatial builds the motion

ARM_PRESETS = ("puma560",)
SPATIAL_JOINTS = 6


def spatial_sigma_layout(release_degree: int = 5, intercept_degree: int = 4) -> tuple[str, ...]:
    """σ's names for a 6-axis arm with a spherical wrist (:func:`gen.regrasp.spatial.spatial_regrasp_motion`
    builds its symbols from it): ``q1_r, q2_r, q3_r, q6_r`` (q4, q5 at the release point the
    approach axis), ``q1_g, q2_g, q3_g`` (the wrist at the catch keeps the release orientation),
    ``w{j}_{k}`` (k = 4 … release_degree), ``v{j}_{k}`` (k = 5 … intercept_degree), ``t_r, t_f, t_s``."""
    names = ["q1_r", "q2_r", "q3_r", "q6_r", "q1_g", "q2_g", "q3_g"]
    names += [f"w{j + 1}_{k}" for j in range(SPATIAL_JOINTS) for k in range(4, release_degree + 1)]
    names += [f"v{j + 1}_{k}" for j in range(SPATIAL_JOINTS) for k in range(5, intercept_degree + 1)]
    return tuple(names) + ("t_r", "t_f", "t_s")


@dataclass(frozen=True)
class SpatialRegraspTask:
    """Numbers of a spatial regrasp (run-time parameters ``p`` of the kernels).

    ``q0`` (6): start, at rest, the bar held with its centre ``hold`` [m] ahead of the wrist
    centre along the approach axis (its long axis along that axis); ``shift`` [m]: the grasp
    at the catch is moved by this along the bar's axis (centre at ``hold + shift``). Limits
    per joint: ``tau_max``, ``q_min``/``q_max``, ``qd_max``; ``floor`` [m]: both bar ends and
    the wrist centre stay above ``z = floor``; ``tol_release``: allowed |sin| of the angle
    between the approach axis and the release velocity; ``tol_catch``: allowed norm of the
    relative state at the catch (position, axis chord, velocity, angular velocity mixed);
    ``clearance`` [m] between the flying bar's capsule and every link capsule (radius
    ``link_radius`` [m]; the hand a capsule from the wrist centre ``palm`` [m] along the
    approach axis); the bar is checked at ``bar_points`` points (a conservative bound, see
    :mod:`gen.regrasp.spatial_constraints`); ``sep_margin`` [m/s²]: the least acceleration
    of the bar away from the palm along the approach axis at the release; ``slip_max`` [m/s]:
    the largest relative speed of the jaws' contact points and the bar at the catch (and of
    the bar's ends from a spin at the release); ``wrist_margin``: ``sin q5 ≥`` this at release
    and catch (away from the wrist singularity)."""

    q0: tuple = (0.0, -0.4, -0.6, 0.0, 1.0, 0.0)
    hold: float = 0.2
    shift: float = 0.04
    tau_max: tuple = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
    q_min: tuple = (-2.79, -0.78, -3.92, -1.91, -1.74, -4.64)
    q_max: tuple = (2.79, 3.92, 0.78, 2.96, 1.74, 4.64)
    qd_max: tuple = (8.0, 8.0, 8.0, 10.0, 10.0, 10.0)
    floor: float = 0.3
    tol_release: float = 0.02
    tol_catch: float = 1e-3
    object: GraspedObject = GraspedObject()
    clearance: float = 0.005
    link_radius: float = 0.03
    palm: float = 0.05
    bar_points: int = 5
    sep_margin: float = 0.1
    slip_max: float = 0.02
    wrist_margin: float = 0.1
SPATIAL_MOTION_DEFAULTS = {"release_degree": 5, "intercept_degree": 4}
_SPATIAL_VECTORS = ("q0", "tau_max", "q_min", "q_max", "qd_max")
_SPATIAL_POSITIVE = ("tau_max", "qd_max", "tol_release", "tol_catch", "clearance", "link_radius", "palm",
                     "slip_max", "wrist_margin", "hold")


@dataclass(frozen=True)
class DHRow:
    """One row of a spatial arm from the spec (``arm: {dh: [...]}``), the data of
    :class:`gen.dynamics.DH` and :class:`gen.dynamics.SpatialLink` (as in
    :mod:`gen.dynamics.presets`): standard DH ``T_i = Rz(q_i) Tz(d) Tx(a) Rx(α)``, lengths in
    m, ``alpha`` [rad] the exact constant the spec wrote (``pi/2`` stays π/2); ``com`` (3) the
    link's centre of mass in frame i [m]; ``mass`` [kg]; ``inertia`` (Ixx, Iyy, Izz) [kg m²]
    about the COM in frame i's axes."""

    a: float
    alpha: object  # a sympy constant
    d: float
    com: tuple
    mass: float
    inertia: tuple


DH_KEYS = ("a", "alpha", "d", "com", "mass", "inertia")


def _read_dh(reader, value, path) -> tuple[DHRow, ...]:
    """``dh: [{a, alpha, d, com, mass, inertia}, ×6]`` (every key required)."""
    expected = (f"a list of {SPATIAL_JOINTS} DH rows {{a, alpha, d, com: [x, y, z], mass, inertia: "
                "[Ixx, Iyy, Izz]} (a 6-axis arm with a spherical wrist)")
    items = reader.sequence(value, path, expected)
    if len(items) != SPATIAL_JOINTS:
        raise reader.error(path, expected, f"{len(items)} rows")
    rows = []
    for i, item in enumerate(items):
        at = path + (i,)
        row = reader.mapping(item, at, "a DH row {a, alpha, d, com: [x, y, z], mass, inertia: [Ixx, Iyy, Izz]}")
        reader.check_keys(row, at, DH_KEYS, (), "a DH row of regrasp.arm.dh")
        com = tuple(constant_number(reader, x, at + ("com", j)) for j, x in enumerate(
            reader.sequence(row["com"], at + ("com",), "a list of 3 numbers: the COM (x, y, z) in frame i [m]", 3)))
        inertia = []
        for j, x in enumerate(reader.sequence(row["inertia"], at + ("inertia",),
                                              "a list of 3 numbers: Ixx, Iyy, Izz about the COM [kg m^2]", 3)):
            inertia.append(_non_negative(reader, x, at + ("inertia", j), "a principal inertia"))
        alpha = reader.constant(row["alpha"], at + ("alpha",))
        rows.append(DHRow(a=constant_number(reader, row["a"], at + ("a",)), alpha=alpha,
                          d=constant_number(reader, row["d"], at + ("d",)), com=com,
                          mass=_non_negative(reader, row["mass"], at + ("mass",), "a link mass"),
                          inertia=tuple(inertia)))
    _check_wrist_angles(reader, rows, path)
    return tuple(rows)


def _check_wrist_angles(reader, rows, path):
    """The wrist's twists exactly, before any derivation: a spherical wrist needs axis 5 ⊥ axes
    4 and 6 (cos α4 = cos α5 = 0) and the tool's z along axis 6 (sin α6 = 0). A decimal such as
    1.5708 would fail the wrist check only after a long derivation (cos 1.5708 is no exact 0),
    so it is refused here; the lengths are checked with the kinematics
    (:func:`gen.regrasp.wrist.spherical_wrist`, when the kernels are built)."""
    import sympy

    for i, (trig, want) in ((3, (sympy.cos, "pi/2 or -pi/2")), (4, (sympy.cos, "pi/2 or -pi/2")),
                            (5, (sympy.sin, "0 or pi"))):
        alpha = rows[i].alpha
        if sympy.simplify(trig(alpha)) != 0:
            raise reader.error(path + (i, "alpha"), f"alpha = {want} exactly (joint {i + 1} of a spherical wrist"
                               + (": the tool's approach axis is joint 6's axis)" if i == 5 else
                                  ": joint 5's axis perpendicular to joints 4 and 6)"),
                               str(alpha), "write the angle as pi/2, not as a decimal" if alpha.atoms(sympy.Float)
                               or not alpha.is_Integer and alpha.is_Rational else None)


def _non_negative(reader, value, path, what) -> float:
    x = constant_number(reader, value, path)
    if not x >= 0:
        raise reader.error(path, f"{what} >= 0", f"{x:g}")
    return x


def _read_spatial(reader, body, path) -> RegraspProblem:
    """``regrasp: {arm: {preset | dh, gravity}, task, object, motion, box, cost}`` for a spatial arm."""
    at = path + ("arm",)
    arm = body["arm"]
    reader.check_keys(arm, at, (), ("preset", "dh", "gravity"), "regrasp.arm (a spatial preset or DH rows)")
    if ("preset" in arm) == ("dh" in arm):
        raise reader.error(at, "either preset or dh (a spatial arm is one of the two)", "both")
    preset = reader.choice(arm["preset"], at + ("preset",), ARM_PRESETS) if "preset" in arm else None
    dh = _read_dh(reader, arm["dh"], at + ("dh",)) if "dh" in arm else None
    gravity = positive_number(reader, arm.get("gravity", 9.81), at + ("gravity",), "gravity")
    task = _read_spatial_task(reader, body.get("task", {}), path + ("task",))
    if "object" in body:
        obj = _read_object(reader, body["object"], path + ("object",))
        if obj.shape not in ("bar", "cylinder"):
            raise reader.error(path + ("object", "shape"), "bar or cylinder (a spatial arm holds it along its "
                               "approach axis)", obj.shape)
        task = replace(task, object=obj)
    motion_path = path + ("motion",)
    mbody = reader.mapping(body.get("motion", {}), motion_path,
                           "a mapping of motion options: " + ", ".join(SPATIAL_MOTION_DEFAULTS))
    reader.check_keys(mbody, motion_path, (), tuple(SPATIAL_MOTION_DEFAULTS), "regrasp.motion (a spatial arm)")
    motion = {}
    for key, raw in mbody.items():
        x = constant_number(reader, raw, motion_path + (key,))
        low = 3 if key == "release_degree" else 4
        if x != int(x) or not low <= x <= 9:
            raise reader.error(motion_path + (key,), f"a whole number in [{low}, 9]", f"{x:g}")
        motion[key] = int(x)
    o = {**SPATIAL_MOTION_DEFAULTS, **motion}
    box = _read_box(reader, body["box"], path + ("box",), spatial_sigma_layout(o["release_degree"], o["intercept_degree"]))
    cost = reader.choice(body.get("cost", "time"), path + ("cost",), COSTS)
    return RegraspProblem((), gravity, task, box, cost, reader.line(path), motion, preset, dh)


def _read_spatial_task(reader, value, path) -> SpatialRegraspTask:
    task = reader.mapping(value, path, "a mapping of task values (SpatialRegraspTask fields)")
    names = tuple(f.name for f in fields(SpatialRegraspTask) if f.name != "object")
    reader.check_keys(task, path, (), names, "regrasp.task (a spatial arm)")
    values = {}
    for key, raw in task.items():
        at = path + (key,)
        if key in _SPATIAL_VECTORS:
            items = reader.sequence(raw, at, f"a list of {SPATIAL_JOINTS} numbers", SPATIAL_JOINTS)
            xs = tuple(constant_number(reader, x, at + (i,)) for i, x in enumerate(items))
            if key in _SPATIAL_POSITIVE:
                for i, x in enumerate(xs):
                    if not x > 0:
                        raise reader.error(at + (i,), f"{key} > 0", f"{x:g}")
            values[key] = xs
        elif key == "bar_points":
            x = constant_number(reader, raw, at)
            if x != int(x) or not 2 <= x <= 20:
                raise reader.error(at, "a whole number of sample points in [2, 20]", f"{x:g}")
            values[key] = int(x)
        elif key in _SPATIAL_POSITIVE:
            values[key] = positive_number(reader, raw, at, key)
        else:
            values[key] = constant_number(reader, raw, at)
    if "wrist_margin" in values and not values["wrist_margin"] < 1:
        raise reader.error(path + ("wrist_margin",), "a sine below 1", f"{values['wrist_margin']:g}")
    result = SpatialRegraspTask(**values)
    for j, (lo, hi) in enumerate(zip(result.q_min, result.q_max)):
        if not lo < hi:
            raise reader.error(path + ("q_max" if "q_max" in task else "q_min",),
                               f"q_min < q_max for joint {j + 1}", f"[{lo:g}, {hi:g}]")
    return result
