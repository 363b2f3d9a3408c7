"""An independent rolling check: rigid-body motion of a finger over a fixed object.

Nothing here uses nhgen's forms: surfaces are evaluated from hand-written charts, their
Gauss frames from central finite differences, and the finger's pose is integrated as a
rigid body driven by the relative twist (v, ω) of the finger with respect to the object,
expressed in the finger's contact frame (x_f, y_f, N_f) at the contact point — the body
velocity of seed 002's local frame L_f relative to L_o. (Expressing it in the object's
frame instead, or flipping its sign, makes the bodies separate: the test shows it.)
"""

from __future__ import annotations

import numpy as np

H = 1e-5


def sphere(r):
    return lambda u, v: r * np.array([np.cos(u) * np.cos(v), -np.cos(u) * np.sin(v), np.sin(u)])


def plane():
    return lambda x, y: np.array([x, y, 0.0])


def ellipsoid(a, b, c):
    return lambda u, v: np.array([a * np.cos(u) * np.cos(v), -b * np.cos(u) * np.sin(v), c * np.sin(u)])


def torus(big, small):
    return lambda u, v: np.array([(big + small * np.cos(v)) * np.cos(u),
                                  (big + small * np.cos(v)) * np.sin(u), small * np.sin(v)])


def radial(rho):
    """Seed 000 eq. (1): u azimuth, v elevation."""
    return lambda u, v: rho(u, v) * np.array([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])


def seed000_radius(u, v):
    """f_00 = 1, f_10 = 0.4, f_20 = 0.1 with orthonormal real harmonics, written out by hand."""
    s = np.sin(v)
    y00 = 0.5 / np.sqrt(np.pi)
    y10 = np.sqrt(3 / (4 * np.pi)) * s
    y20 = np.sqrt(5 / (4 * np.pi)) * 0.5 * (3 * s**2 - 1)
    return 1.0 * y00 + 0.4 * y10 + 0.1 * y20


def gauss_frame(chart, a, b):
    """(x, y, N) of THEORY §2 by central differences: Gram–Schmidt on (c_a, c_b)."""
    ca = (chart(a + H, b) - chart(a - H, b)) / (2 * H)
    cb = (chart(a, b + H) - chart(a, b - H)) / (2 * H)
    x = ca / np.linalg.norm(ca)
    w = cb - (x @ cb) * x
    y = w / np.linalg.norm(w)
    return x, y, np.cross(x, y)


def contact_rotation(psi):
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s], [-s, -c]])


def initial_pose(finger, obj, eta):
    """Finger pose (R, p) that puts the finger's chart point on the object's, as THEORY §3.

    Finger frame in space: [R x_f, R y_f] = [x_o, y_o] R_ψ and R N_f = −N_o.
    """
    xf, yf, nf = gauss_frame(finger, eta[0], eta[1])
    xo, yo, no = gauss_frame(obj, eta[2], eta[3])
    target = np.column_stack([np.column_stack([xo, yo]) @ contact_rotation(eta[4]), -no])
    R = target @ np.column_stack([xf, yf, nf]).T
    p = obj(eta[2], eta[3]) - R @ finger(eta[0], eta[1])
    return R, p


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def finger_contact_frame(obj, eta):
    """The finger's contact frame in space, from the object's frame and ψ (THEORY §3)."""
    xo, yo, no = gauss_frame(obj, eta[2], eta[3])
    return np.column_stack([np.column_stack([xo, yo]) @ contact_rotation(eta[4]), -no])


def rigid_rhs(obj, eta, R, p, twist, frame=None):
    """Rates of (R, p) when the finger moves relative to the fixed object with
    twist = (v_x, v_y, ω_x, ω_y, ω_z) in the finger's contact frame at the contact point
    (or in ``frame``, a 3×3 matrix of axes in space, when given)."""
    if frame is None:
        frame = finger_contact_frame(obj, eta)
    v, w = twist[:2], twist[2:]
    w_space = frame @ w
    q = obj(eta[2], eta[3])
    return hat(w_space) @ R, frame @ np.array([v[0], v[1], 0.0]) + np.cross(w_space, p - q)


def contact_errors(finger, obj, eta, R, p):
    """(point gap, normal mismatch, frame-angle mismatch) of a contact state against a pose."""
    xf, yf, nf = gauss_frame(finger, eta[0], eta[1])
    xo, yo, no = gauss_frame(obj, eta[2], eta[3])
    gap = np.linalg.norm(R @ finger(eta[0], eta[1]) + p - obj(eta[2], eta[3]))
    normal = np.linalg.norm(R @ nf + no)
    expected = np.column_stack([xo, yo]) @ contact_rotation(eta[4])
    frame = np.linalg.norm(np.column_stack([R @ xf, R @ yf]) - expected)
    return gap, normal, frame
