"""Exploring an unknown object by rolling, and reconstructing it (docs/theory.md §8).

Run-time code only — numpy/scipy, no sympy (like :mod:`gen.planners`):

- :mod:`.harmonics` — nhgen's real spherical harmonics (§2.4) evaluated in numpy;
- :mod:`.data` — the ``.npz`` exploration file format (measured arrays, optional truth);
- :mod:`.explore` — simulated exploration on the generated kernels, in one or more grasps;
- :mod:`.rotate` — a turned body's harmonic coefficients (exact), and the turned object's
  spec and kernels for a regrasp run (that generation, the simulator's, imports sympy);
- :mod:`.reckon` — dead reckoning of the object's pose, body-frame points, (u, v, ρ);
- :mod:`.fit` — the regularised least-squares fit (stacked lstsq; λ by GCV);
- :mod:`.spec` — the fitted object as a ``radial_harmonics`` spec; :mod:`.plot` — Fig. 4;
- :mod:`.study` — explore + fit over (noise, seed) × (N, λ) on :mod:`gen.sweep`, measured
  against the true object (``nhgen study``); :mod:`.study_report` — its table, summary and
  plot; :mod:`.blas` — one OpenBLAS thread for a chunk's linear algebra.
"""
