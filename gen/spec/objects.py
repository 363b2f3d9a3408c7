"""The catalogue of tossed objects of the ``regrasp:`` kind: shape, inertia and the capsule
that bounds the shape for the arm–object clearance (plain data, no sympy).

Every object moves in the plane of the arm. Its frame: the long axis along local ``y``
(across the jaws), the jaws close along local ``x`` (the opening axis), rotation about ``z``.

=========  ====================  ================================  ==========================  =========
shape      keys                  planar inertia ``I_z`` (centre)   bounding capsule (seg, r)   jaw width
=========  ====================  ================================  ==========================  =========
bar        mass, length, radius  ``m L²/12`` (thin rod)            ``(L, r)``                  ``2 r``
cylinder   mass, length, radius  ``m (3 r² + L²)/12`` (transverse) ``(L, r)``                  ``2 r``
box        mass, size [a, b, c]  ``m (a² + b²)/12``                ``(b, a/2)``                ``a``
sphere     mass, radius          ``2 m r²/5``                      ``(0, r)``                  ``2 r``
=========  ====================  ================================  ==========================  =========

The capsule is the set of points within ``r`` of a segment of length ``seg`` along local
``y`` through the centre; it contains the shape (the box's corners ``(±a/2, ±b/2)`` are at
``a/2`` from the segment's ends), so a clearance kept by the capsule is kept by the shape.
"""

from __future__ import annotations

from dataclasses import dataclass

SHAPES = ("bar", "cylinder", "box", "sphere")
SHAPE_KEYS = {"bar": ("mass", "length", "radius"), "cylinder": ("mass", "length", "radius"),
              "box": ("mass", "size"), "sphere": ("mass", "radius")}


@dataclass(frozen=True)
class GraspedObject:
    """A catalogue object: ``shape`` (one of :data:`SHAPES`), ``mass`` [kg] and its
    dimensions [m]: ``length``/``radius`` (bar, cylinder), ``radius`` (sphere), ``size``
    ``(a, b, c)`` (box: across the jaws, along the long axis, out of the plane)."""

    shape: str = "bar"
    mass: float = 0.1
    length: float = 0.2
    radius: float = 0.01
    size: tuple = ()

    @property
    def inertia(self) -> float:
        """Moment of inertia about the centre, axis normal to the plane [kg m²]."""
        m = self.mass
        if self.shape == "bar":
            return m * self.length ** 2 / 12
        if self.shape == "cylinder":
            return m * (3 * self.radius ** 2 + self.length ** 2) / 12
        if self.shape == "box":
            a, b = self.size[0], self.size[1]
            return m * (a ** 2 + b ** 2) / 12
        if self.shape == "sphere":
            return 2 * m * self.radius ** 2 / 5
        raise ValueError(f"unknown object shape {self.shape!r}; expected one of {', '.join(SHAPES)}")

    @property
    def capsule(self) -> tuple[float, float]:
        """``(segment length, radius)`` of the bounding capsule (module docstring)."""
        if self.shape in ("bar", "cylinder"):
            return self.length, self.radius
        if self.shape == "box":
            return self.size[1], self.size[0] / 2
        if self.shape == "sphere":
            return 0.0, self.radius
        raise ValueError(f"unknown object shape {self.shape!r}")

    @property
    def width(self) -> float:
        """The jaw opening that holds it: the extent along local x [m]."""
        return self.size[0] if self.shape == "box" else 2 * self.radius
