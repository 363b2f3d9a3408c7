"""Arm presets: published arms as :func:`gen.dynamics.dh_arm` data.

:func:`puma560` — the Unimation PUMA 560 in standard DH form with the kinematic and inertial
parameters of P. Corke and B. Armstrong-Hélouvry, "A search for consensus among model
parameters reported for the PUMA 560 robot", Proc. IEEE ICRA 1994, pp. 1608–1613 (which
reconciles Armstrong, Khatib & Burdick, "The explicit dynamic model and inertial parameters of
the PUMA 560 arm", ICRA 1986, with other sources; the same numbers as the standard-DH PUMA 560
model of Corke's Robotics Toolbox, whose base height d1 = 0.672 m, mounting surface to
shoulder axis, is used here). SI units: m, kg, kg m².

What is and is not modelled: link masses, centres of mass (in the distal DH frame i) and
inertia tensors about the centre of mass in frame i's axes (principal, so three values); the
motors' armature inertia, gear ratios and friction are not (``viscous`` defaults to 0, a
parameter ``b_i`` like any other). Link 1's mass is 0 in the data (it never enters: link 1
only rotates about z0) and its inertia only has the entry about its own y axis (= z0).

Parameters: every non-zero DH length, COM coordinate and every mass and inertia entry is a
parameter (see :mod:`gen.dynamics.spatial` for the order); lengths and COM coordinates that
are zero in the data are the arm's structure and are inlined as exact zeros (so the model
stays the PUMA's shape whatever ``p`` holds). ``symbolic_zeros=True`` makes those parameters
too (the most general model of this kinematic skeleton: 5 + 18 extra symbols).
"""

from __future__ import annotations

import sympy

from .spatial import DH, SpatialLink, dh_arm

# (a, α, d, COM (x, y, z) in frame i, mass, (Ixx, Iyy, Izz) about the COM in frame i's axes)
PUMA560_DATA = (
    (0.0, sympy.pi / 2, 0.672, (0.0, 0.0, 0.0), 0.0, (0.0, 0.35, 0.0)),
    (0.4318, sympy.S(0), 0.0, (-0.3638, 0.006, 0.2275), 17.4, (0.13, 0.524, 0.539)),
    (0.0203, -sympy.pi / 2, 0.15005, (-0.0203, -0.0141, 0.070), 4.8, (0.066, 0.086, 0.0125)),
    (0.0, sympy.pi / 2, 0.4318, (0.0, 0.019, 0.0), 0.82, (1.8e-3, 1.3e-3, 1.8e-3)),
    (0.0, -sympy.pi / 2, 0.0, (0.0, 0.0, 0.0), 0.34, (0.3e-3, 0.4e-3, 0.3e-3)),
    (0.0, sympy.S(0), 0.0, (0.0, 0.0, 0.032), 0.09, (0.15e-3, 0.15e-3, 0.04e-3)),
)

# Named joint configurations of the data's source (radians): zero, ready (arm up), stretched.
PUMA560_POSES = {
    "qz": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "qr": (0.0, 1.5707963267948966, -1.5707963267948966, 0.0, 0.0, 0.0),
    "qs": (0.0, 0.0, -1.5707963267948966, 0.0, 0.0, 0.0),
}


def _length(v, symbolic_zeros):
    return v if (v != 0 or symbolic_zeros) else sympy.S(0)


def puma560_rows(symbolic_zeros: bool = False):
    """``(rows, links)``: the six :class:`DH` rows and :class:`SpatialLink` of the PUMA 560."""
    rows, links = [], []
    for a, alpha, d, com, mass, inertia in PUMA560_DATA:
        rows.append(DH(a=_length(a, symbolic_zeros), alpha=alpha, d=_length(d, symbolic_zeros),
                       com=tuple(_length(c, symbolic_zeros) for c in com)))
        links.append(SpatialLink(mass, inertia))
    return rows, links


def puma560(*, symbolic_zeros: bool = False, name: str = "puma560", **options):
    """The PUMA 560 as :class:`gen.dynamics.ArmDynamics` (6 revolute joints, gravity along −z0).

    ``options`` go to :func:`gen.dynamics.dh_arm` (``coulomb``, ``kp``, ``kd``, ``numeric``,
    ``method`` …); ``symbolic_zeros``: see the module docstring.
    """
    rows, links = puma560_rows(symbolic_zeros)
    return dh_arm(rows, links, name=name, **options)
