"""A :class:`ContactModel` → a :class:`gen.ir.KernelModule` (numpy / CasADi through gen.emit).

Arguments: ``x`` (role state: ``(ξ, ν)``, STATE), ``u`` (input: the joint torques τ, INPUTS;
only with an arm), ``F`` (auxiliary: contact forces ``(F_n1…F_nm, F_t1…F_tm)``), ``p``
(parameters). With N generalised velocities and m contacts:

- ``mass_matrix(x, p)`` (N, N), ``bias(x, p)`` h (N), ``contact_jacobian(x, p)`` J (2m, N)
- ``jn(x, p)``, ``jt(x, p)`` (m, n): the arm's columns of J (eq. (41)); ``wn(x, p)``,
  ``wt(x, p)`` (N − n, m): the body's, transposed (eq. (43))
- ``contact_velocity(x, p)`` v = J ν (2m), ``jdot_nu(x, p)`` J̇ ν (2m)
- ``delassus(x, p)`` A = J M⁻¹ Jᵀ (2m, 2m), ``drift(x, u, p)`` a₀ (2m) (eqs. (47)–(48))
- ``step_matrix(x, p)`` K = A Δt, ``step_vector(x, u, p)`` b = v + a₀ Δt (eq. (49))
- ``velocity_update(x, u, F, p)`` ν⁺ = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F) (N)
- ``gaps(x, p)`` (m): signed normal distances; ``face_coordinates(x, p)`` (m)
- with an arm: ``hand(x, p)`` (tip x, y, ẋ, ẏ), ``hand_jacobian(x, p)`` (2, n),
  ``arm_gravity(x, p)`` G(q) (n)
- ``step_blocks(x, p)``: everything one time step needs at one state, in one call (the
  simulator's kernel: one evaluation per step instead of nine), flat, in the order of the
  module constant ``STEP_BLOCKS`` (name, shape): M⁻¹ (N, N), h (N), J (2m, N), J̇ν (2m),
  gaps (m), face coordinates (m), then with an arm hand (4), hand Jacobian (2, n), G(q) (n);
  matrices row-major. K, b and ν⁺ follow from them by three small products (gen.planners.hybrid)

Module constants: ``CONTACTS`` (names; the spec's contacts, then the joint limits),
``CONTACT_KINDS`` (``hand_on_face``, ``body_on_ground``, ``joint_limit``), ``MU`` (the μ
parameter names; None for a joint limit),
``FACE_LENGTH`` (per contact; 0: unbounded), ``N_ARM``, ``BODY_STATE`` (the body's
coordinates), ``DT`` (the Δt parameter's name), ``Q_MIN``/``Q_MAX``/``TAU_MIN``/``TAU_MAX``
(None: no limit), ``TASK`` (the spec's task as a dict, or None), ``STEP_BLOCKS`` (the layout of
``step_blocks``: (name, shape) per block).
"""

from __future__ import annotations

import sympy

from ..ir import AUXILIARY, INPUT, STATE, Argument, Kernel, KernelModule, ModuleMetadata, column, parameter_argument
from .model import ContactModel


def step_block_layout(model: ContactModel) -> tuple:
    """``(name, shape, ContactModel attribute)`` of each block of ``step_blocks``, in order."""
    n, N, m = model.n_arm, model.N, model.m
    blocks = [("Minv", (N, N), "Minv"), ("h", (N,), "h"), ("J", (2 * m, N), "J"), ("Jdot_nu", (2 * m,), "Jdot_nu"),
              ("gaps", (m,), "gaps"), ("face", (m,), "face")]
    if n:
        blocks += [("hand", (4,), "hand"), ("hand_jacobian", (2, n), "hand_jacobian"),
                   ("arm_gravity", (n,), "arm_gravity")]
    return tuple(blocks)


def _size(shape) -> int:
    size = 1
    for d in shape:
        size *= d
    return size


def _entries(matrix) -> list:
    """A matrix's entries, row-major."""
    return [matrix[i, j] for i in range(matrix.rows) for j in range(matrix.cols)]


def contact_module(name: str, model: ContactModel, spec_hash: str, description: str, constants: dict) -> KernelModule:
    n, N, m = model.n_arm, model.N, model.m
    state = model.xi + model.nu
    x = Argument("x", state, "state (ξ, ν), last axis (" + ", ".join(s.name for s in state) + ")", STATE)
    u = Argument("u", model.tau, "joint torques, last axis (" + ", ".join(s.name for s in model.tau) + ")",
                 INPUT) if n else None
    F = Argument("F", model.F, "contact forces, last axis (" + ", ".join(s.name for s in model.F) + ")",
                 AUXILIARY)
    p = parameter_argument(model.params)
    defs = model.definitions
    nu = sympy.Matrix(model.nu)
    tau_bar = sympy.Matrix(list(model.tau) + [0] * model.n_body)
    J, Minv = model.J, model.Minv
    force = tau_bar - model.h
    A = (J * Minv * J.T)
    a0 = J * (Minv * force) + model.Jdot_nu
    v = J * nu
    dt = model.dt
    K = A * dt
    b = v + a0 * dt
    nu_next = nu + dt * (Minv * (force + J.T * sympy.Matrix(model.F)))
    with_u = (x, u, p) if n else (x, p)
    kernels = [
        Kernel("mass_matrix", (x, p), model.M, (N, N), "M",
               f"Mass matrix M = diag(M_q, m_o, m_o[, I_o]) (eq. (41)–(42)). Shape (..., {N}, {N}).", defs),
        Kernel("bias", (x, p), column(model.h), (N,), "h",
               f"Bias h = (C q̇ + G + Γ, −f_x, m_o g − f_y[, 0]): M ν̇ + h = τ̄ + Jᵀ F. Shape (..., {N})."),
        Kernel("contact_jacobian", (x, p), J, (2 * m, N), "J",
               f"Contact Jacobian J = [[J_n, W_nᵀ], [J_t, W_tᵀ]] (eq. (46)): rows normal then tangential "
               f"velocities of the contacts, columns ν. Shape (..., {2 * m}, {N})."),
    ]
    if n:
        kernels += [
            Kernel("jn", (x, p), J[:m, :n], (m, n), "J_n", f"Arm part of the normal rows of J. Shape (..., {m}, {n})."),
            Kernel("jt", (x, p), J[m:, :n], (m, n), "J_t",
                   f"Arm part of the tangential rows of J. Shape (..., {m}, {n})."),
        ]
    kernels += [
        Kernel("wn", (x, p), J[:m, n:].T, (N - n, m), "W_n",
               f"Body part of the normal rows, transposed (eq. (43)). Shape (..., {N - n}, {m})."),
        Kernel("wt", (x, p), J[m:, n:].T, (N - n, m), "W_t",
               f"Body part of the tangential rows, transposed (eq. (43)). Shape (..., {N - n}, {m})."),
        Kernel("contact_velocity", (x, p), column(v), (2 * m,), "v",
               f"Contact velocities v = J ν (normal, then tangential). Shape (..., {2 * m})."),
        Kernel("jdot_nu", (x, p), column(model.Jdot_nu), (2 * m,), "Jdot_nu",
               f"J̇ ν, the velocity-product term of a₀. Shape (..., {2 * m})."),
        Kernel("delassus", (x, p), A, (2 * m, 2 * m), "A",
               f"Delassus matrix A = J M⁻¹ Jᵀ (eq. (47)). Shape (..., {2 * m}, {2 * m}).", defs),
        Kernel("drift", with_u, column(a0), (2 * m,), "a0",
               f"a₀ = J M⁻¹ (τ̄ − h) + J̇ ν (eq. (48)): a = A F + a₀. Shape (..., {2 * m}).", defs),
        Kernel("step_matrix", (x, p), K, (2 * m, 2 * m), "K",
               f"K = A Δt (eq. (49)). Shape (..., {2 * m}, {2 * m}).", defs),
        Kernel("step_vector", with_u, column(b), (2 * m,), "b",
               f"b = v + a₀ Δt (eq. (49)): v(t + Δt) = K F + b. Shape (..., {2 * m}).", defs),
        Kernel("velocity_update", (*with_u[:-1], F, p), column(nu_next), (N,), "nu_next",
               f"ν(t + Δt) = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F). Shape (..., {N}).", defs),
        Kernel("gaps", (x, p), model.gaps, (m,), "gap",
               f"Signed normal distance of each contact (> 0: apart). Shape (..., {m})."),
        Kernel("face_coordinates", (x, p), model.face, (m,), "s",
               f"Position of each contact along its face (hand_on_face: in [0, FACE_LENGTH]) or the "
               f"ground. Shape (..., {m})."),
    ]
    if n:
        kernels += [
            Kernel("hand", (x, p), model.hand, (4,), "hand", "Arm tip (x, y, ẋ, ẏ). Shape (..., 4)."),
            Kernel("hand_jacobian", (x, p), model.hand_jacobian, (2, n), "J_q",
                   f"∂(tip x, y)/∂q. Shape (..., 2, {n})."),
            Kernel("arm_gravity", (x, p), column(model.arm_gravity), (n,), "g_q",
                   f"The arm's gravity torques G(q). Shape (..., {n})."),
        ]
    blocks = step_block_layout(model)
    entries = sum((_entries(getattr(model, attr)) for _, _, attr in blocks), [])
    size = sum(_size(shape) for _, shape, _ in blocks)
    kernels.append(Kernel(
        "step_blocks", (x, p), column(entries), (size,), "blocks",
        "Everything one time step needs at one state, flat in STEP_BLOCKS order ("
        + ", ".join(f"{name} {shape}" for name, shape, _ in blocks) + f"; matrices row-major). Shape (..., {size}).",
        defs))
    return KernelModule(
        name=name,
        description=description,
        state=tuple(s.name for s in state),
        inputs=tuple(s.name for s in model.tau),
        params=dict((s.name, float(v)) for s, v in model.params.items()),
        domain=(),
        kernels=tuple(kernels),
        spec_hash=spec_hash,
        metadata=ModuleMetadata(
            convention="x = (ξ, ν): arm joints then body (x_o, y_o[, th_o]), then their velocities; "
                       "M ν̇ + h = τ̄ + Jᵀ F; contact rows normal then tangential, t = (n_y, −n_x)"),
        constants=constants,
        kind="contact_dynamics",
    )
