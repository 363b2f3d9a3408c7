"""Measurements → body-frame contact points (docs/theory.md §8; Bicchi et al. 1995, §2).

The object's pose (o, R) is dead-reckoned from its known initial pose by integrating

    Ṙ = ω̂ R,      ȯ = ċ₁ + ω × (o − c₁)

where c₁ is the measured world contact point, ċ₁ the velocity of the finger's *material*
point there (``v_f + ω_f × (c₁ − p_f)`` from the measured finger twist; zero for a finger
at rest — with no slip the object's material point has the same velocity), and
``ω = ω_f − R_f ω_rel`` the object's angular velocity in the world (ω_rel: the finger's
relative to the object, in the finger's frame, which for a plane is the finger's axes).
Between samples ω is taken at the interval midpoint (R advanced by the exact exponential),
and o by Heun's rule: both second order in the sample interval. Each contact point is then
mapped into the body frame, ``b = Rᵀ (c₁ − o)``, and to the radial chart's (u, v, ρ).

A file of several runs (the object released and grasped again between them; :mod:`.data`)
is dead-reckoned run by run, each from its own initial pose — the pose of the common body
frame — never across a regrasp, so all points land in that one frame and the fit sees
their union.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import expm_so3, hat, rotation_angle, spherical


@dataclass
class BodyPoints:
    points: np.ndarray  # (K, 3) contact points in the body frame
    u: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    R: np.ndarray  # (K, 3, 3) dead-reckoned object orientation
    o: np.ndarray  # (K, 3) dead-reckoned object origin
    drift: dict | None = None  # against the simulation's truth, when the file records it


def _integrate(t, c, omega, cdot, R0, p0):
    """``(R, o)`` (K, 3, 3), (K, 3) of one run from its initial pose (R0, p0): the module's rules.

    ȯ = W o + b (W = ω̂, b = ċ₁ − ω × c₁) is linear in o, so Heun's step is the affine map
    ``o⁺ = A o + d`` with ``A = 1 + h/2 (W + W⁺ + h W⁺ W)``, ``d = h/2 (b + b⁺ + h W⁺ b)``:
    the maps are built for all samples at once and only their composition is sequential
    (the same rule as predictor and corrector written out, without a cross product per
    sample, which made this loop half of an exploration's cost)."""
    K = len(t)
    R = np.empty((K, 3, 3))
    o = np.empty((K, 3))
    R[0], o[0] = R0, p0
    dt = np.diff(t)
    steps = expm_so3(0.5 * (omega[1:] + omega[:-1]) * dt[:, None])
    W = hat(omega)
    b = cdot - np.cross(omega, c)
    h = dt[:, None, None]
    Wnext_W = W[1:] @ W[:-1]
    A = np.eye(3) + 0.5 * h * (W[:-1] + W[1:] + h * Wnext_W)
    d = 0.5 * dt[:, None] * (b[:-1] + b[1:] + dt[:, None] * np.einsum("kij,kj->ki", W[1:], b[:-1]))
    for i in range(K - 1):
        R[i + 1] = steps[i] @ R[i]
        o[i + 1] = A[i] @ o[i] + d[i]
    return R, o


def runs_of(header, count) -> list:
    """``[(slice, R0, p0)]`` of the header's runs (one run from ``initial_object_pose`` when the
    header has no ``runs``, as a version-1 file)."""
    runs = header.get("runs") or [{"start": 0, "stop": count, "initial_object_pose": header["initial_object_pose"]}]
    return [(slice(r["start"], r["stop"]), np.asarray(r["initial_object_pose"]["R"], float),
             np.asarray(r["initial_object_pose"]["p"], float)) for r in runs]


def dead_reckon(arrays: dict, header: dict) -> BodyPoints:
    """Body-frame points of every sample, each run reckoned from its own initial pose."""
    t, c = arrays["t"], arrays["contact_world"]
    Rf, pf, twist = arrays["finger_R"], arrays["finger_p"], arrays["finger_twist"]
    omega = twist[:, 3:] - np.einsum("bij,bj->bi", Rf, arrays["omega_rel"])
    cdot = twist[:, :3] + np.cross(twist[:, 3:], c - pf)
    K = len(t)
    R = np.empty((K, 3, 3))
    o = np.empty((K, 3))
    for rows, R0, p0 in runs_of(header, K):
        R[rows], o[rows] = _integrate(t[rows], c[rows], omega[rows], cdot[rows], R0, p0)
    points = np.einsum("bji,bj->bi", R, c - o)
    u, v, rho = spherical(points)
    drift = None
    if "true_object_R" in arrays:
        drift = {"orientation_rad_max": float(rotation_angle(R, arrays["true_object_R"]).max()),
                 "origin_max": float(np.linalg.norm(o - arrays["true_object_p"], axis=1).max()),
                 "origin_final": float(np.linalg.norm(o[-1] - arrays["true_object_p"][-1])),
                 "body_point_max": float(np.linalg.norm(points - arrays["true_contact_body"], axis=1).max()),
                 "body_point_rms": float(np.sqrt(np.mean(np.sum((points - arrays["true_contact_body"]) ** 2, axis=1))))}
    return BodyPoints(points, u, v, rho, R, o, drift)
