"""What every kind of spec shares: :class:`SpecBase` and the reader of the common keys."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import sympy

from ..symbols import symbol
from .errors import SpecError, format_key_path
from .lie import LieSpec
from .limits import MAX_DESCRIPTION_CHARS, MAX_PARAMETERS

COMMON_KEYS = ("description", "parameters")  # optional in every kind, beside its own keys
DEFAULT_INPUTS = "finger_relative_to_object"


@dataclass(frozen=True, kw_only=True)
class SpecBase:
    """A validated spec of one problem kind (its ``kind`` tag names the entry of
    :data:`gen.kinds.PROBLEM_KINDS`).

    ``parameters``: default values, in written order; ``lie``: the ``lie:`` section, or None
    (only the kinds that have a Lie stage read it); ``lines``: key-path tuple → 1-based line, so
    later stages can locate what they find wrong.
    """

    kind: ClassVar[str] = ""

    name: str
    description: str
    parameters: dict[str, float]
    lie: LieSpec | None = None
    path: str
    source_text: str = field(repr=False)
    lines: dict = field(default_factory=dict, repr=False, compare=False)

    # The parts of the other kinds, absent here: code written against the untagged Spec of
    # before the kinds still reads them (a regrasp spec has no object and no fingers).
    object = None
    fingers = ()
    inputs = DEFAULT_INPUTS
    system = None
    regrasp = None

    def line(self, *path) -> int | None:
        """The line of ``path`` (e.g. ``"lie", "depth"``) or of its nearest ancestor."""
        for end in range(len(path), -1, -1):
            if path[:end] in self.lines:
                return self.lines[path[:end]]
        return None

    def error(self, path: tuple, expected, got=None, hint=None) -> SpecError:
        """A SpecError located at ``path`` (a key-path tuple such as ``('parameters', 'a')``)."""
        return SpecError(self.path, self.line(*path), format_key_path(path), expected, got, hint)

    @property
    def parameter_symbols(self) -> dict[str, sympy.Symbol]:
        """Parameter name -> its symbol, in written order."""
        return {name: symbol(name) for name in self.parameters}


def read_common(reader, data, required, optional, where) -> dict:
    """Check the top-level keys (the kind's ``required``/``optional`` plus :data:`COMMON_KEYS`),
    then read ``name``, ``description`` and ``parameters`` (``reader.parameters`` is set, so
    the kind's expressions may use them). Returns the common fields of :class:`SpecBase`."""
    reader.check_keys(data, (), ("name", *required), (*COMMON_KEYS, *optional), where)
    name = reader.identifier(data["name"], ("name",), "a spec name")
    description = reader.string(data.get("description", ""), ("description",), "a text",
                                MAX_DESCRIPTION_CHARS)
    reader.parameters = read_parameters(reader, data.get("parameters", {}))
    return {"name": name, "description": description, "path": reader.file, "lines": reader.lines}


def parameter_values(reader) -> dict[str, float]:
    """The declared parameters' default values as floats, in written order."""
    return {key: float(sympy.N(value)) for key, value in reader.parameters.items()}


def read_parameters(reader, value) -> dict[str, sympy.Expr]:
    """Parameter name -> exact constant value, in written order. A default may use the
    parameters written before it (``{a: 1, b: 2*a}``: b's default is 2); the parameters
    stay independent entries of ``p``."""
    path = ("parameters",)
    mapping = reader.mapping(value, path, "a mapping of parameter names to numbers, e.g. {r_o: 1.0}")
    if len(mapping) > MAX_PARAMETERS:
        raise reader.error(path, f"at most {MAX_PARAMETERS} parameters", f"{len(mapping)} parameters")
    for name in mapping:
        reader.identifier(name, path + (name,), "a parameter name", reserved=True)
    values: dict[str, sympy.Expr] = {}
    for name, v in mapping.items():
        values[name] = reader.constant(v, path + (name,), values)
    return values


def read_names(reader, value, path, what) -> tuple[str, ...]:
    """A non-empty list of distinct identifiers."""
    items = reader.sequence(value, path, f"a non-empty list of names ({what})")
    if not items:
        raise reader.error(path, f"a non-empty list of names ({what})", "an empty list")
    names = tuple(reader.identifier(item, path + (i,), what, reserved=True) for i, item in enumerate(items))
    for i, name in enumerate(names):
        if name in names[:i]:
            raise reader.error(path + (i,), f"{what} used once", f"{name!r} again")
    return names


# The dynamics layer's link values (gen.dynamics.planar_arm's Link), in this order.
LINK_KEYS = ("length", "mass", "com", "inertia", "viscous")


def constant_number(reader, value, path) -> float:
    """A constant expression of the spec (parameters allowed) as a float."""
    return float(reader.constant(value, path))


def positive_number(reader, value, path, what) -> float:
    """:func:`constant_number`, refused (located) unless > 0; ``what`` names it in the error."""
    x = constant_number(reader, value, path)
    if not x > 0:
        raise reader.error(path, f"{what} > 0", f"{x:g}")
    return x


def read_links(reader, items, where) -> list[tuple[float, ...]]:
    """The planar arm links ``[{length, mass, com, inertia, viscous}, …]`` at key path
    ``where`` (``items`` already read as a sequence): one tuple per link in :data:`LINK_KEYS`
    order; ``viscous`` defaults to 0 and may be 0, the others must be > 0."""
    links = []
    for i, item in enumerate(items):
        at = where + (i,)
        link = reader.mapping(item, at, "a link: {length, mass, com, inertia, viscous}")
        reader.check_keys(link, at, ("length", "mass", "com", "inertia"), ("viscous",), "a link")
        values = []
        for key in LINK_KEYS:
            if key == "viscous":
                x = constant_number(reader, link.get(key, 0), at + (key,))
                if x < 0:
                    raise reader.error(at + (key,), "a viscous friction coefficient >= 0", f"{x:g}")
            else:
                x = positive_number(reader, link[key], at + (key,), f"a link {key}")
            values.append(x)
        links.append(tuple(values))
    return links
