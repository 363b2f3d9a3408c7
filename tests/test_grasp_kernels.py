"""The generated grasp kernels (examples/four_fingers_sphere.yaml): numpy against CasADi, the
fingers' CFS equations against the closed form of docs/theory.md §5, and each finger's block of
the extended fields against the stratum kernels it is cut from.

References: the CasADi module is a separate rendering of the same IR (its own expression
graph, evaluated by CasADi); the CFS rows of order 2 are written here from THEORY §5
(``ḣ_i = v_i`` for the generators, ``ḣ_[gi,gj] = h_i v_j + v_[gi,gj]``).
"""

from pathlib import Path

import numpy as np
import pytest

from gen.runtime import load_kernels

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "generated" / "four_fingers_sphere"
N = 12


@pytest.fixture(scope="module")
def k():
    return load_kernels(FOLDER)


@pytest.fixture(scope="module")
def kc():
    return load_kernels(FOLDER, "casadi")


def random_states(k, rng, count=N):
    """States inside the domain: latitudes |u| < 1.2, longitudes and ψ anywhere, gaps in
    [0, 0.5], a random unit quaternion, a position in [−1, 1]³."""
    X = np.zeros((count, len(k.STATE)))
    for j, name in enumerate(k.STATE):
        if name.startswith(("u_", "u_o_")):
            X[:, j] = rng.uniform(-1.2, 1.2, count)
        elif name.startswith(("v_", "psi_")):
            X[:, j] = rng.uniform(-np.pi, np.pi, count)
        elif name.startswith("h_"):
            X[:, j] = rng.uniform(0, 0.5, count)
        elif name.startswith("p_"):
            X[:, j] = rng.uniform(-1, 1, count)
    iq = k.STATE.index("q_w")
    q = rng.standard_normal((count, 4))
    X[:, iq:iq + 4] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return X


def test_numpy_and_casadi_agree_on_every_grasp_kernel(k, kc):
    rng = np.random.default_rng(11)
    X = random_states(k, rng)
    defaults = np.array(list(k.PARAMS.values()))
    worst, checked = 0.0, set()
    for i, x in enumerate(X):
        p = defaults if i % 2 == 0 else defaults * rng.uniform(0.8, 1.2, len(defaults))
        for name in k.KERNELS:
            f_np, f_ca = getattr(k, name), getattr(kc, name)
            if name.startswith("phall_rhs"):
                size = f_ca.size1_in(0)
                h, v = rng.standard_normal(size), rng.standard_normal(size)
                a, b = f_np(h, v), f_ca(h, v)
            elif name == "rhs":
                u = rng.standard_normal(len(k.INPUTS))
                a, b = f_np(x, u, p), f_ca(x, u, p)
            else:
                a, b = f_np(x, p), f_ca(x, p)
            a = np.asarray(a, float)
            b = np.array(b, float).reshape(a.shape)
            worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a)))))
            checked.add(name)
    assert checked == set(k.KERNELS) and len(checked) > 50
    assert worst < 1e-12, worst


def test_finger_cfs_rows_are_theorys_order_two_rows(k):
    rng = np.random.default_rng(3)
    labels = k.FINGER_LIE["a"]["hall_basis"]
    assert labels == ["g1", "g2", "g3", "g4", "[g1,g2]", "[g1,g3]", "[g1,g4]", "[g2,g3]", "[g2,g4]", "[g3,g4]"]
    H, V = rng.standard_normal((20, 10)), rng.standard_normal((20, 10))
    expected = V.copy()
    for j, label in enumerate(labels[4:], start=4):
        a, b = (int(part[1:]) - 1 for part in label[1:-1].split(","))
        expected[:, j] += H[:, a] * V[:, b]
    np.testing.assert_allclose(k.phall_rhs_m4(H, V), expected, atol=1e-14)


def test_finger_fields_are_the_stratum_columns_on_the_fingers_rows(k):
    """finger_fields_<f>[:, j] is the stratum kernel's column of input j on f's five rows, and
    that column is zero on every other row (the planner flows it on those rows only)."""
    X = random_states(k, np.random.default_rng(5))
    for i, f in enumerate(k.FINGERS):
        block = k.finger_fields_a(X) if f == "a" else getattr(k, f"finger_fields_{f}")(X)
        info = k.FINGER_LIE[f]
        for j, label in enumerate(info["generators"]):
            stratum, _, name = label.rpartition(":")
            stratum = stratum or "S_B"
            G = getattr(k, f"vector_fields_{stratum}")(X)[..., k.STRATA[stratum]["inputs"].index(name)]
            np.testing.assert_allclose(block[..., j], G[:, 5 * i:5 * i + 5], atol=1e-14)
            others = np.delete(G, np.s_[5 * i:5 * i + 5], axis=1)
            assert np.all(others == 0), (f, label)
        bracket = info["basis"][-1]
        E = k.extended_fields(X)[..., k.EXTENDED_FIELDS.index(bracket)]
        np.testing.assert_allclose(block[..., -1], E[:, 5 * i:5 * i + 5], atol=1e-14)
