"""The hybrid time-stepping simulator (gen.planners.hybrid) on push_block, and `nhgen simulate`.

Checks that do not trust the simulator's own bookkeeping: the block's Newton equations written
out here against the recorded forces and velocities (the hand pushes the block down with
F_n1 and drags it with −F_t1, the floor holds it with F_n2 and F_t2), the joint limit as a
one-sided constraint, and Lemke against projected Gauss–Seidel over the whole run.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from conftest import ROOT, run_cli, subprocess_env
from gen.pipeline import generate
from gen.planners.hybrid import BlockEvaluator, SimulationError, simulate_task, step
from gen.planners.lcp import APART, SLIP_NEG, SLIP_POS, STICK
from gen.runtime import load_kernels, planner_kernels

EXAMPLE = ROOT / "examples" / "push_block.yaml"
FOLDER = ROOT / "generated" / "push_block"


@pytest.fixture(scope="module")
def k():
    return load_kernels(FOLDER)


@pytest.fixture(scope="module")
def run(k):
    return simulate_task(k)


def test_push_block_reaches_the_goal_switching_modes(run):
    assert run.failure is None
    assert np.all(np.abs(run.error) <= 0.01)
    by_phase = {}
    for phase, modes in zip(run.phase, run.modes):
        by_phase.setdefault(phase, []).append(tuple(modes[:2]))
    # sliding the hand over the block: the hand slips forward (+x), the block sticks
    slide = by_phase["slide"]
    assert sum(m == (SLIP_POS, STICK) for m in slide) > len(slide) / 2
    # dragging toward the base: the hand sticks, the block slips backward (−x)
    drag = by_phase["drag"]
    assert sum(m == (STICK, SLIP_NEG) for m in drag) > len(drag) / 2
    assert max(run.residuals) <= 1e-10


def test_block_obeys_newton_with_the_recorded_forces(k, run):
    """m_o Δẋ/Δt = −F_t1 + F_t2 and m_o Δẏ/Δt = −F_n1 + F_n2 − m_o g; Coulomb at the floor."""
    m_o, g, dt, mu2 = k.PARAMS["m_o"], k.PARAMS["g"], k.PARAMS["dt"], k.PARAMS["mu_block_floor"]
    X, F = run.x, run.F
    m = len(k.CONTACTS)
    acc = (X[1:, 6:8] - X[:-1, 6:8]) / dt
    np.testing.assert_allclose(m_o * acc[:, 0], -F[:, m + 0] + F[:, m + 1], atol=1e-9)
    np.testing.assert_allclose(m_o * acc[:, 1], -F[:, 0] + F[:, 1] - m_o * g, atol=1e-9)
    assert np.all(np.abs(F[:, m + 1]) <= mu2 * F[:, 1] + 1e-9)
    sliding = np.array([modes[1] in (SLIP_POS, SLIP_NEG) for modes in run.modes])
    np.testing.assert_allclose(np.abs(F[sliding, m + 1]), mu2 * F[sliding, 1], rtol=1e-9)
    # the block stays on the floor: y_o = h/2 throughout
    np.testing.assert_allclose(X[:, 3], k.PARAMS["h_o"] / 2, atol=1e-9)


def test_joint_limit_is_a_one_sided_constraint(k):
    """q1 = 1.6 − 1e-3 moving up at 2 rad/s with the hand above the block: the step ends
    exactly on the limit (gap + Δt v_n = 0), the limit pushes, the other contacts are apart."""
    x = np.array([1.6 - 1e-3, -2.0, 0.2, 0.168, 2.0, 0.0, 0.0, 0.0])
    p = np.array(list(k.PARAMS.values()))
    gravity = k.arm_gravity(x, p)
    x1, report = step(k, x, gravity, p)
    assert report.modes[k.CONTACTS.index("q1_max")] == STICK
    assert report.modes[k.CONTACTS.index("hand_block")] == APART
    assert report.F[k.CONTACTS.index("q1_max")] > 0
    assert x1[0] == pytest.approx(1.6, abs=1e-12)
    assert x1[0] <= 1.6 + 1e-12


def test_lemke_and_pgs_simulate_the_same_run(k, run):
    other = simulate_task(k, method="pgs")
    assert other.modes == run.modes
    np.testing.assert_allclose(other.x, run.x, atol=1e-7)


def test_a_painleve_step_stops_the_simulation_with_the_reason(k):
    """μ = 5 at the hand: when the hand lands, K_nn − μ|K_nt| < 0 for that contact (checked
    here on the generated K), and the run stops there instead of picking one answer."""
    values = dict(k.PARAMS, mu_hand_block=5.0)
    p = np.array(list(values.values()))
    r = simulate_task(k, p=p)
    assert r.failure is not None and "painleve" in r.failure and "(approach)" in r.failure
    x = r.x[-1]  # the state of the refused step
    K = k.step_matrix(x, p)
    m = len(k.CONTACTS)
    assert K[0, 0] - 5.0 * abs(K[0, m]) <= 0
    assert K[0, 0] - 0.6 * abs(K[0, m]) > 0  # the spec's μ = 0.6 is fine there
    assert len(r.modes) == len(r.x) - 1 > 0


class _SingleKernels:
    """push_block's module with ``step_blocks`` assembled from the nine separate kernels (M⁻¹
    by numpy's inverse of mass_matrix): the simulator's fused path against them."""

    def __init__(self, k):
        self._k = k

    def __getattr__(self, name):
        return getattr(self._k, name)

    def step_blocks(self, x, p):
        k = self._k
        parts = [np.linalg.inv(k.mass_matrix(x, p)), k.bias(x, p), k.contact_jacobian(x, p), k.jdot_nu(x, p),
                 k.gaps(x, p), k.face_coordinates(x, p), k.hand(x, p), k.hand_jacobian(x, p), k.arm_gravity(x, p)]
        return np.concatenate([np.ravel(a) for a in parts])


def test_the_fused_kernel_simulates_the_run_of_the_single_kernels(k, run):
    single = simulate_task(_SingleKernels(k))
    assert single.modes == run.modes and single.phase == run.phase and single.events == run.events
    np.testing.assert_allclose(single.x, run.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(single.F, run.F, rtol=0, atol=1e-9)


def test_a_state_where_the_model_is_not_finite_is_reported(k):
    p = np.array(list(k.PARAMS.values()))
    x = np.array([0.5, -1.0, 1.2, 0.168, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(SimulationError, match="not finite"):
        step(k, x, np.zeros(2), p)


@pytest.mark.slow
def test_compiled_kernels_simulate_the_same_run_bound_to_one_point(tmp_path, monkeypatch, run):
    """The C module's step_blocks through ``k.point`` (a ctypes call a step): the same run."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("this test builds the C kernels with gcc, which is not on PATH")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", gcc)
    folder = tmp_path / "push_block"
    folder.mkdir()
    for name, text in generate(EXAMPLE, backends=("numpy", "c")).files.items():
        (folder / name).write_text(text, encoding="utf-8")
    choice = planner_kernels(folder, "c")
    assert choice.backend == "c"
    blocks = BlockEvaluator(choice.module, None)
    assert blocks._bound is not None  # the bound single-point path, not the numpy fallback
    c = simulate_task(choice.module)
    assert c.modes == run.modes
    np.testing.assert_allclose(c.x, run.x, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_simulate_cli(tmp_path):
    out, plot = tmp_path / "push.json", tmp_path / "push.png"
    r = run_cli("simulate", EXAMPLE, "-q", "--out", out, "--plot", plot)
    assert r.returncode == 0, r.stderr
    assert "modes (hand_block/block_floor)" in r.stdout and "stick/slip-" in r.stdout
    data = json.loads(out.read_text())
    assert data["schema"] == "nhgen.simulate/1" and data["contacts"][:2] == ["hand_block", "block_floor"]
    assert len(data["steps"]) > 100 and data["failure"] is None
    assert plot.stat().st_size > 10_000
    r = run_cli("simulate", ROOT / "examples" / "sphere_on_plane.yaml", "-q", "--out", tmp_path / "x.json")
    assert r.returncode == 2 and "does not apply" in r.stderr
    notask = tmp_path / "notask.yaml"
    text = EXAMPLE.read_text()
    notask.write_text(text[: text.index("  task:")])
    r = run_cli("simulate", notask, "-q", "-o", tmp_path / "gen", "--out", tmp_path / "y.json")
    assert r.returncode == 2 and "no contact_dynamics.task" in r.stderr
    sticky = tmp_path / "sticky.yaml"
    sticky.write_text(text.replace("face: top, mu: 0.6", "face: top, mu: 5"))
    r = run_cli("simulate", sticky, "-q", "-o", tmp_path / "gen", "--out", tmp_path / "z.json")
    assert r.returncode == 1 and "painleve" in r.stderr and "Painlevé-type" in r.stderr
    assert json.loads((tmp_path / "z.json").read_text())["failure"].startswith("step 16")


def test_saved_figures_carry_no_version_or_date_stamps(tmp_path):
    """gen.planners.figures.save_figure: two saves of the same figure are the same bytes, in
    each format matplotlib would otherwise stamp, and name neither matplotlib's version nor
    today's date."""
    import datetime

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gen.planners.figures import save_figure

    stamps = (matplotlib.__version__.encode(), datetime.date.today().isoformat().encode(),
              datetime.date.today().strftime("%Y%m%d").encode())
    for suffix in (".png", ".pdf", ".svg"):
        written = []
        for i in range(2):
            fig, ax = plt.subplots()
            ax.plot([0, 1, 2], [1, 0, 1], label="a")
            ax.legend()
            save_figure(fig, tmp_path / f"f{i}{suffix}")
            plt.close(fig)
            written.append((tmp_path / f"f{i}{suffix}").read_bytes())
        assert written[0] == written[1], suffix
        assert not any(stamp in written[0] for stamp in stamps), suffix


@pytest.mark.slow
def test_simulate_plot_is_the_same_bytes_under_two_hash_seeds(tmp_path):
    """The README's figure is rewritten byte for byte: `nhgen simulate --plot` under two
    PYTHONHASHSEEDs, a modest PNG at dpi 100 (1100 × 420 pixels)."""
    written = []
    for seed in ("0", "1"):
        plot = tmp_path / f"push{seed}.png"
        r = run_cli("simulate", EXAMPLE, "-q", "--out", tmp_path / f"push{seed}.json", "--plot", plot,
                    env=subprocess_env(PYTHONHASHSEED=seed))
        assert r.returncode == 0, r.stderr
        written.append(plot.read_bytes())
    assert written[0] == written[1]
    assert 10_000 < len(written[0]) < 200_000
    assert written[0][16:24] == (1100).to_bytes(4, "big") + (420).to_bytes(4, "big")  # IHDR width, height
