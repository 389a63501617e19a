"""Figures of the GEDS hose model (thesis §2.3, chapter 2). Every function returns ``fig, ax``
or draws on a given ``ax``; saving is :func:`hosekit.report.savefig`."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hosekit import bspline
from hosekit.plotting import HOSE_COLOR, ROBOT_COLOR, draw_hose


def bspline_figure(n_control: int = 7, seed: int = 3):
    """Fig. 2.9: a cubic B-spline with its control polygon (random ordinates drawn from
    ``seed``, named in the title), and its basis functions."""
    rng = np.random.default_rng(seed)
    knots = bspline.clamped_knots(n_control, 1.0)
    control = np.column_stack([np.linspace(0, 1, n_control),
                               0.3 * rng.standard_normal(n_control)])
    u = np.linspace(0, 1, 400)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    curve = bspline.evaluate(knots, control, u)
    left.plot(*curve.T, color=HOSE_COLOR, lw=2.5, label="q(u), eq. 2.2")
    left.plot(*control.T, "o--", color="0.45", ms=6, lw=1, label="control points p_i")
    for i, point in enumerate(control):
        left.annotate(f"p{i}", point, textcoords="offset points", xytext=(4, 6), fontsize=9)
    left.set_xlabel("x")
    left.set_ylabel("y")
    left.set_title(f"cubic B-spline, {n_control} random control points (seed {seed})")
    left.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=8)
    basis = bspline.basis_matrix(knots, u)
    for i in range(n_control):
        right.plot(u, basis[:, i], lw=1.8, label=f"N{i},3")
    right.plot(np.unique(knots), np.zeros(np.unique(knots).size), "k|", ms=14, label="knots")
    right.set_xlabel("u (normalised rest arc length)")
    right.set_ylabel("N_i,3(u)")
    right.set_title("Cox–de Boor basis functions (clamped, uniform)")
    right.legend(ncol=4, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15))
    right.set_ylim(-0.05, 1.05)
    fig.tight_layout()
    return fig, (left, right)


def uniform_selection_figure(centerline: np.ndarray, n_control: int = 10):
    """Fig. 2.12: uniform selection of the interpolating points on a sampled hose, and the
    cubic spline through them (legend below the axes, off the curves)."""
    samples = bspline.uniform_samples(centerline, n_control, snap=True)
    knots, control = bspline.interpolate(samples, bspline.polyline_length(centerline))
    spline = bspline.evaluate(knots, control, np.linspace(0, knots[-1], 400))
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(*centerline.T, color="k", lw=3, label="sampled hose centerline")
    ax.plot(*spline.T, "--", color="#4dabf7", lw=1.5, label="interpolating cubic B-spline")
    ax.plot(*samples.T, "o", color="red", ms=7, label=f"selected points (n = {n_control})")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=3, fontsize=8)
    length = bspline.polyline_length(centerline)
    ax.set_title(f"uniform selection of {n_control} interpolating points\n"
                 f"(equal arc lengths on a {length:.2f} m centerline)", fontsize=10)
    return fig, ax


def director_frames_figure(hose, n_frames: int = 9):
    """Fig. 2.8: the Cosserat frames [e1, e2, e3](u) along a simulated hose (e3 = tangent,
    e1 in the floor plane, e2 out of the plane, shown as a dot)."""
    fig, ax = plt.subplots(figsize=(6.5, 5))
    draw_hose(ax, hose, robots=False, label="hose q(u)", lw=1.5, alpha=0.6)
    u = np.linspace(0, hose.params.length, n_frames)
    origin = hose.evaluate(u)
    tangent = hose.tangents(u)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    scale = 0.08 * hose.params.length
    ax.quiver(*origin.T, *(scale * tangent).T, color="#2f9e44", angles="xy", scale_units="xy",
              scale=1, width=0.008, zorder=3, label="e3 (tangent)")
    ax.quiver(*origin.T, *(scale * normal).T, color="#e8590c", angles="xy", scale_units="xy",
              scale=1, width=0.008, zorder=3, label="e1 (in the floor plane)")
    ax.plot(*origin.T, "o", mfc="white", mec="#7048e8", ms=7, zorder=4,
            label="e2 (out of the plane)")
    ax.margins(0.15)
    for k in (0, n_frames - 1):
        ax.annotate(f"u = {u[k]:g} m", origin[k], textcoords="offset points", xytext=(6, -14))
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Cosserat director frames E(u) = [e1, e2, e3, r](u)")
    return fig, ax


def section_figure(hose, u: float):
    """Fig. 2.10: the hose section at ``u``: centre c, tangent t, and the section's directors
    n, b (the twist angle theta is measured between n and the floor-plane normal)."""
    fig, (plan, section) = plt.subplots(1, 2, figsize=(10, 4.2))
    draw_hose(plan, hose, robots=False, label="hose")
    centre = hose.evaluate([u])[0]
    tangent = hose.tangents([u])[0]
    normal = np.array([-tangent[1], tangent[0]])
    radius = hose.params.outer_radius
    scale = 0.12 * hose.params.length
    plan.quiver(*centre, *(scale * tangent), color="#2f9e44", angles="xy", scale_units="xy",
                scale=1, label="t (tangent)")
    plan.plot(*np.column_stack([centre - scale * normal, centre + scale * normal]), "-",
              color="#e8590c", lw=2, label="section plane (seen edge-on)")
    plan.legend(loc="best", fontsize=8)
    plan.set_title(f"plan view, section at u = {u:g} m")
    angle = np.linspace(0, 2 * np.pi, 200)
    section.fill(radius * np.cos(angle) * 1e3, radius * np.sin(angle) * 1e3, color="#dee2e6")
    inner = hose.params.inner_radius
    section.fill(inner * np.cos(angle) * 1e3, inner * np.sin(angle) * 1e3, color="white")
    theta = 0.5
    for vec, name, colour in (((np.cos(theta), np.sin(theta)), "n", "#e8590c"),
                              ((-np.sin(theta), np.cos(theta)), "b", "#7048e8")):
        section.annotate("", xy=(1.6e3 * radius * vec[0], 1.6e3 * radius * vec[1]),
                         xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": colour,
                                                    "lw": 2})
        section.text(1.75e3 * radius * vec[0], 1.75e3 * radius * vec[1], name, color=colour)
    section.plot([0, 1.6e3 * radius], [0, 0], "k:", lw=1)
    section.text(0.55e3 * radius, 0.12e3 * radius, "θ")
    section.plot(0, 0, "o", mfc="white", mec="#2f9e44", ms=9)
    section.text(0.15e3 * radius, -0.35e3 * radius, "t (out of page)", color="#2f9e44")
    section.set_xlim(-2.1e3 * radius, 2.1e3 * radius)
    section.set_ylim(-2.1e3 * radius, 2.1e3 * radius)
    section.set_aspect("equal")
    section.set_xlabel("in-plane normal (mm)")
    section.set_ylabel("vertical (mm)")
    section.set_title("hose section: centre c, directors n, b; twist θ")
    fig.tight_layout()
    return fig, (plan, section)


def internal_forces_figure(hose):
    """Fig. 2.11: the forces induced by the potential energy of a deformed hose: stretching
    (axial force along the hose, and -dU_s/dp on the control points) and bending (moment, and
    -dU_b/dp). Twisting (Fig. 2.11b) is identically zero for a planar hose (see
    :mod:`hosekit.geds.energy`)."""
    u = np.linspace(0, hose.params.length, 300)
    points = hose.evaluate(u)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    panels = (("stretching", hose.stretching_force_density(u), "axial force E A ε_s (N)"),
              ("bending", hose.bending_moment(u), "bending moment E I ε_b (N m)"))
    for ax, (part, field, unit) in zip(axes, panels, strict=True):
        sc = ax.scatter(*points.T, c=field, cmap="coolwarm", s=8,
                        vmin=-np.abs(field).max(), vmax=np.abs(field).max())
        fig.colorbar(sc, ax=ax, label=unit, shrink=0.8)
        force = -hose.energy_gradient(part)
        scale = 0.15 * hose.params.length / max(np.abs(force).max(), 1e-12)
        ax.quiver(*hose.control_points.T, *(scale * force).T, angles="xy", scale_units="xy",
                  scale=1, color="k", width=0.005,
                  label=f"-∂U/∂p ({part}), max {np.abs(force).max():.3g} N")
        ax.plot(*hose.control_points.T, "o", color="0.5", ms=4)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{part} forces")
        ax.margins(0.12)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), fontsize=8)
    fig.tight_layout()
    return fig, axes


def robots_forces_figure(hose, forces, title="robots holding the hose"):
    """Fig. 2.1(b): a hose with its robots and the force each exerts on it (arrows, N)."""
    fig, ax = plt.subplots(figsize=(6.5, 5))
    draw_hose(ax, hose)
    positions = hose.robot_positions()
    scale = 0.2 * hose.params.length / max(np.linalg.norm(forces, axis=1).max(), 1e-12)
    ax.quiver(*positions.T, *(scale * forces).T, angles="xy", scale_units="xy", scale=1,
              color=ROBOT_COLOR, width=0.007, label="robot force on the hose")
    for position, force in zip(positions, forces, strict=True):
        ax.annotate(f"{np.linalg.norm(force):.2f} N", position, textcoords="offset points",
                    xytext=(8, 8), fontsize=9)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    return fig, ax


def drag_figure(run, n_snapshots: int = 8):
    """Hose snapshots while a robot drags the tip, and the robot's force against time."""
    fig, (plan, force_ax) = plt.subplots(1, 2, figsize=(11, 4.5))
    picks = np.linspace(0, len(run.times) - 1, n_snapshots).astype(int)
    colours = plt.cm.viridis(np.linspace(0, 1, n_snapshots))
    for pick, colour in zip(picks, colours, strict=True):
        curve = bspline.evaluate(run.hose.knots, run.control_points[pick],
                                 np.linspace(0, run.hose.params.length, 150))
        plan.plot(*curve.T, color=colour, lw=2, label=f"t = {run.times[pick]:.1f} s")
    plan.plot(*run.robot_path[:, 0].T, ":", color=ROBOT_COLOR, lw=1.5, label="robot path")
    plan.plot(0, 0, "ks", ms=7, label="source")
    plan.set_aspect("equal")
    plan.set_xlabel("x (m)")
    plan.set_ylabel("y (m)")
    plan.legend(fontsize=7, loc="best")
    plan.set_title("hose snapshots")
    magnitude = np.linalg.norm(run.robot_forces[:, 0], axis=1)
    force_ax.plot(run.times[1:], run.robot_forces[:, 0, 0], lw=1, label="F_x")
    force_ax.plot(run.times[1:], run.robot_forces[:, 0, 1], lw=1, label="F_y")
    force_ax.plot(run.times[1:], magnitude, "k", lw=2, label="|F|")
    force_ax.set_xlabel("time (s)")
    force_ax.set_ylabel("force the robot exerts (N)")
    force_ax.legend()
    force_ax.set_title("robot force (eq. 2.23, 2.27)")
    fig.tight_layout()
    return fig, (plan, force_ax)


def convergence_figure(table):
    """Relative error of the validation cases against the number of control points."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for case, rows in table.groupby("case"):
        rows = rows.sort_values("n_control")
        if len(rows) > 1:
            ax.loglog(rows["n_control"], rows["rel_error"].clip(lower=1e-16), "o-", label=case)
    ax.set_xticks(sorted(table["n_control"].unique()))
    ax.get_xaxis().set_major_formatter(plt.matplotlib.ticker.ScalarFormatter())
    ax.minorticks_off()
    ax.set_xlabel("number of control points")
    ax.set_ylabel("relative error")
    ax.legend(fontsize=8)
    ax.set_title("convergence in the number of control points")
    return fig, ax
