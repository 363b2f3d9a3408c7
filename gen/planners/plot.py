"""Plots of planned motions: every coordinate against time, intervals marked (as Fig. 6 of Bicchi et al. 1995)."""

from __future__ import annotations

import numpy as np


# Full chart ranges (u, v) of the object's surface kinds, for the body mesh of the plot
# (docs/theory.md §2.1): radial charts take u the azimuth and v the elevation, the sphere
# and ellipsoid charts u the latitude and v the longitude.
_EDGE = 1e-3
CHART_RANGES = {
    "radial_harmonics": ((-np.pi, np.pi), (-np.pi / 2 + _EDGE, np.pi / 2 - _EDGE)),
    "surface_of_revolution": ((-np.pi, np.pi), (-np.pi / 2 + _EDGE, np.pi / 2 - _EDGE)),
    "sphere": ((-np.pi / 2 + _EDGE, np.pi / 2 - _EDGE), (-np.pi, np.pi)),
    "ellipsoid": ((-np.pi / 2 + _EDGE, np.pi / 2 - _EDGE), (-np.pi, np.pi)),
    "torus": ((-np.pi, np.pi), (-np.pi, np.pi)),
}


def object_chart(surface):
    """The (u, v) ranges to mesh for a spec's object surface (a ``SurfaceSpec``), or None."""
    if surface.kind in CHART_RANGES:
        return CHART_RANGES[surface.kind]
    domain = surface.shape.get("domain") if surface.kind == "parametric" else None
    if domain:
        return tuple((float(lo), float(hi)) for lo, hi in domain.values())
    return None


def finger_path(k, x, finger="f"):
    """(N, 2) path of the contact point on a plane finger (its (x, y) in the finger's frame),
    or None when the module has no such finger or the finger is not planar."""
    fn = getattr(k, f"position_finger_{finger}", None)
    if fn is None:
        return None
    c = np.asarray(fn(np.asarray(x, float), check=False))
    if not np.all(np.isfinite(c)) or np.max(np.abs(c[..., 2])) > 1e-12:
        return None
    return c[..., :2]


def object_path(k, x):
    """(N, 3) path of the contact point on the object, in its body frame, from the
    trajectory's object chart coordinates (``position_object``), or None without that kernel."""
    fn = getattr(k, "position_object", None)
    return None if fn is None else np.asarray(fn(np.asarray(x, float), check=False))


def body_mesh(k, x_ref, chart, coordinates=("u_o", "v_o"), n=(73, 49)):
    """The object's surface c(u, v) as three (n_u, n_v) arrays from ``position_object`` on a
    grid of ``chart`` = ((u_lo, u_hi), (v_lo, v_hi)); the other state entries from x_ref."""
    iu, iv = (k.STATE.index(name) for name in coordinates)
    U, V = np.meshgrid(np.linspace(*chart[0], n[0]), np.linspace(*chart[1], n[1]), indexing="ij")
    X = np.repeat(np.asarray(x_ref, float)[None, None, :], U.size, 0).reshape(U.shape + (len(k.STATE),))
    X[..., iu], X[..., iv] = U, V
    c = np.asarray(k.position_object(X.reshape(-1, len(k.STATE)), check=False)).reshape(U.shape + (3,))
    return c[..., 0], c[..., 1], c[..., 2]


def plot_plan(t, x, names, path, title="", interval=None, k=None, chart=None) -> str:
    """Write a PNG of each state coordinate over time (vertical lines every ``interval``).

    With a kernel module ``k`` the right column also shows the contact paths: on a plane
    finger in 2-D, and on the object in 3-D over its surface meshed on ``chart`` (see
    :func:`object_chart`); views that do not apply are left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    t, x = np.asarray(t), np.asarray(x)
    fpath = finger_path(k, x) if k is not None else None
    opath = object_path(k, x) if k is not None and chart is not None else None
    views = [v for v in (fpath, opath) if v is not None]
    rows = len(names)
    height = max(1.6 * rows + 0.6, 4.2 * len(views) + 0.6)
    fig = plt.figure(figsize=(8 + 5.5 * bool(views), height))
    grid = fig.add_gridspec(rows, 2 if views else 1, width_ratios=[8, 5.5] if views else [1])
    axes = [fig.add_subplot(grid[i, 0]) for i in range(rows)]
    for i, (ax, name, column) in enumerate(zip(axes, names, x.T)):
        if i:
            ax.sharex(axes[0])
        ax.plot(t, column, lw=1.4)
        ax.set_ylabel(name, rotation=0, ha="right", va="center")
        ax.grid(alpha=0.3)
        if interval:
            for edge in np.arange(0.0, t[-1] + 1e-9, interval):
                ax.axvline(edge, color="0.75", lw=0.6, zorder=0)
        if i < rows - 1:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t")
    if views:
        side = grid[:, 1].subgridspec(len(views), 1, hspace=0.25,
                                      height_ratios=[1.0] * (len(views) - 1) + [1.35 if opath is not None else 1.0])
        slot = 0
        colour = t / max(t[-1], 1e-300)
        if fpath is not None:
            ax = fig.add_subplot(side[slot])
            slot += 1
            ax.plot(fpath[:, 0], fpath[:, 1], color="0.6", lw=0.8, zorder=1)
            ax.scatter(fpath[:, 0], fpath[:, 1], c=colour, cmap="viridis", s=5, zorder=2)
            ax.plot(*fpath[0], "o", color="tab:green", ms=8, label="start", zorder=3)
            ax.plot(*fpath[-1], "*", color="tab:red", ms=13, label="goal", zorder=3)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(names[0] if len(names) else "x")
            ax.set_ylabel(names[1] if len(names) > 1 else "y")
            ax.set_title("contact point on the finger (plane)", fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        if opath is not None:
            ax = fig.add_subplot(side[slot], projection="3d")
            X, Y, Z = body_mesh(k, x[0], chart)
            ax.plot_surface(X, Y, Z, color="lightsteelblue", alpha=0.22, linewidth=0.2,
                            edgecolor="0.55", rstride=3, cstride=3, shade=True)
            from mpl_toolkits.mplot3d.art3d import Line3DCollection

            segments = np.stack([opath[:-1], opath[1:]], 1)
            ax.add_collection(Line3DCollection(segments, cmap="viridis", array=colour[:-1], linewidths=1.8))
            ax.scatter(*opath[0], color="tab:green", s=60, marker="o", label="start", depthshade=False)
            ax.scatter(*opath[-1], color="tab:red", s=120, marker="*", label="goal", depthshade=False)
            ax.set_box_aspect((np.ptp(X), np.ptp(Y), np.ptp(Z)))   # equal aspect
            for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
                axis.set_major_locator(plt.MaxNLocator(4))
            ax.view_init(elev=20, azim=-60)
            ax.set_xlabel("x")
            ax.set_ylabel("y")
            ax.set_zlabel("z")
            ax.set_title("contact point on the object (body frame)", fontsize=10)
            ax.legend(loc="upper left", fontsize=8)
    if title:
        fig.suptitle(title + (" (path colour: time)" if views else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return str(path)


def regrasp_frames(k, sigma, p, n_frames):
    """Stroboscopic frames ``(t, joints (n + 1, 2), object ends (2, 2), phase)`` of a regrasp
    plan over ``[0, t_g + t_s]`` (phase 0 release, 1 flight, 2 stop)."""
    P = dict(zip(k.PARAMS, p))
    names = list(k.SIGMA)
    n = k.reference(np.zeros(1), sigma, p).shape[-1] // 3
    lengths = np.array([P[f"l{j + 1}"] for j in range(n)])
    t_r, t_f = float(sigma[names.index("t_r")]), float(sigma[names.index("t_f")])
    t_s = float(sigma[names.index("t_s")]) if "t_s" in names else 0.0
    zeta = np.array([P["zeta_x"], P["zeta_y"]])
    frames = []
    for t in np.linspace(0.0, t_r + t_f + t_s, n_frames):
        phase, lam = ((0, t / t_r) if t < t_r else (1, (t - t_r) / t_f) if t <= t_r + t_f or t_s == 0
                      else (2, (t - t_r - t_f) / t_s))
        q = k.reference(np.array([lam]), sigma, p)[phase, :n]
        angles = np.cumsum(q)
        joints = np.vstack([[0.0, 0.0], np.cumsum(lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1), 0)])
        phi = angles[-1]
        if phase == 0:  # held at the jaw centre, long axis along the hand's y axis
            centre, theta = joints[-1], phi
        elif phase == 1:
            bar = k.flight(np.array([lam]), sigma, p)
            centre, theta = bar[:2], bar[2]
        else:           # held at ζ
            c, s_ = np.cos(phi), np.sin(phi)
            centre, theta = joints[-1] + np.array([c * zeta[0] - s_ * zeta[1], s_ * zeta[0] + c * zeta[1]]), \
                phi + P["zeta_th"]
        half = P["L_o"] / 2 * np.array([-np.sin(theta), np.cos(theta)])
        frames.append((t, joints, np.stack([centre - half, centre + half]), phase))
    return frames


def regrasp_clearance(k, sigma, p, points=400):
    """``(t (points,), gaps (points, n))``: each link's capsule gap to the flying object over
    ``[t_r, t_g]`` (the ``clearance`` kernel), or None for a module without it."""
    if not hasattr(k, "clearance"):
        return None
    names = list(k.SIGMA)
    t_r, t_f = float(sigma[names.index("t_r")]), float(sigma[names.index("t_f")])
    lam = np.linspace(0.0, 1.0, points)
    return t_r + lam * t_f, k.clearance(lam[:, None], sigma, p)


def plot_regrasp(k, sigma, p, path, title, n_frames=14):
    """Write a PNG of a regrasp plan: the arm and the object (its capsule's width) at
    ``n_frames`` instants, and beside it each link's clearance to the object in flight."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    P = dict(zip(k.PARAMS, p))
    gaps = regrasp_clearance(k, sigma, p)
    fig, axes = plt.subplots(1, 2 if gaps is not None else 1, figsize=(12 if gaps is not None else 7, 6),
                             gridspec_kw={"width_ratios": [1.3, 1]} if gaps is not None else None)
    ax = axes[0] if gaps is not None else axes
    frames = regrasp_frames(k, sigma, p, n_frames)
    cmap = plt.get_cmap("viridis")
    # line widths in points from metres: the axes are equal, so one scale serves
    for i, (t, joints, bar, phase) in enumerate(frames):
        color = cmap(i / max(1, len(frames) - 1))
        ax.plot(joints[:, 0], joints[:, 1], "-o", color=color, lw=2, ms=3, alpha=0.8,
                label=f"t = {t:.2f} s" if i in (0, len(frames) - 1) else None)
        ax.plot(bar[:, 0], bar[:, 1], "-", color=("black", "crimson", "tab:blue")[phase], lw=3, alpha=0.8,
                solid_capstyle="round")
    ax.axhline(P["y_floor"], color="gray", ls="--", lw=1, label="floor")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("arm and object (black: held, red: in flight, blue: held at ζ while stopping)", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    if gaps is not None:
        t, g = gaps
        side = axes[1]
        for j in range(g.shape[1]):
            side.plot(t, 1e3 * g[:, j], lw=1.5, label=f"link {j + 1}")
        side.axhline(1e3 * P["clearance"], color="tab:red", ls="--", lw=1, label="required clearance")
        side.set_xlabel("t [s] (release to catch)")
        side.set_ylabel("capsule gap to the object [mm]")
        side.set_ylim(bottom=0.0)
        side.set_title(f"clearance in flight: least {1e3 * g.min():.1f} mm", fontsize=9)
        side.grid(alpha=0.3)
        side.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_regrasp_spatial(k, sigma, p, path, title, n_frames=12):
    """Write a PNG of a spatial regrasp plan (kernels with ``skeleton``): a 3-D view of the arm
    (skeleton and hand), the bar at ``n_frames`` instants over ``[0, t_g + t_s]`` (black: held,
    red: in flight, blue: held at the new grasp) and the bar centre's flight, and beside it each
    segment's sampled gap to the flying bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    P = dict(zip(k.PARAMS, p))
    names = list(k.SIGMA)
    t_r, t_f, t_s = (float(sigma[names.index(n)]) for n in ("t_r", "t_f", "t_s"))
    fig = plt.figure(figsize=(13, 6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    cmap = plt.get_cmap("viridis")
    seen = []
    for i, t in enumerate(np.linspace(0.0, t_r + t_f + t_s, n_frames)):
        phase, lam = ((0, t / t_r) if t < t_r else (1, (t - t_r) / t_f) if t <= t_r + t_f
                      else (2, (t - t_r - t_f) / t_s))
        pts = k.skeleton(np.array([lam]), sigma, p)[phase].reshape(-1, 3)
        seen.append(pts)
        arm, bar = pts[:-2], pts[-2:]
        color = cmap(i / max(1, n_frames - 1))
        ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], "-o", color=color, lw=2, ms=2, alpha=0.8,
                label=f"t = {t:.2f} s" if i in (0, n_frames - 1) else None)
        ax.plot(bar[:, 0], bar[:, 1], bar[:, 2], "-", color=("black", "crimson", "tab:blue")[phase], lw=3)
    lam = np.linspace(0.0, 1.0, 60)
    path_c = k.flight(lam[:, None], sigma, p)[:, :3]
    ax.plot(path_c[:, 0], path_c[:, 1], path_c[:, 2], ":", color="crimson", lw=1, label="bar centre in flight")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("arm, hand and bar (black: held, red: in flight, blue: held at the new grasp)", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    every = np.vstack(seen)  # one scale on the three axes: a cube around everything drawn
    mid, half = (every.max(0) + every.min(0)) / 2, (every.max(0) - every.min(0)).max() / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.view_init(elev=15, azim=-60)
    side = fig.add_subplot(1, 2, 2)
    t, g = regrasp_clearance(k, sigma, p)
    labels = [f"segment {j + 1}" for j in range(g.shape[1] - 1)] + ["hand"]
    for j in range(g.shape[1]):
        side.plot(t, 1e3 * g[:, j], lw=1.5, label=labels[j])
    side.axhline(1e3 * P["clearance"], color="tab:red", ls="--", lw=1, label="required clearance")
    side.set_xlabel("t [s] (release to catch)")
    side.set_ylabel("sampled capsule gap to the bar [mm]")
    side.set_ylim(bottom=0.0)
    side.set_title(f"clearance in flight: least {1e3 * g.min():.1f} mm (sampled; kept ≥ clearance + h/2)",
                   fontsize=9)
    side.grid(alpha=0.3)
    side.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
