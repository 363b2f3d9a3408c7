"""Simulated exploration: the true object rolls without slipping on one flat finger.

Set-up (Bicchi et al. 1995, §2, with one finger): the finger is a flat plate held still in
the world; the world frame is placed at the plate (``finger_R = I``, ``finger_p = 0``; the
object lies on the side of its +z normal). Random smooth relative angular velocities
``ω(t) = (ω_x, ω_y)`` — sums of three sinusoids per input, seeded — roll the object; the
generated kernels' ``rhs`` (Montana's equations) is integrated with ``solve_ivp``. Near the
chart's poles (|v_o| > 1.1) a push along the fields that move ``v_o`` back is added, so the
exploration never reaches the chart singularity ``v_o = ±π/2`` (the simulator knows the
true state; a real explorer would use its running estimate). The caps |v| > ~1.3 of the
chart are therefore rarely touched: the fit's coverage report shows it.

Regrasping (``regrasps``, ``nhgen explore --runs``): a real gripper covers the caps by
releasing the object and grasping it again in another orientation. A further run simulates
the same body turned by a known rotation Q about its origin — the radius ρ_Q(d) = ρ(Qᵀ d),
whose coefficients :mod:`.rotate` computes exactly — so that the first chart's poles lie on
the new chart's equator (Q = 90° about the body x axis). Each run's initial pose is that of
the *common* body frame (the first run's, the spec's), which the gripper is assumed to know
when it grasps again (as it knows the first run's); the truth arrays are in that frame too.

Measured (with seeded Gaussian noise σ): the contact point on the finger (x, y), and the
finger's pose (position noise σ per axis; orientation noise a rotation vector of σ_R rad per
axis, default σ_R = σ/10 — joint encoders are far better than tactile sensing, and the
orientation error is multiplied by the lever arm to the contact, which wanders several
units along the plate). σ is a length in the spec's unit.
``omega_rel`` and ``finger_twist`` are recorded without noise (the commanded velocities).
Only simulated (truth): the contact state, the object's world pose, the body-frame contact.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .geometry import expm_so3

POLE_SOFT, POLE_STOP = 1.1, 1.5  # |v_o| where the pole push starts, and where the run gives up


def _object_pose_in_finger(k, x):
    """``(R_fo, p_fo)``: the object's pose in the plane finger's frame, from the contact state.

    At the contact N_f = −N_o and [x_f, y_f] = [x_o, y_o] R_ψ (docs/theory.md §3.1); the plane's
    Gauss frame is its body frame, so R_fo F_o = [[c, −s, 0], [−s, −c, 0], [0, 0, −1]] with
    F_o the object's Gauss frame in its body frame, and the contact points coincide.
    """
    x = np.atleast_2d(x)
    F = k.frame_object(x)
    c, s = np.cos(x[:, 4]), np.sin(x[:, 4])
    A = np.zeros((len(x), 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1], A[:, 2, 2] = c, -s, -s, -c, -1.0
    R = A @ np.swapaxes(F, -1, -2)
    finger_point = np.column_stack([x[:, 0], x[:, 1], np.zeros(len(x))])
    p = finger_point - np.einsum("bij,bj->bi", R, k.position_object(x))
    return R, p


def _inputs(seed, count=3, amplitude=1.0):
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.3, 1.0, (2, count))
    amp *= amplitude / np.sqrt((amp ** 2).sum(axis=1, keepdims=True) / 2)
    freq = rng.uniform(0.15, 1.2, (2, count))
    phase = rng.uniform(0, 2 * np.pi, (2, count))
    return lambda t: (amp * np.sin(freq * t + phase)).sum(axis=1)


def _run(k, steps, rng, dt, x0, amplitude, noise, sigma_R, Q, t0, progress):
    """One grasp's rolling: ``steps`` samples from local time 0 (stored as ``t0 + t``); the
    kernels ``k`` are of the body turned by ``Q`` (b_run = Q b), and the truth is given in the
    common body frame b. The order of the ``rng`` draws is that of the one-run explorer."""
    base = _inputs(rng.integers(2 ** 32), amplitude=amplitude)

    def control(t, x):
        w = base(t)
        v = x[3]
        excess = (abs(v) - POLE_SOFT) / (POLE_STOP - POLE_SOFT)
        if excess > 0:
            g = k.vector_fields(x, check=False)[3]  # dv_o/dω
            w = w - 4.0 * amplitude * np.sign(v) * min(excess, 1.0) * g / max(np.linalg.norm(g), 1e-12)
        return w

    def pole(t, x):
        return POLE_STOP - abs(x[3])
    pole.terminal = True

    T = (steps - 1) * dt
    times = dt * np.arange(steps)
    if progress:
        progress(f"rolling for {T:g} s ({steps} samples)")
    sol = solve_ivp(lambda t, x: k.rhs(x, control(t, x), check=False), (0.0, T), x0, method="DOP853",
                    t_eval=times, rtol=1e-10, atol=1e-12, events=pole)
    if sol.status != 0 or sol.y.shape[1] != steps:
        raise RuntimeError(f"exploration stopped at t={t0 + sol.t[-1]:.3g}: {sol.message}")
    states = sol.y.T
    omega = np.array([np.append(control(t, x), 0.0) for t, x in zip(times, states)])
    R_fo, p_fo = _object_pose_in_finger(k, states)
    finger_R, finger_p = np.broadcast_to(np.eye(3), (steps, 3, 3)).copy(), np.zeros((steps, 3))
    contact_finger = states[:, :2].copy()
    # the common body frame's world orientation is R_run Q (a body point b sits at Q b in the
    # run's frame); its points are Qᵀ b_run, as rows b_runᵀ Q
    truth = {"true_state": states, "true_object_R": finger_R @ R_fo @ Q,
             "true_object_p": np.einsum("bij,bj->bi", finger_R, p_fo) + finger_p,
             "true_contact_body": k.position_object(states) @ Q}
    if noise > 0:
        contact_finger = contact_finger + rng.normal(0, noise, contact_finger.shape)
        finger_p = finger_p + rng.normal(0, noise, finger_p.shape)
        finger_R = expm_so3(rng.normal(0, sigma_R, (steps, 3))) @ finger_R
    contact_world = np.einsum("bij,bj->bi", finger_R,
                              np.column_stack([contact_finger, np.zeros(steps)])) + finger_p
    return {"t": t0 + times, "finger_R": finger_R, "finger_p": finger_p, "contact_finger": contact_finger,
            "contact_world": contact_world, "finger_twist": np.zeros((steps, 6)), "omega_rel": omega, **truth}


def _check_kernels(k):
    if tuple(k.STATE) != ("x_f", "y_f", "u_o", "v_o", "psi") or tuple(k.INPUTS) != ("omega_x", "omega_y"):
        raise ValueError("exploration needs one plane finger with a soft_finger contact on a radial object "
                         f"(STATE x_f, y_f, u_o, v_o, psi; INPUTS omega_x, omega_y); got STATE {k.STATE}, "
                         f"INPUTS {k.INPUTS}")


def split_steps(steps: int, runs: int) -> list[int]:
    """The samples of each of ``runs`` runs sharing ``steps``: as equal as can be, the first longer."""
    return [steps // runs + (1 if j < steps % runs else 0) for j in range(runs)]


def explore(k, steps: int, noise: float = 0.0, seed: int = 0, dt: float = 0.01, x0=None,
            amplitude: float = 2.0, rotation_noise: float | None = None, progress=None,
            regrasps=()) -> tuple[dict, dict]:
    """Simulate ``steps`` samples ``dt`` apart; return ``(arrays, header)`` for :func:`data.save`.

    ``regrasps``: further runs, each a pair ``(Q, kernels)``: the gripper releases the object and
    grasps it again turned by the known rotation Q (3 × 3; a body point b is then at Q b in the
    frame of the radial chart ``kernels`` were generated for: :func:`.rotate.turned_kernels`).
    The ``steps`` are shared by the 1 + len(regrasps) runs (:func:`split_steps`); each run
    starts from ``x0`` in its own chart with its own seeded inputs, its clock continuing the
    previous run's (the regrasp itself is not simulated). With no regrasps the file is the
    one-run explorer's, sample for sample.
    """
    runs = [(np.eye(3), k)] + [(np.asarray(Q, dtype=float), kr) for Q, kr in regrasps]
    for _, kr in runs:
        _check_kernels(kr)
    counts = split_steps(steps, len(runs)) if steps >= 2 * len(runs) else None
    if counts is None:
        raise ValueError(f"steps must be >= 2 per run ({2 * len(runs)} for {len(runs)} run(s)); got {steps}")
    rng = np.random.default_rng(seed)
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0] if x0 is None else x0, dtype=float)
    sigma_R = noise / 10 if rotation_noise is None else rotation_noise
    parts, table, t0, start = [], [], 0.0, 0
    for j, ((Q, kr), count) in enumerate(zip(runs, counts)):
        if progress and len(runs) > 1:
            progress(f"run {j + 1} of {len(runs)}: the object grasped turned by {np.round(Q, 6).tolist()}")
        part = _run(kr, count, rng, dt, x0, amplitude, noise, sigma_R, Q, t0, progress)
        parts.append(part)
        table.append({"start": start, "stop": start + count, "turn": Q.tolist(),
                      "initial_object_pose": {"R": part["true_object_R"][0].tolist(),
                                              "p": part["true_object_p"][0].tolist()}})
        start += count
        t0 = part["t"][-1] + dt
    arrays = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    header = {"noise": {"sigma": noise, "rotation_sigma_rad": sigma_R, "added_to": ["contact_finger", "finger_p", "finger_R"],
                        "not_added_to": ["omega_rel", "finger_twist"]},
              "initial_object_pose": table[0]["initial_object_pose"], "runs": table,
              "seed": seed, "dt": dt, "setup": "one flat finger held still (world = finger frame at rest); "
                                                "the object rolls on it without slipping"
                                                + ("; released and grasped again turned by each run's known "
                                                   "'turn' between runs" if len(runs) > 1 else "")}
    return arrays, header
