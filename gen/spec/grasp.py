"""The ``grasp`` spec kind: one object held by N >= 2 free-flying fingertips that may break
contact and come back (stratified finger gaiting; Goodwine n.d.-a, §2–3).

    name: four_fingers_sphere
    parameters: {r_o: 4.0, r_f: 1.375, mu: 0.8}
    grasp:
      object: {surface: sphere, radius: r_o}
      fingers:                                  # two or more
        - {name: a, surface: sphere, radius: r_f, contact: soft_finger}
        - ...
      friction: mu                              # optional Coulomb coefficient μ > 0 (default 1/2)
      torsion: gamma                            # soft fingers' torsion coefficient γ > 0, a length
                                                # (|τ_n| <= γ f_n); required with soft_finger contacts
      min_contacts: 3                           # optional; default: all fingers but one
      station_angle: 30                         # optional, degrees in (0, 90): the gait planner's
                                                # stations, this far from ±axis (default 30)
      lift_height: 0.1                          # optional length > 0: a lifted finger's gap (default 1/10)
      segment_angle: 3                          # optional, degrees in (0, 30]: the most the object
                                                # turns per planning segment (default 3)

A *stratum* is a set I of fingers in contact: ``S_B`` (every finger, the bottom stratum) and
``S_<names>`` for the others. The spec allows the contact sets with at least ``min_contacts``
fingers, and refuses (at ``grasp.min_contacts``) a bound that lets a set too small to hold
the object through: point contacts with friction (``rolling``) need at least three contacts
(two cannot resist a torque about the line through them), soft fingers at least two.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import sympy

from .base import SpecBase, parameter_values, read_common
from .rolling import FingerSpec, SurfaceSpec, read_finger_items, read_surface_spec

DEFAULT_FRICTION = sympy.Rational(1, 2)
DEFAULT_STATION_ANGLE = sympy.Integer(30)  # degrees
DEFAULT_LIFT_HEIGHT = sympy.Rational(1, 10)  # the spec's length unit
DEFAULT_SEGMENT_ANGLE = sympy.Integer(3)  # degrees
BOTTOM = "S_B"


@dataclass(frozen=True)
class Stratum:
    """One allowed contact set: ``name`` (``S_B`` or ``S_a_b_c``), the fingers in contact and
    the fingers lifted, each in spec order."""

    name: str
    contacts: tuple[str, ...]
    lifted: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class GraspSpec(SpecBase):
    kind = "grasp"

    object: SurfaceSpec
    fingers: tuple[FingerSpec, ...]
    friction: sympy.Expr
    torsion: sympy.Expr  # 0 when no finger is soft
    min_contacts: int
    strata: tuple[Stratum, ...]  # S_B first, then fewer contacts, each size in spec order
    station_angle: sympy.Expr = DEFAULT_STATION_ANGLE  # degrees: the gait planner's stations from ±axis
    lift_height: sympy.Expr = DEFAULT_LIFT_HEIGHT  # a lifted finger's gap
    segment_angle: sympy.Expr = DEFAULT_SEGMENT_ANGLE  # degrees: the most the object turns per segment

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fingers)


def needed_contacts(models) -> int:
    """The fewest contacts of these models that can hold an object: 3 with a point contact
    with friction among them, 2 if all are soft fingers (their torsion resists the twist
    about the line through the two contacts)."""
    return 2 if all(model == "soft_finger" for model in models) else 3


def enumerate_strata(names, min_contacts) -> tuple[Stratum, ...]:
    """Every contact set of at least ``min_contacts`` of ``names``: S_B first, then by
    decreasing size, each size in the order of ``names``."""
    out = []
    for size in range(len(names), min_contacts - 1, -1):
        for contacts in combinations(names, size):
            lifted = tuple(n for n in names if n not in contacts)
            out.append(Stratum(BOTTOM if not lifted else "S_" + "_".join(contacts), contacts, lifted))
    return tuple(out)


def read_grasp_spec(reader, data: dict, text: str) -> GraspSpec:
    common = read_common(reader, data, ("grasp",), (), "a grasp spec")
    path = ("grasp",)
    g = reader.mapping(data["grasp"], path, "a mapping with the keys object, fingers "
                       "(and optionally friction, torsion, min_contacts, station_angle, lift_height, "
                       "segment_angle)")
    reader.check_keys(g, path, ("object", "fingers"), ("friction", "torsion", "min_contacts", "station_angle",
                                                       "lift_height", "segment_angle"), "the grasp")
    obj = read_surface_spec(reader, g["object"], path + ("object",), "the object")
    fingers = _read_fingers(reader, g["fingers"], path + ("fingers",))
    friction = DEFAULT_FRICTION
    friction = _positive_constant(reader, g, path + ("friction",), "a friction coefficient μ > 0", friction)
    soft = [f.name for f in fingers if f.contact == "soft_finger"]
    torsion = sympy.Integer(0)
    if soft and "torsion" not in g:
        raise reader.missing(path, "torsion", f"a grasp with soft fingers ({', '.join(soft)})",
                             "γ > 0, a length: the largest torsional moment per unit normal force")
    if "torsion" in g:
        torsion = _positive_constant(reader, g, path + ("torsion",), "a torsion coefficient γ > 0 (a length)")
    n = len(fingers)
    where = path + ("min_contacts",)
    min_contacts = n - 1
    if "min_contacts" in g:
        min_contacts = reader.integer(g["min_contacts"], where, "a number of fingers in contact", 1)
        if min_contacts > n:
            raise reader.error(where, f"at most the number of fingers ({n})", str(min_contacts))
    strata = enumerate_strata(tuple(f.name for f in fingers), min_contacts)
    models = {f.name: f.contact for f in fingers}
    for stratum in strata:
        need = needed_contacts(models[name] for name in stratum.contacts)
        if len(stratum.contacts) < need:
            hard = [name for name in stratum.contacts if models[name] != "soft_finger"]
            why = (f"point contacts with friction ({', '.join(hard)}): fewer than 3 of them cannot "
                   "resist a torque about the line through the contacts" if hard else
                   "a single soft finger cannot hold an object")
            raise reader.error(where, "a number of contacts that can hold the object "
                               f"(at least {need} for these fingers)",
                               f"{min_contacts}: the contact set {{{', '.join(stratum.contacts)}}} "
                               f"would be allowed, and {why}",
                               f"raise min_contacts to {need}" + (" or make those fingers soft_finger"
                                                                  if hard and need == 3 else ""))
    station_angle = _angle(reader, g, path + ("station_angle",), DEFAULT_STATION_ANGLE, 90, False,
                           "the stations' angle from ±axis")
    lift_height = _positive_constant(reader, g, path + ("lift_height",), "a lift height > 0 (a length: the "
                                     "gap of a lifted finger)", DEFAULT_LIFT_HEIGHT)
    segment_angle = _angle(reader, g, path + ("segment_angle",), DEFAULT_SEGMENT_ANGLE, 30, True,
                           "the most the object turns per planning segment")
    return GraspSpec(**common, parameters=parameter_values(reader), source_text=text, object=obj,
                     fingers=fingers, friction=friction, torsion=torsion, min_contacts=min_contacts, strata=strata,
                     station_angle=station_angle, lift_height=lift_height, segment_angle=segment_angle)


def _angle(reader, g, path, default, top, closed, what):
    """An angle in degrees at ``path`` in (0, top) (``closed``: (0, top]), or ``default``."""
    if path[-1] not in g:
        return default
    expected = f"an angle in degrees in (0, {top}{']' if closed else ')'}: {what}"
    value = reader.expr(g[path[-1]], path)
    number = reader.value_of(value)
    degrees = float(number) if number is not None and number.is_extended_real else None
    if degrees is None or not (0 < degrees < top or closed and degrees == top):
        raise reader.error(path, expected, str(value) if number is None else reader.show(value, number))
    return value


def _positive_constant(reader, g, path, expected, default=None):
    """A positive constant (number or expression of the parameters) at ``path``, or ``default``."""
    if path[-1] not in g:
        return default
    value = reader.expr(g[path[-1]], path)
    if reader.value_of(value) is None:
        raise reader.error(path, expected, str(value))
    reader.require_positive(value, path, expected)
    return value


def _read_fingers(reader, value, path) -> tuple[FingerSpec, ...]:
    expected = "a list of at least two fingers"
    items = reader.sequence(value, path, expected)
    if len(items) < 2:
        raise reader.error(path, expected, reader.got(items))
    return read_finger_items(reader, items, path, sliding=False)  # a lifted finger slides by stratum, not by key
