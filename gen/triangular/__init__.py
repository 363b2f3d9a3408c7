"""Strictly triangular form of a body of revolution rolling on a plane (THEORY §7, seed 000 §3)."""

from .form import NotTriangular, TriangularForm, triangular_form

__all__ = ["NotTriangular", "TriangularForm", "triangular_form"]
