"""Figures of the §2.2 proof-of-concept experiments (Figs. 2.2–2.7) from the runs of
:mod:`hosekit.ch2.experiments`. Every function returns ``fig, axes``; saving is
:func:`hosekit.report.savefig`."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hosekit import bspline
from hosekit.ch2.experiments import ROBOT_NAMES, LineFollowingRun, PathRun
from hosekit.ch2.heuristics import segment_box
from hosekit.plotting import HOSE_COLOR, ROBOT_COLOR

STATE_COLORS = {"stretching": "#c92a2a", "advancing": "#2f9e44", "shrinking": "#1971c2"}
ROBOT_LINE_COLORS = ("#e8590c", "#7048e8", "#0c8599")


def _draw_box(ax, box, color, label=None):
    corners = np.vstack([box.corners, box.corners[:1]])
    ax.plot(*corners.T, "--", color=color, lw=1.2, label=label)


def segment_measure_figure(run: LineFollowingRun, frames=None):
    """Fig. 2.2: the box enclosing the hose segment ahead of the middle robot, at a folded and
    at a stretched instant, with its sides and their ratio."""
    if frames is None:
        stretched = np.flatnonzero(run.states[:, 0] != "stretching")
        frames = (0, int(stretched[0]) + 10 if stretched.size else len(run.times) - 1)
    fig, axes = plt.subplots(1, len(frames), figsize=(5.5 * len(frames), 4.2))
    for ax, k in zip(np.atleast_1d(axes), frames, strict=True):
        k = min(int(k), len(run.times) - 1)
        curve = bspline.evaluate(run.knots, run.control_points[k],
                                 np.linspace(0, run.robot_knots[0], 300))
        ax.plot(*curve.T, color="0.6", lw=2, label="cable")
        segment = run.segment(k, 1, 120)
        ax.plot(*segment.T, color=HOSE_COLOR, lw=3, label="segment ahead of robot 2")
        box = segment_box(segment, run.heading)
        state = run.states[k, 0]
        _draw_box(ax, box, STATE_COLORS[state], label="enclosing box")
        ax.plot(*run.positions[k].T, "o", color=ROBOT_COLOR, ms=9, label="robots")
        for r, position in enumerate(run.positions[k]):
            ax.annotate(f"R{r + 1}", position, textcoords="offset points", xytext=(-4, -16))
        ax.set_title(f"t = {run.times[k]:.1f} s: length {box.length * 100:.1f} cm, width "
                     f"{box.width * 100:.1f} cm\nratio {box.ratio:.2f} -> robot 2 {state}",
                     fontsize=10)
        ax.set_aspect("equal")
        ax.margins(0.15)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    np.atleast_1d(axes)[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("Hose state measure (Fig. 2.2): width / length of the box enclosing the "
                 "segment, in the leader's heading frame")
    fig.tight_layout()
    return fig, axes


def pick_frames(run: LineFollowingRun, n_frames: int = 6) -> list[int]:
    """Snapshot indices: the start, then the first instants of new state combinations of the
    two trailing robots (the events of Fig. 2.3), topped up with evenly spaced instants."""
    picks, seen = [0], {tuple(run.states[0])}
    for k in range(1, len(run.times)):
        combo = tuple(run.states[k])
        if combo not in seen and len(picks) < n_frames:
            seen.add(combo)
            picks.append(k)
    spare = [int(k) for k in np.linspace(0, len(run.times) - 1, 3 * n_frames)]
    for k in spare:
        if len(picks) >= n_frames:
            break
        if all(abs(k - p) > 20 for p in picks):
            picks.append(k)
    return sorted(picks)


def line_following_figure(run: LineFollowingRun, n_frames: int = 6):
    """Fig. 2.3: six snapshots of the line-following run, each robot labelled with its state
    and the ratio of its segment's box."""
    frames = pick_frames(run, n_frames)
    rows = (len(frames) + 2) // 3
    fig, axes = plt.subplots(rows, 3, figsize=(15, 3.3 * rows), squeeze=False)
    lengths = run.robot_knots
    for ax, k, letter in zip(axes.flat, frames, "abcdefghi", strict=False):
        curve = bspline.evaluate(run.knots, run.control_points[k], np.linspace(0, lengths[0], 300))
        ax.plot(*curve.T, color=HOSE_COLOR, lw=2.5)
        ax.axhline(0.0, color="k", lw=0.8, ls=":")
        for follower in (1, 2):
            state = run.states[k, follower - 1]
            _draw_box(ax, segment_box(run.segment(k, follower, 80), run.heading),
                      STATE_COLORS[state])
        ax.plot(*run.positions[k].T, "o", color=ROBOT_COLOR, ms=9)
        ax.annotate("R1 leader", run.positions[k, 0], textcoords="offset points",
                    xytext=(-20, 12), fontsize=8)
        for follower in (1, 2):
            state, ratio = run.states[k, follower - 1], run.ratios[k, follower - 1]
            ax.annotate(f"R{follower + 1} {state}\nratio {ratio:.2f}",
                        run.positions[k, follower], textcoords="offset points",
                        xytext=(-30, 12 if follower == 1 else -30), fontsize=8,
                        color=STATE_COLORS[state])
        centre = run.positions[k, :, 0].mean()
        ax.set_xlim(centre - 1.0, centre + 1.0)
        ax.set_ylim(-0.45, 0.45)
        ax.set_aspect("equal")
        ax.set_title(f"({letter}) t = {run.times[k]:.1f} s", fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    for ax in axes.flat[len(frames):]:
        ax.set_visible(False)
    handles = [plt.Line2D([], [], color=c, ls="--", label=f"box: {s}")
               for s, c in STATE_COLORS.items()]
    handles.append(plt.Line2D([], [], color="k", ls=":", label="the line to follow"))
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9)
    fig.suptitle("Following a line (Fig. 2.3): the leader drives along +x; each trailing robot's "
                 "speed comes from its segment's state")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig, axes


def path_following_figure(run: PathRun, title: str, fractions=(0.08, 0.5, 1.0)):
    """Figs. 2.4–2.7: the path (black), the robots (green, with a line along their velocity)
    and their references (red, with a line along the path) at the beginning, middle and end,
    and each robot's distance to its reference over time."""
    fig = plt.figure(figsize=(15, 8))
    grid = fig.add_gridspec(2, 3, height_ratios=(1.35, 1))
    last = len(run.times) - 1
    path = run.path.point(np.linspace(0.0, run.path.length, 400))
    for column, fraction in enumerate(fractions):
        ax = fig.add_subplot(grid[0, column])
        k = min(last, int(round(fraction * last)))
        ax.plot(*path.T, color="k", lw=1.2, label="path")
        if run.control_points is not None:
            curve = bspline.evaluate(run.knots, run.control_points[k],
                                     np.linspace(0, run.knots[-1], 300))
            ax.plot(*curve.T, color=HOSE_COLOR, lw=1.5, alpha=0.8, label="cable")
        scale = 0.12
        heading = np.column_stack([np.cos(run.reference_headings[k]),
                                   np.sin(run.reference_headings[k])])
        for r in range(run.positions.shape[1]):
            ref, pos = run.references[k, r], run.positions[k, r]
            velocity = run.velocities[k, r]
            speed = np.hypot(*velocity)
            direction = velocity / speed if speed > 1e-6 else np.zeros(2)
            ax.plot(*np.column_stack([ref, ref + scale * heading[r]]), color="#e03131", lw=1.5)
            ax.plot(*np.column_stack([pos, pos + scale * direction]), color="#2f9e44", lw=1.5)
            ax.plot(*ref, "o", color="#e03131", ms=7, label="reference" if r == 0 else None)
            ax.plot(*pos, "o", color="#2f9e44", ms=7, label="robot" if r == 0 else None)
            ax.annotate(f"R{r + 1}", pos, textcoords="offset points", xytext=(5, -13),
                        fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlim(-0.3, 3.1)
        ax.set_ylim(-0.4, 2.0)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"({'abc'[column]}) t = {run.times[k]:.1f} s", fontsize=10)
        if column == 0:
            ax.legend(loc="upper left", fontsize=8)
    ax = fig.add_subplot(grid[1, :])
    for r, name in enumerate(ROBOT_NAMES):
        label = f"R{r + 1} ({name})"
        if run.extra.get("switched_off_robot") == r:
            label += ", switched off"
        if run.extra.get("slowed_robot") == r:
            label += ", slowed"
        ax.plot(run.times, 100 * run.errors[:, r], color=ROBOT_LINE_COLORS[r], lw=1.3,
                label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance to reference (cm)")
    ax.legend(loc="upper left", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    return fig, fig.axes
