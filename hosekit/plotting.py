"""Shared plot style and colours of the suite, and the drawing of a GEDS hose that every chapter
reuses. Library plotting draws on the current backend (never switches it); saving is
:func:`hosekit.report.savefig`."""

from __future__ import annotations

import matplotlib.pyplot as plt

HOSE_COLOR = "#1f3b73"
ROBOT_COLOR = "#d9480f"


def style() -> None:
    """The suite's plot style: readable sizes, light grid."""
    plt.rcParams.update({"figure.dpi": 110, "font.size": 10, "axes.grid": True,
                         "grid.alpha": 0.3, "axes.spines.top": False,
                         "axes.spines.right": False, "legend.frameon": False})


def draw_hose(ax, hose, control_polygon: bool = False, robots: bool = True, color=HOSE_COLOR,
              label: str | None = "hose", lw: float = 2.5, alpha: float = 1.0):
    """Draw a :class:`~hosekit.geds.Hose` (centerline, source, robots) on ``ax`` (metres)."""
    points = hose.points(201)
    ax.plot(points[:, 0], points[:, 1], color=color, lw=lw, alpha=alpha, label=label,
            solid_capstyle="round")
    if control_polygon:
        ax.plot(*hose.control_points.T, "o--", color="0.5", ms=4, lw=0.8,
                label="control points")
    if hose.source != "free":
        ax.plot(*points[0], "ks", ms=7, label="source" if label else None)
    if robots and hose.n_robots:
        ax.plot(*hose.robot_positions().T, "o", color=ROBOT_COLOR, ms=9,
                label="robots" if label else None)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
