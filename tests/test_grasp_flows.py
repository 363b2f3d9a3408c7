"""Issue 11: the decoupling condition (seed 001 eq. (5)), the flow sequences (4) and (7) on the
generated four-finger kernels, and the t^(3/2) error of the bracket motion of eq. (11).

The *broken* case is a finger that does not leave along the normal: its lift field is
∂/∂h + g_{v_x} (it slides sideways, by eq. (9)'s v_x field, as it lifts). Its bracket with
the other fields of the lifted stratum is [g_{v_x}, ·], which is not zero on a sphere.
"""

from pathlib import Path

import numpy as np
import pytest

from gen.grasp import build_grasp_system
from gen.grasp.decoupling import decoupling, format_decoupling
from gen.planners.motions import bracket_flows
from gen.planners.strata import extended_rank, flow, flow_sequence, lift, stratum_field
from gen.runtime import load_kernels
from gen.spec import load_spec

pytestmark = pytest.mark.slow  # builds/derives for seconds per test: the full tier only

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "four_fingers_sphere.yaml"


@pytest.fixture(scope="module")
def gs():
    return build_grasp_system(load_spec(EXAMPLE))


@pytest.fixture(scope="module")
def k():
    return load_kernels(ROOT / "generated" / "four_fingers_sphere")


def broken_lift(gs, finger="a"):
    lifted = next(s for s in gs.strata if s.stratum.lifted == (finger,))
    return {finger: gs.lifts[finger] + lifted.column(f"v_x_{finger}")}


# -- (c) eq. (5) -------------------------------------------------------------------------------

def test_decoupling_holds_for_the_four_finger_sphere(gs):
    results = decoupling(gs)
    assert [(r.finger, r.source, r.stratum) for r in results] == [
        ("a", "S_B", "S_b_c_d"), ("b", "S_B", "S_a_c_d"), ("c", "S_B", "S_a_b_d"), ("d", "S_B", "S_a_b_c")]
    for r in results:
        assert r.holds and len(r.brackets) == 18 and all(b.proven for b in r.brackets), r
    text = format_decoupling(results)
    assert "finger a (S_B → S_b_c_d): holds — the lift commutes with all 18 fields of S_b_c_d" in text
    assert text.endswith("=> eq. (5) holds for every lift: the extended stratified system may use the "
                         "fields of the higher strata.")


def test_decoupling_fails_for_a_finger_that_slides_as_it_lifts(gs):
    results = {r.finger: r for r in decoupling(gs, lifts=broken_lift(gs))}
    assert not results["a"].holds and all(results[f].holds for f in "bcd")
    failing = {b.field for b in results["a"].brackets if not b.zero}
    # [g_vx, g_vx] = 0, and g_vx does not share a state with the object's pose or the other
    # fingers' contact coordinates, so those brackets vanish; sliding along y does not commute
    # with sliding along x on a sphere.
    assert "v_y_a" in failing and "v_x_a" not in failing and "v_z_a" not in failing
    assert all(not label.endswith(("_b", "_c", "_d")) and "_po_" not in label for label in failing)
    text = format_decoupling(tuple(results.values()))
    assert "finger a (S_B → S_b_c_d): FAILS for" in text and "[lift a, v_y_a] ≠ 0" in text
    assert text.endswith("=> eq. (5) fails for some lifts (above).")


# -- (d) eq. (4) against eq. (7) ------------------------------------------------------------------

X0_CONTACT = {"a": [0.2, 0.1, 0.3, 0.0, 0.4], "b": [-0.1, 0.3, -0.2, 1.6, -0.6],
              "c": [0.3, -0.2, 0.4, 3.0, 1.0], "d": [0.0, 0.4, -0.3, -1.7, 0.2]}
T1, T2, T4, T5 = 0.3, 0.5, 0.25, 0.6


def x0_of(k):
    x = np.zeros(len(k.STATE))
    for i, f in enumerate("abcd"):
        x[5 * i:5 * i + 5] = X0_CONTACT[f]
    x[k.STATE.index("q_w")] = 1.0
    return x


def moves(k):
    """g_{1,2} on S_b_c_d (a lifted) and g_{2,2} on S_a_c_d (b lifted): the lifted finger
    slides and turns while the object turns and an in-contact finger rolls."""
    g12 = stratum_field(k, "S_b_c_d", {"v_x_a": 1.0, "omega_x_a": 0.3, "omega_z_a": -0.4,
                                       "omega_po_z": 0.2, "omega_x_b": 0.5})
    g22 = stratum_field(k, "S_a_c_d", {"v_y_b": 0.8, "omega_y_b": 0.4, "omega_x_a": 0.3,
                                       "omega_po_x": -0.3})
    return g12, g22


def six_flows(lift_a, lift_b, g12, g22):
    """Eq. (4) in time order: lift a, move on S_b_c_d, lower a, lift b, move on S_a_c_d, lower b."""
    return [(lift_a, T1), (g12, T2), (lift_a, -T1), (lift_b, T4), (g22, T5), (lift_b, -T4)]


def test_six_flows_end_where_two_flows_do_when_eq5_holds(k):
    g12, g22 = moves(k)
    x0 = x0_of(k)
    end4, points = flow_sequence(six_flows(lift(k, "a"), lift(k, "b"), g12, g22), x0, states=True)
    end7 = flow_sequence([(g12, T2), (g22, T5)], x0)  # eq. (7) (the paper's t4 on g22 is t5)
    assert np.linalg.norm(end4 - end7) < 1e-10
    assert np.linalg.norm(end7 - x0) > 0.3  # it did move
    ia, ib = k.STATE.index("h_a"), k.STATE.index("h_b")
    assert points[2][ia] == pytest.approx(T1, abs=1e-12) and points[5][ib] == pytest.approx(T4, abs=1e-12)
    assert abs(end4[ia]) < 1e-12 and abs(end4[ib]) < 1e-12  # back on S_B


def test_six_flows_differ_from_two_flows_on_the_broken_case(k):
    g12, g22 = moves(k)
    x0 = x0_of(k)
    base_a, slide_a = lift(k, "a"), stratum_field(k, "S_b_c_d", {"v_x_a": 1.0})
    peel_a = lambda x: base_a(x) + slide_a(x)  # noqa: E731  (∂/∂h_a + g_{v_x_a})
    end4 = flow_sequence(six_flows(peel_a, lift(k, "b"), g12, g22), x0)
    end7 = flow_sequence([(g12, T2), (g22, T5)], x0)
    assert np.linalg.norm(end4 - end7) > 1e-3


# -- (d) eq. (11): the bracket motion's error is O(t^(3/2)) --------------------------------------

def finite_difference_bracket(G, x, h=1e-5):
    """[g1, g2](x) = Dg2 g1 − Dg1 g2 by central differences of the columns of G (independent of
    the generated bracket kernels)."""
    n = len(x)
    J = np.zeros((2, n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        J[:, :, j] = np.moveaxis((G(x + e) - G(x - e)) / (2 * h), -1, 0)
    g = G(x)
    return J[1] @ g[:, 0] - J[0] @ g[:, 1]


def test_bracket_motion_error_scales_as_t_to_the_three_halves():
    k = load_kernels(ROOT / "generated" / "sphere_on_sphere")
    x0 = np.array([0.3, -0.2, 0.1, 0.4, 0.7])
    G = k.vector_fields
    fields = [lambda x, i=i: G(x)[:, i] for i in range(2)]
    bracket = lambda x: finite_difference_bracket(G, x)  # noqa: E731
    ts = np.logspace(-3.5, -1.5, 6)
    errors = []
    for t in ts:
        steps = [(fields[i], tau) for i, tau in bracket_flows((0, 1), t)]
        assert [i for i, _ in bracket_flows((0, 1), t)] == [0, 1, 0, 1]
        end = flow_sequence(steps, x0)
        errors.append(np.linalg.norm(end - flow(bracket, x0, t, rtol=1e-12, atol=1e-15)))
    slope = np.polyfit(np.log(ts), np.log(errors), 1)[0]
    assert abs(slope - 1.5) < 0.1, (slope, errors)
    # and the motion does go along the bracket: the displacement is ~ t [g1, g2]
    assert np.linalg.norm(flow_sequence([(fields[i], tau) for i, tau in bracket_flows((0, 1), ts[0])], x0)
                          - x0) > 0.5 * ts[0] * np.linalg.norm(bracket(x0))


def test_analyze_reports_strata_and_decoupling_in_words(capsys):
    import cli

    assert cli.main(["analyze", str(EXAMPLE), "-q"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # -q: no progress
    out = captured.out
    assert out.startswith("four_fingers_sphere: 4 fingers, 31 states, 5 allowed strata "
                          "(min_contacts = 3, friction μ = mu = 0.8):\n  S_B: in contact a, b, c, d")
    assert "  S_b_c_d: in contact b, c, d; lifted: a; 18 inputs" in out
    assert out.count("): holds — the lift commutes with all 18 fields") == 4
    assert out.rstrip().endswith("26 fields — 14 of S_B, 8 of higher strata, 4 brackets (fictitious inputs); "
                                 "rank 26 of 26 (dim of S_B) at 20 sample states: they span the bottom "
                                 "stratum (LARC holds there).")


# -- eq. (14): the extended stratified system on S_B -------------------------------------------

def rotation_path(k, samples=7):
    """A nominal path on S_B: the object turns 60° about (−1, 1, 1) while the contact
    coordinates move linearly between two hand-picked sets (gaps 0)."""
    axis = np.array([-1.0, 1.0, 1.0]) / np.sqrt(3)
    start, end = x0_of(k), x0_of(k)
    end[:20] += np.tile([0.1, -0.2, 0.15, 0.3, -0.4], 4)
    iq = k.STATE.index("q_w")
    for s in np.linspace(0, 1, samples):
        x = (1 - s) * start + s * end
        half = s * np.pi / 6
        x[iq:iq + 4] = [np.cos(half), *(np.sin(half) * axis)]
        yield x


def test_extended_system_spans_the_bottom_stratum_along_a_path(k):
    """dim T S_B = 6 (the object's pose) + 5 × 4 (contact coordinates) = 26, counted by hand;
    S_B's 14 fields and the 8 sliding fields of the higher strata give 22 — the four brackets
    [omega_x_i, omega_y_i] (fictitious inputs) supply the contact angles."""
    assert k.EXTENDED_DIMENSION == 26 and k.EXTENDED_REAL == 22 and len(k.EXTENDED_FIELDS) == 26
    assert k.EXTENDED_FIELDS[14:16] == ["S_b_c_d:v_x_a", "S_b_c_d:v_y_a"]
    assert k.EXTENDED_FIELDS[22] == "[omega_x_a,omega_y_a]"
    for x in rotation_path(k):
        rank, smallest = extended_rank(k, x)
        assert rank == 26 and smallest > 1e-3, (rank, smallest)
        assert extended_rank(k, x, columns=range(22))[0] == 22


def test_extended_bracket_columns_match_finite_differences(k):
    x = next(rotation_path(k))
    B = k.extended_fields(x)
    labels = k.STRATA["S_B"]["inputs"]
    for i, finger in enumerate("abcd"):
        cols = [labels.index(f"omega_x_{finger}"), labels.index(f"omega_y_{finger}")]
        expected = finite_difference_bracket(lambda y: k.vector_fields_S_B(y)[:, cols], x)
        np.testing.assert_allclose(B[:, 22 + i], expected, atol=1e-8)


# -- (d) eqs. (4) and (7) with two fingers lifted at once ----------------------------------------

@pytest.fixture(scope="module")
def gs2(tmp_path_factory):
    """The example with ``min_contacts: 2``: strata with two soft fingers lifted (S_c_d, ...)."""
    text = EXAMPLE.read_text().replace("min_contacts: 3", "min_contacts: 2")
    path = tmp_path_factory.mktemp("two_lifted") / "four_fingers_two_lifted.yaml"
    path.write_text(text.replace("name: four_fingers_sphere", "name: four_fingers_two_lifted"))
    return build_grasp_system(load_spec(path))


def sympy_field(gs, stratum, weights):
    """Σ weights[label] · column of ``stratum`` as a numpy function of x, lambdified from the
    sympy system (not the generated kernels)."""
    import sympy

    s = gs.stratum(stratum)
    column = sympy.zeros(gs.n, 1)
    for label, w in weights.items():
        column += w * s.column(label)
    params = {sym: sympy.Float(v) for sym, v in gs.params.items()}
    f = sympy.lambdify([gs.states], list(gs.contacts.concrete(column).subs(params)), "numpy")
    return lambda x: np.array(f(x), dtype=float)


def test_overlapping_lifts_of_two_fingers_end_where_the_moves_alone_do(gs2):
    """Lift a, move on S_b_c_d, lift b, move on S_c_d (a and b both lifted), lower a, move on
    S_a_c_d, lower b — eq. (4) with the two lifts overlapping — ends where the three moves alone
    (eq. (7)) end, because each lift commutes with every field of the strata it lifts to; a
    finger that slides as it lifts breaks it."""
    names = [s.name for s in gs2.strata]
    assert "S_c_d" in names and gs2.stratum("S_c_d").stratum.lifted == ("a", "b")
    ia, ib = gs2.states.index(gs2.gap("a")), gs2.states.index(gs2.gap("b"))
    lift_a = lambda x: np.eye(gs2.n)[ia]  # noqa: E731
    lift_b = lambda x: np.eye(gs2.n)[ib]  # noqa: E731
    g1 = sympy_field(gs2, "S_b_c_d", {"v_x_a": 1.0, "omega_z_a": -0.4, "omega_po_z": 0.2, "omega_x_b": 0.5})
    g2 = sympy_field(gs2, "S_c_d", {"v_y_a": 0.7, "v_x_b": -0.6, "omega_x_b": 0.3, "omega_y_c": 0.4,
                                     "omega_po_x": -0.3})
    g3 = sympy_field(gs2, "S_a_c_d", {"v_y_b": 0.8, "omega_y_a": 0.4, "omega_x_d": -0.3})
    x0 = np.zeros(gs2.n)
    for i, f in enumerate("abcd"):
        x0[5 * i:5 * i + 5] = X0_CONTACT[f]
    x0[[s.name for s in gs2.states].index("q_w")] = 1.0

    def sequence(up_a):
        return [(up_a, 0.3), (g1, 0.4), (lift_b, 0.2), (g2, 0.5), (up_a, -0.3), (g3, 0.45), (lift_b, -0.2)]

    end4, points = flow_sequence(sequence(lift_a), x0, states=True)
    end7 = flow_sequence([(g1, 0.4), (g2, 0.5), (g3, 0.45)], x0)
    assert np.linalg.norm(end4 - end7) < 1e-10 and np.linalg.norm(end7 - x0) > 0.3
    assert points[3][ia] == pytest.approx(0.3, abs=1e-12) and points[3][ib] == pytest.approx(0.2, abs=1e-12)
    assert abs(end4[ia]) < 1e-12 and abs(end4[ib]) < 1e-12
    slide_a = sympy_field(gs2, "S_b_c_d", {"v_x_a": 1.0})
    peel_a = lambda x: lift_a(x) + slide_a(x)  # noqa: E731
    assert np.linalg.norm(flow_sequence(sequence(peel_a), x0) - end7) > 1e-3
