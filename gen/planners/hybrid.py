"""Hybrid time-stepping on generated contact-dynamics kernels (Robotics 2010, chapter A, §4–5).

    from gen.runtime import load_kernels
    from gen.planners.hybrid import step, simulate_task
    k = load_kernels("generated/push_block")    # or planner_kernels(folder, "c").module
    x1, report = step(k, x0, tau, p)             # one Euler step through the friction LCP
    result = simulate_task(k)                    # the spec's task: PD law with a desired force

Per state the simulator makes one kernel call, ``step_blocks`` (M⁻¹, h, J, J̇ν, gaps, face
coordinates, hand kinematics; :class:`BlockEvaluator`, bound once to its buffers through
``k.point`` on a compiled module), and forms ``K = J M⁻¹ Jᵀ Δt``, ``b = J ν + (J M⁻¹ (τ̄ − h)
+ J̇ν) Δt`` and ``ν⁺`` from them: along one trajectory a kernel's per-call cost, not its
arithmetic, is what a step pays.

One step (eq. (49) with Stewart–Trinkle's gap term): the contacts whose point lies on its face
(``0 ≤ s ≤ FACE_LENGTH``; ground contacts and joint limits always) are the candidates; the
LCP is solved on a set S of them (those touching or closing, grown until no other candidate
would be crossed), on ``K_SS`` and ``b_S + (gap_S/Δt, 0)`` (so ``gap + Δt v_n(t+Δt) ≥ 0``: a contact at a distance
closes exactly when it would be crossed), then ``ν⁺ = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F)`` and
``ξ⁺ = ξ + Δt ν⁺`` (semi-implicit Euler). Every step reports the mode of every contact
(``stick``, ``slip+``, ``slip-``, ``apart``; inactive contacts are ``apart``); a solver
failure raises :class:`gen.planners.lcp.LCPError` naming the reason, a state where the model
is not finite :class:`SimulationError`; :func:`simulate_task` stops there and says which step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .lcp import APART, LCPError, solve_contacts


class SimulationError(RuntimeError):
    """A step that cannot be taken: the contact model is not finite at its state."""


@dataclass(frozen=True)
class StepReport:
    """One step: ``F`` (2m,) contact forces (normal, tangential; zeros for inactive contacts),
    ``modes`` (m,), ``active`` (m bools), ``iterations`` of the solver."""

    F: np.ndarray
    modes: tuple
    active: tuple
    iterations: int
    residual: float


def _params(k, p):
    return np.array(list(k.PARAMS.values()), float) if p is None else np.asarray(p, float)


def mu_of(k, p) -> np.ndarray:
    """μ per contact (0 for the frictionless joint limits), (m,)."""
    names = list(k.PARAMS)
    return np.array([0.0 if name is None else p[names.index(name)] for name in k.MU])


def active_contacts(k, x, p) -> np.ndarray:
    """The contacts whose point lies on its face (ground contacts: always), (m,) bools."""
    s = np.asarray(k.face_coordinates(x, p))
    length = np.asarray(k.FACE_LENGTH, float)
    return (length <= 0) | ((s >= 0) & (s <= length))


class StateBlocks:
    """The module's ``step_blocks`` at one state, split by ``STEP_BLOCKS`` (views of one flat
    array): attributes ``Minv`` (N, N), ``h`` (N), ``J`` (2m, N), ``Jdot_nu`` (2m), ``gaps`` (m),
    ``face`` (m) and, with an arm, ``hand`` (4), ``hand_jacobian`` (2, n), ``arm_gravity`` (n)."""

    def __init__(self, flat, layout):
        for name, start, stop, shape in layout:
            setattr(self, name, flat[start:stop].reshape(shape))


class BlockEvaluator:
    """``step_blocks`` of module ``k`` at parameters ``p`` (P,), one state at a time, the last
    state's blocks kept (the controller and the step ask for the same state); also the
    per-module constants a step needs (``mu`` (m,), ``dt``, ``on_face``).

    A simulation evaluates one state per step, where a vectorised numpy kernel costs its
    per-call overhead and a compiled one its ctypes call: one fused kernel a step instead
    of nine, bound once to its buffers (``k.point``) when the module is compiled."""

    def __init__(self, k, p):
        if not hasattr(k, "step_blocks"):
            raise ValueError("the kernels have no step_blocks: regenerate the folder with `nhgen generate`")
        self.p = p = _params(k, p)
        layout, start = [], 0
        for name, shape in k.STEP_BLOCKS:
            size = int(np.prod(shape, dtype=int))
            layout.append((name, start, start + size, tuple(shape)))
            start += size
        self.layout = tuple(layout)
        self.mu = mu_of(k, p)
        self.dt = float(p[list(k.PARAMS).index(k.DT)])
        self._length = np.asarray(k.FACE_LENGTH, float)
        self._bound = None
        compiled = getattr(k, "compiled", None)
        if callable(getattr(k, "point", None)) and callable(compiled) and compiled():
            self._bound = k.point("step_blocks", p)
        self._kernel = k.step_blocks
        self._key, self._value = None, None

    def on_face(self, s) -> np.ndarray:
        """Which contacts' points lie on their face, given the face coordinates ``s`` (m,)."""
        return (self._length <= 0) | ((s >= 0) & (s <= self._length))

    def at(self, x) -> StateBlocks:
        """The blocks at state ``x`` (2N,); a non-finite entry raises :class:`SimulationError`."""
        key = x.tobytes()
        if key != self._key:
            if self._bound is not None:
                self._bound.inputs[0][...] = x
                self._bound.run()
                flat = self._bound.out.copy()
            else:
                flat = np.asarray(self._kernel(x, self.p), float)
            if not np.isfinite(flat).all():
                raise SimulationError(f"the contact model is not finite at x = {x.tolist()}")
            self._key, self._value = key, StateBlocks(flat, self.layout)
        return self._value


CONTACT_MARGIN = 1e-6  # [m or rad]: a gap this small counts as touching


def step(k, x, tau, p=None, method: str = "lemke", blocks: BlockEvaluator | None = None) -> tuple[np.ndarray, StepReport]:
    """One time step from state ``x`` (2N,) under torques ``tau`` (n,; ignored without an arm).

    ``blocks``: a :class:`BlockEvaluator` of ``k`` at the same ``p`` to reuse (a simulation
    makes one); K = J M⁻¹ Jᵀ Δt, b = J ν + (J M⁻¹ (τ̄ − h) + J̇ν) Δt and
    ν⁺ = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F) are formed here from the state's blocks."""
    blocks = blocks or BlockEvaluator(k, p)
    x = np.asarray(x, float)
    m = len(k.CONTACTS)
    N = x.shape[0] // 2
    dt, mu = blocks.dt, blocks.mu
    at = blocks.at(x)
    J, Minv = at.J, at.Minv
    force = -at.h.copy()
    force[:k.N_ARM] += np.asarray(tau, float) if k.N_ARM else 0.0
    JM = J @ Minv
    K = (JM @ J.T) * dt
    b = J @ x[N:] + (JM @ force + at.Jdot_nu) * dt
    candidates = blocks.on_face(at.face)
    gaps = at.gaps
    # Solve on the contacts that touch or would close without forces, then add any other
    # candidate the forces would drive through (gap + Δt v_n < 0) and solve again: the final
    # answer is complementary for every candidate, with a smaller LCP in the usual case.
    chosen = candidates & ((gaps <= CONTACT_MARGIN) | (gaps + dt * b[:m] <= 0))
    for _ in range(m + 1):
        idx = np.flatnonzero(chosen)
        rows = np.concatenate([idx, m + idx])
        b_S = b[rows] + np.concatenate([gaps[idx] / dt, np.zeros(len(idx))])
        solution = solve_contacts(K[np.ix_(rows, rows)], b_S, mu[idx], method)
        if not solution.ok:
            raise LCPError(solution.status, solution.reason)
        F = np.zeros(2 * m)
        F[rows] = solution.F
        v_n = K[:m] @ F + b[:m]
        crossing = candidates & ~chosen & (gaps + dt * v_n < -1e-12 * (1 + np.abs(b).max()))
        if not crossing.any():
            break
        chosen |= crossing
    modes = [APART] * m
    for j, i in enumerate(idx):
        modes[i] = solution.modes[j]
    nu = x[N:] + dt * (Minv @ (force + J.T @ F))
    x_next = np.concatenate([x[:N] + dt * nu, nu])
    return x_next, StepReport(F, tuple(modes), tuple(bool(a) for a in candidates), solution.iterations,
                              solution.residual)


# -- the spec's task -----------------------------------------------------------------------------

@dataclass
class SimulationResult:
    """A simulated task: ``t`` (T+1,), ``x`` (T+1, 2N) states, ``tau`` (T, n) applied torques,
    ``F`` (T, 2m), ``modes`` (T, m), ``phase`` (T,) the controller's phase per step, ``xl``
    (T+1, 2) the body's x and the hand's face coordinate l, ``goal`` (2,), ``error`` (2,) the
    final (x, l) minus the goal, ``events`` (text), ``failure`` (None or the reason the
    simulation stopped), ``seconds`` of CPU time."""

    contacts: tuple
    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    F: np.ndarray
    modes: list
    phase: list
    xl: np.ndarray
    goal: np.ndarray
    events: list = field(default_factory=list)
    failure: str | None = None
    seconds: float = 0.0
    method: str = "lemke"
    kinds: tuple = ()
    residuals: list = field(default_factory=list)  # the LCP's complementarity residual per step

    @property
    def shown(self) -> list[int]:
        """The contacts that are not joint limits (whose modes the summary and plot show)."""
        return [i for i, kind in enumerate(self.kinds or ("",) * len(self.contacts)) if kind != "joint_limit"]

    @property
    def friction_contacts(self) -> tuple:
        return tuple(self.contacts[i] for i in self.shown)

    @property
    def error(self) -> np.ndarray:
        return self.xl[-1] - self.goal

    def mode_counts(self) -> dict:
        """Steps per mode combination, e.g. ``{"stick/slip+": 40, ...}``, in first-seen order."""
        counts: dict = {}
        for modes in self.modes:
            key = "/".join(modes[i] for i in self.shown)
            counts[key] = counts.get(key, 0) + 1
        return counts

    def summary(self, name: str) -> list[str]:
        ex, el = self.error
        lines = [f"{name}: {len(self.modes)} steps of {self.t[1] - self.t[0] if len(self.t) > 1 else 0:g} s "
                 f"({self.t[-1]:.2f} s simulated, {self.method}), contacts {', '.join(self.contacts)}",
                 f"  final x = {self.xl[-1, 0]:.4f} m, l = {self.xl[-1, 1]:.4f} m; goal ({self.goal[0]:.4f}, "
                 f"{self.goal[1]:.4f}); error ({ex:+.4f}, {el:+.4f}) m",
                 "  modes (" + "/".join(self.friction_contacts) + "): "
                 + ", ".join(f"{key} {n}" for key, n in self.mode_counts().items())]
        for i, name in enumerate(self.contacts):
            if i not in self.shown:
                held = sum(modes[i] != APART for modes in self.modes)
                if held:
                    lines.append(f"  joint limit {name} held the arm in {held} steps")
        for event in self.events:
            lines.append(f"  {event}")
        if self.failure:
            lines.append(f"  stopped: {self.failure}")
        return lines

    def as_json(self, name: str) -> dict:
        return {
            "schema": "nhgen.simulate/1", "spec": name, "method": self.method, "contacts": list(self.contacts),
            "dt": float(self.t[1] - self.t[0]) if len(self.t) > 1 else None,
            "goal": self.goal.tolist(), "final": self.xl[-1].tolist(), "error": self.error.tolist(),
            "failure": self.failure, "events": self.events, "cpu_seconds": self.seconds,
            "steps": [{"t": float(self.t[i]), "phase": self.phase[i], "modes": list(self.modes[i]),
                       "F": self.F[i].tolist(), "tau": self.tau[i].tolist(), "x": self.x[i + 1].tolist()}
                      for i in range(len(self.modes))],
        }


class PushController:
    """Eq. (58): ``τ = J_qᵀ (K_P (p_d − p) − K_D ṗ + F_d) + g_q(q)``, clipped to the torque
    limits, with the hand's reference ``p_d`` and desired force ``F_d`` (the hand's force on
    the body: ``−press`` along the face normal) set per phase (``approach``, ``drag``:
    the body follows the hand, ``slide``: the hand moves over the body, ``hold``)."""

    def __init__(self, k, p, task, blocks: BlockEvaluator | None = None):
        self.k, self.p, self.task = k, p, task
        self.blocks = blocks or BlockEvaluator(k, p)
        self.contact = list(k.CONTACTS).index(task["contact"])
        self.tau_min = np.array([-np.inf if v is None else v for v in k.TAU_MIN])
        self.tau_max = np.array([np.inf if v is None else v for v in k.TAU_MAX])
        self.saturated = 0

    def torque(self, x, p_d, press):
        at = self.blocks.at(x)
        hand = at.hand
        F_d = np.array([0.0, -press])
        f = self.task["kp"] * (p_d - hand[:2]) - self.task["kd"] * hand[2:] + F_d
        tau = at.hand_jacobian.T @ f + at.arm_gravity
        clipped = np.clip(tau, self.tau_min, self.tau_max)
        self.saturated += bool((clipped != tau).any())
        return clipped


def _face_point(k, at: StateBlocks, contact, l):
    """The point of ``contact``'s face at face coordinate ``l`` (a box's top face: ``(x_o − w/2 + l,
    y_o + h/2)``), from the hand's position and face coordinate (the face is straight), given
    the state's blocks ``at``."""
    hand = at.hand[:2]
    s = at.face[contact]
    gap = at.gaps[contact]
    # s and gap are the hand's coordinates in the face frame (t, n); the face is axis-aligned.
    J = at.J
    m = len(k.CONTACTS)
    n = k.N_ARM
    # the body part of the contact rows: −n and −t (the body's velocity enters with a minus)
    normal, tangent = -J[contact, n:n + 2], -J[m + contact, n:n + 2]
    return hand + (l - s) * tangent - gap * normal


def simulate_task(k, p=None, method: str = "lemke", task=None, tol: float = 0.005, rounds: int = 3) -> SimulationResult:
    """Run the spec's task (``k.TASK``, or ``task``): approach the face at ``l``, then up to
    ``rounds`` rounds of *slide* (hand slips, body sticks: Δl) and *drag* (hand sticks,
    body slides: Δx) toward the goal, each a ramp at the task's speed followed by 0.3 s of
    settling; stops when both errors are within ``tol`` or after ``max_steps`` steps."""
    p = _params(k, p)
    task = dict(k.TASK if task is None else task)
    if not k.N_ARM:
        raise ValueError("simulate_task needs a module with an arm (hand kernels)")
    started = time.process_time()
    names = list(k.PARAMS)
    dt = p[names.index(k.DT)]
    x = np.array(list(task["arm"][: k.N_ARM]) + list(task["body"][: len(task["body"]) // 2])
                 + list(task["arm"][k.N_ARM:]) + list(task["body"][len(task["body"]) // 2:]), float)
    blocks = BlockEvaluator(k, p)
    ctrl = PushController(k, p, task, blocks)
    c = ctrl.contact
    goal = np.array(task["goal"], float)
    n, m = k.N_ARM, len(k.CONTACTS)
    body_x = n  # index of x_o in the state
    xs, taus, Fs, modes, phases, residuals = [x], [], [], [], [], []
    events: list = []
    failure = None
    press_drag, press_slide = task["press"]
    settle = int(round(0.3 / dt))

    def xl(state):
        return np.array([state[body_x], blocks.at(state).face[c]])

    xls = [xl(x)]

    def run(phase, start, delta, press, ramp_steps):
        nonlocal x, failure
        for i in range(ramp_steps + settle):
            if len(taus) >= task["max_steps"]:
                failure = failure or f"max_steps ({task['max_steps']}) reached"
                return False
            s = min(1.0, (i + 1) / max(ramp_steps, 1))
            target = start + s * delta
            tau = ctrl.torque(x, target, press)
            try:
                x_next, report = step(k, x, tau, p, method, blocks)
            except (LCPError, SimulationError) as err:
                failure = f"step {len(taus) + 1} ({phase}): {err}"
                return False
            x = x_next
            xs.append(x)
            xls.append(xl(x))  # (the blocks at x are the controller's next)
            taus.append(tau)
            Fs.append(report.F)
            modes.append(report.modes)
            phases.append(phase)
            residuals.append(report.residual)
        return True

    # approach: from the start pose to the face point at l, pressing lightly
    target = _face_point(k, blocks.at(x), c, task["l"])
    hand0 = blocks.at(x).hand[:2]
    steps = int(np.ceil(np.linalg.norm(target - hand0) / (task["speed"] * dt)))
    ok = run("approach", hand0, target - hand0, press_slide, steps)
    for _ in range(rounds if ok else 0):
        err = goal - xl(x)
        if np.all(np.abs(err) <= tol):
            break
        if abs(err[1]) > tol:  # slide first: dragging at the goal's l keeps the arm inside its joint limits
            hand = _face_point(k, blocks.at(x), c, xl(x)[1])
            steps = int(np.ceil(abs(err[1]) / (task["speed"] * dt)))
            if not run("slide", hand, np.array([err[1], 0.0]), press_slide, steps):
                break
        err = goal - xl(x)
        if abs(err[0]) > tol:
            hand = _face_point(k, blocks.at(x), c, xl(x)[1])
            steps = int(np.ceil(abs(err[0]) / (task["speed"] * dt)))
            if not run("drag", hand, np.array([err[0], 0.0]), press_drag, steps):
                break
    q = np.array(xs)[:, :n]
    for j, (lo, hi) in enumerate(zip(k.Q_MIN, k.Q_MAX)):
        if lo is not None and (q[:, j] < lo - 1e-9).any():
            events.append(f"joint {j + 1} below its limit {lo:g} rad (min {q[:, j].min():.4f})")
        if hi is not None and (q[:, j] > hi + 1e-9).any():
            events.append(f"joint {j + 1} above its limit {hi:g} rad (max {q[:, j].max():.4f})")
    if ctrl.saturated:
        events.append(f"torque limits clipped the PD law in {ctrl.saturated} steps")
    X = np.array(xs)
    T = len(taus)
    return SimulationResult(tuple(k.CONTACTS), dt * np.arange(T + 1), X,
                            np.array(taus).reshape(T, n), np.array(Fs).reshape(T, 2 * m), modes, phases,
                            np.array(xls), goal, events, failure,
                            time.process_time() - started, method, tuple(k.CONTACT_KINDS), residuals)


MODE_COLOURS = {"stick/slip+": "tab:blue", "stick/slip-": "tab:cyan", "slip+/stick": "tab:orange",
                "slip-/stick": "tab:red", "stick/stick": "tab:green", "apart/stick": "tab:gray"}


def plot_simulation(result: SimulationResult, path, title: str) -> None:
    """The body's path in the (x, l) plane with each step coloured by its contact modes, and
    the normal forces over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .figures import save_figure

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    seen = {}
    palette = iter(["tab:purple", "tab:brown", "tab:pink", "tab:olive", "black"])
    for i, modes in enumerate(result.modes):
        key = "/".join(modes[j] for j in result.shown)
        colour = MODE_COLOURS.get(key) or seen.get(key) or next(palette, "black")
        a, b = result.xl[i], result.xl[i + 1]
        ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=2.5, label=None if key in seen else key)
        seen[key] = colour
    ax.plot(*result.goal, "k*", ms=12, label="goal")
    ax.plot(*result.xl[0], "ko", ms=5, label="start")
    ax.set_xlabel("block x [m]")
    ax.set_ylabel("hand position on the face l [m]")
    ax.legend(title="modes (" + "/".join(result.friction_contacts) + ")", fontsize=8)
    ax.set_title(title)
    m = len(result.contacts)
    for j in result.shown:
        name = result.contacts[j]
        bx.plot(result.t[1:], result.F[:, j], label=f"F_n {name}")
        bx.plot(result.t[1:], result.F[:, m + j], "--", label=f"F_t {name}")
    bx.set_xlabel("t [s]")
    bx.set_ylabel("contact force [N]")
    bx.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
