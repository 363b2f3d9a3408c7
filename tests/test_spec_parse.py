"""The spec layer accepts valid specs and builds the exact values they describe."""

import textwrap

import pytest
import sympy

from gen.spec import FingerSpec, Spec, SpecError, SurfaceSpec, load_spec, parse_expression, symbol
from gen.spec.yaml_loader import load_yaml

EXAMPLE = """\
name: sphere_on_sphere
description: "optional free text"
parameters: {r_o: 1.0, r_f: 0.5}
object: {surface: sphere, radius: r_o}
fingers:
  - {name: f, surface: sphere, radius: r_f, contact: soft_finger}
inputs: object_relative_to_finger
lie: {depth: 3}
"""


def write(tmp_path, text, name="spec.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_example_loads_with_the_right_fields(tmp_path):
    path = write(tmp_path, EXAMPLE)
    spec = load_spec(path)
    assert isinstance(spec, Spec)
    assert spec.name == "sphere_on_sphere"
    assert spec.description == "optional free text"
    assert spec.parameters == {"r_o": 1.0, "r_f": 0.5}
    assert list(spec.parameters) == ["r_o", "r_f"]
    assert spec.parameter_symbols == {"r_o": symbol("r_o"), "r_f": symbol("r_f")}
    assert spec.object == SurfaceSpec("sphere", ("u", "v"), {"radius": symbol("r_o")}, 4, "object")
    assert spec.fingers == (
        FingerSpec("f", SurfaceSpec("sphere", ("u", "v"), {"radius": symbol("r_f")}, 6, "fingers[0]"),
                   "soft_finger", False, 6),
    )
    assert spec.inputs == "object_relative_to_finger"
    assert spec.lie == {"depth": 3}
    assert spec.path == str(path)
    assert spec.source_text == EXAMPLE


def test_defaults(tmp_path):
    spec = load_spec(write(tmp_path, """\
        name: minimal
        object: {surface: plane}
        fingers: [{name: f, surface: sphere, radius: 1, contact: rolling}]
    """))
    assert spec.description == ""
    assert spec.parameters == {}
    assert spec.inputs == "finger_relative_to_object"
    assert spec.lie is None
    assert spec.object.coordinates == ("x", "y")
    assert spec.object.shape == {}
    assert spec.fingers[0].sliding is False
    assert spec.fingers[0].surface.shape["radius"] == 1


def test_every_surface_kind(tmp_path):
    spec = load_spec(write(tmp_path, """\
        name: zoo
        parameters: {a: 2, r: 0.25, angle: "pi/4"}
        object:
          surface: ellipsoid
          semi_axes: [a, 1.5, "a/2"]
        fingers:
          - {name: cyl, surface: cylinder, radius: r, contact: rolling, sliding: true}
          - {name: tor, surface: torus, major_radius: a, minor_radius: r, contact: rolling}
          - name: rev
            surface: surface_of_revolution
            coordinates: [phi, z]
            profile: "r*(1 + z**2)"
            contact: soft_finger
          - name: par
            surface: parametric
            coordinates: [s, t]
            c: ["cos(s)*cos(t)", "sin(s)*cos(t)", "sin(t)"]
            domain: {s: [0, "2*pi"], t: ["-angle", angle]}
            interior_point: [0, 0, 0]
            contact: rolling
    """))
    obj = spec.object
    assert obj.kind == "ellipsoid"
    assert obj.shape["semi_axes"] == (symbol("a"), sympy.Rational(3, 2), symbol("a") / 2)
    assert spec.parameters["angle"] == pytest.approx(0.7853981633974483)

    cyl, tor, rev, par = spec.fingers
    assert (cyl.surface.kind, cyl.sliding, cyl.contact) == ("cylinder", True, "rolling")
    assert tor.surface.shape == {"major_radius": symbol("a"), "minor_radius": symbol("r")}
    assert rev.surface.coordinates == ("phi", "z")
    assert rev.surface.shape["profile"] == symbol("r") * (1 + symbol("z") ** 2)
    s, t = symbol("s"), symbol("t")
    assert par.surface.shape["c"] == (sympy.cos(s) * sympy.cos(t), sympy.sin(s) * sympy.cos(t), sympy.sin(t))
    assert par.surface.shape["domain"] == {"s": (0, 2 * sympy.pi), "t": (-symbol("angle"), symbol("angle"))}
    assert par.surface.shape["interior_point"] == (0, 0, 0)
    assert par.line == 14 and par.surface.key_path == "fingers[3]"


def test_radial_harmonics_mapping_and_list_forms_agree(tmp_path):
    as_mapping = load_spec(write(tmp_path, """\
        name: blob
        parameters: {k: 0.1}
        object:
          surface: radial_harmonics
          coefficients: {f_21: k, f_00: 1, f_2-1: 0.2, f_10_-3: "-k"}
          scale: 2
        fingers: [{name: f, surface: plane, contact: rolling}]
    """, "a.yaml"))
    as_list = load_spec(write(tmp_path, """\
        name: blob
        parameters: {k: 0.1}
        object:
          surface: radial_harmonics
          coefficients: [[10, -3, "-k"], [2, 1, k], [0, 0, 1], [2, -1, 0.2]]
          scale: 2
          normalization: orthonormal
        fingers: [{name: f, surface: plane, contact: rolling}]
    """, "b.yaml"))
    k = symbol("k")
    expected = {
        "coefficients": ((0, 0, 1), (2, -1, sympy.Rational(1, 5)), (2, 1, k), (10, -3, -k)),
        "scale": 2,
        "normalization": "orthonormal",
    }
    assert as_mapping.object.shape == expected
    assert as_list.object.shape == expected


def test_radial_harmonics_defaults(tmp_path):
    spec = load_spec(write(tmp_path, """\
        name: blob
        object: {surface: radial_harmonics, coefficients: {f_2_-1: 1}, normalization: unnormalized}
        fingers: [{name: f, surface: plane, contact: rolling}]
    """))
    assert spec.object.shape == {"coefficients": ((2, -1, 1),), "scale": 1, "normalization": "unnormalized"}


def test_load_yaml_records_lines_of_keys_and_items(tmp_path):
    data, lines = load_yaml(write(tmp_path, """\
        # comment
        name: x
        fingers:
          - name: f
            radius: 2
          - {name: g}
        object:
          surface: plane
    """))
    assert data == {"name": "x", "fingers": [{"name": "f", "radius": 2}, {"name": "g"}],
                    "object": {"surface": "plane"}}
    assert list(data) == ["name", "fingers", "object"]
    assert lines[()] == 2
    assert lines[("name",)] == 2
    assert lines[("fingers",)] == 3
    assert lines[("fingers", 0)] == 4
    assert lines[("fingers", 0, "radius")] == 5
    assert lines[("fingers", 1, "name")] == 6
    assert lines[("object",)] == 7
    assert lines[("object", "surface")] == 8


def test_symbols_are_real():
    assert symbol("u") == sympy.Symbol("u", real=True)
    assert symbol("u") != sympy.Symbol("u")


@pytest.mark.parametrize("text, expected", [
    ("0.4", sympy.Rational(2, 5)),
    ("1e-3", sympy.Rational(1, 1000)),
    ("2.5E2", sympy.Integer(250)),
    (".5", sympy.Rational(1, 2)),
    (0.4, sympy.Rational(2, 5)),
    (1e-3, sympy.Rational(1, 1000)),
    (7, sympy.Integer(7)),
    ("1/3", sympy.Rational(1, 3)),
    ("-x**2", -symbol("x") ** 2),
    ("2**-1", sympy.Rational(1, 2)),
    ("2**3**2", sympy.Integer(512)),
    ("1 - 2 - 3", sympy.Integer(-4)),
    ("8 / 2 / 2", sympy.Integer(2)),
    ("+x - -y", symbol("x") + symbol("y")),
    ("r*(1 + 0.5*cos(x))", symbol("r") * (1 + sympy.cos(symbol("x")) / 2)),
    ("atan2(y, x) + abs(x) + sqrt(y)", sympy.atan2(symbol("y"), symbol("x")) + sympy.Abs(symbol("x"))
     + sympy.sqrt(symbol("y"))),
    ("exp(log(r)) + sinh(x)*cosh(x)/tanh(y)",
     symbol("r") + sympy.sinh(symbol("x")) * sympy.cosh(symbol("x")) / sympy.tanh(symbol("y"))),
    ("asin(x) + acos(x) + atan(x) + tan(y)",
     sympy.asin(symbol("x")) + sympy.acos(symbol("x")) + sympy.atan(symbol("x")) + sympy.tan(symbol("y"))),
    ("pi/4 + E", sympy.pi / 4 + sympy.E),
    ("sin(pi/6)", sympy.Rational(1, 2)),
])
def test_expressions_parse_to_exact_sympy_values(text, expected):
    allowed = {name: symbol(name) for name in ("x", "y", "r")}
    result = parse_expression(text, allowed)
    assert result == expected
    assert not result.has(sympy.Float)


def test_allowed_names_take_precedence_and_may_be_any_expression():
    assert parse_expression("pi + k", {"pi": symbol("p"), "k": sympy.Integer(3)}) == symbol("p") + 3


def test_nesting_up_to_the_limit_is_fine():
    assert parse_expression("(" * 100 + "1" + ")" * 100, {}) == 1


def test_error_str_format():
    err = SpecError("examples/bad.yaml", 5, "fingers[0].radius", "a number", "'r_x'", "use r_o")
    assert str(err) == "examples/bad.yaml:5: fingers[0].radius: expected a number; got 'r_x'\n  hint: use r_o"
    assert str(SpecError("a.yaml", None, "", "valid YAML")) == "a.yaml: top level: expected valid YAML"
