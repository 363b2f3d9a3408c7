"""Fig. 4 of Bicchi et al. (1995): the fitted surface, the data points, and the true surface."""

from __future__ import annotations

import numpy as np

from .harmonics import radius


def _surface(rho_fn, n=60):
    u = np.linspace(-np.pi, np.pi, 2 * n)
    v = np.linspace(-np.pi / 2, np.pi / 2, n)
    U, V = np.meshgrid(u, v)
    R = rho_fn(U, V)
    return R * np.cos(V) * np.cos(U), R * np.cos(V) * np.sin(U), R * np.sin(V)


def plot_fit(path, fit, points, true_coefficients=None, title="", max_points=3000):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("fitted surface + data", fit.radius, True)]
    if true_coefficients:
        panels.insert(0, ("true surface", lambda U, V: radius(true_coefficients, U, V), False))
    fig = plt.figure(figsize=(5.5 * len(panels) + (4.5 if true_coefficients else 0), 5.2))
    count = len(panels) + (1 if true_coefficients else 0)
    pick = points[np.linspace(0, len(points) - 1, min(max_points, len(points))).astype(int)]
    lim = 1.05 * np.abs(points).max()
    for i, (name, fn, with_points) in enumerate(panels):
        ax = fig.add_subplot(1, count, i + 1, projection="3d")
        X, Y, Z = _surface(fn)
        ax.plot_surface(X, Y, Z, color="tab:blue" if with_points else "tab:gray", alpha=0.35 if with_points else 0.6,
                        linewidth=0, antialiased=True)
        if with_points:
            ax.scatter(*pick.T, s=2, c="tab:red", depthshade=False, label="body-frame contact points")
            ax.legend(loc="lower left", fontsize=8)
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), xlabel="x", ylabel="y", zlabel="z", title=name)
        ax.set_box_aspect((1, 1, 1))
    if true_coefficients:
        ax = fig.add_subplot(1, count, count)
        v = np.linspace(-np.pi / 2, np.pi / 2, 200)
        for u0, style in ((0.0, "-"), (np.pi / 2, "--"), (np.pi, ":")):
            ax.plot(np.degrees(v), fit.radius(np.full_like(v, u0), v) - radius(true_coefficients, np.full_like(v, u0), v),
                    style, label=f"u = {np.degrees(u0):.0f} deg")
        ax.axhline(0, color="k", lw=0.5)
        ax.set(xlabel="elevation v (deg)", ylabel="fitted − true radius", title="radial error along meridians")
        ax.legend(fontsize=8)
    fig.suptitle(title or f"N = {fit.degree}, λ = {fit.lam:.3g}, r = {fit.r:g}; RMS residual {fit.rms_residual:.2g}; "
                          f"coverage {100 * fit.coverage['fraction']:.0f} %")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


GRID_DEGREES, GRID_LAMBDAS = (5, 7, 9), (2e-5, 2e-3, 5e-2)


def plot_grid(path, fits, u, v, rho, true_coefficients=None, slab=0.05):
    """Bicchi et al. (1995), Fig. 4's trade-off: one panel per fit of ``fits`` {(N, λ): Fit}, rows N, columns
    λ, each the meridian profile ρ(v) at u = 0 of the fit (and of the true surface when
    known), with the data points within ``slab`` rad of that meridian; titled with the RMS
    radial error against the truth (or the RMS residual on the data)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    degrees = sorted({N for N, _ in fits})
    lambdas = sorted({lam for _, lam in fits})
    fig, axes = plt.subplots(len(degrees), len(lambdas), figsize=(3.6 * len(lambdas), 2.8 * len(degrees)),
                             sharex=True, sharey=True, squeeze=False)
    near = np.abs((u + np.pi) % (2 * np.pi) - np.pi) < slab
    grid = np.linspace(-np.pi / 2, np.pi / 2, 241)
    rng = np.random.default_rng(0)
    su, sv = rng.uniform(-np.pi, np.pi, 20000), np.arcsin(rng.uniform(-1, 1, 20000))
    for i, N in enumerate(degrees):
        for j, lam in enumerate(lambdas):
            ax, F = axes[i, j], fits[N, lam]
            ax.plot(np.degrees(v[near]), rho[near], ".", ms=1.5, color="tab:red", alpha=0.4, label="data (u ≈ 0)")
            if true_coefficients:
                ax.plot(np.degrees(grid), radius(true_coefficients, 0 * grid, grid), "k--", lw=1, label="true")
                rms = float(np.sqrt(np.mean((F.radius(su, sv) - radius(true_coefficients, su, sv)) ** 2)))
                what = f"RMS error {rms:.2g}"
            else:
                what = f"RMS residual {F.rms_residual:.2g}"
            ax.plot(np.degrees(grid), F.radius(0 * grid, grid), color="tab:blue", lw=1.2, label="fit")
            ax.set_title(f"N = {N}, λ = {lam:g}: {what}", fontsize=9)
            if i == len(degrees) - 1:
                ax.set_xlabel("elevation v (deg)")
            if j == 0:
                ax.set_ylabel("ρ at u = 0")
    axes[0, 0].legend(fontsize=7, loc="lower center")
    fig.suptitle("fits over (N, λ): small λ follows the noise, large λ over-rounds, N below the object's degree under-fits")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
