"""Figures of chapter 3 (Figs. 3.1-3.13 and the Ks x Fmax sweep), drawn from library results.

Each function returns ``(fig, ax)`` (or ``(fig, axes)``); saving is the caller's business
(:func:`hosekit.report.savefig`). matplotlib is imported lazily.
"""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _robot_colors(n):
    plt = _plt()
    cmap = plt.get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.9, n)]


def plot_path(path, spacing=None, n_robots=None, ax=None):
    """Fig. 3.5: the path ``H(s)``, with arc-length marks every metre and the start/goal.

    If ``spacing`` and ``n_robots`` are given, also the initial formation ``psi_H(0, L, i)``.
    """
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
    else:
        fig = ax.figure
    s = np.linspace(0.0, path.length, 600)
    xy = path.point(s)
    ax.plot(xy[:, 0], xy[:, 1], color="0.3", lw=2, label="path H(s)")
    for mark in np.arange(0.0, path.length, 1.0):
        x, y = path.point(mark)
        ax.plot(x, y, "k|", ms=10)
        ax.annotate(f"s={mark:.0f} m", (x, y), textcoords="offset points", xytext=(4, -12),
                    fontsize=8)
    goal = path.point(path.length)
    ax.plot(*goal, "o", ms=14, mfc="none", mec="tab:red", mew=2, label="goal H(length)")
    if spacing is not None and n_robots is not None:
        start = path.point(path.formation(0.0, spacing, n_robots))
        ax.plot(start[:, 0], start[:, 1], "s", color="tab:blue", ms=5,
                label=f"initial formation (L = {spacing} m)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"Path of experiments A and B ({path.length:.2f} m, our choice)")
    return fig, ax


def plot_scene(path, trace, sample, ax=None):
    """Fig. 3.1: robots (green), their references ``H(s_i)`` (red) and the goal at one sample of
    a :class:`hosekit.ch3.experiments.Trace`; the hose drawn as straight segments."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4.5))
    else:
        fig = ax.figure
    s = np.linspace(-0.3, path.length, 600)
    xy = path.point(s)
    ax.plot(xy[:, 0], xy[:, 1], "--", color="0.6", lw=1, label="path H(s)")
    robots = trace.positions[sample]
    references = trace.references[sample]
    ax.plot(robots[:, 0], robots[:, 1], "-", color="k", lw=2.5, alpha=0.6,
            label="hose (straight segments)")
    ax.plot(references[:, 0], references[:, 1], "o", color="tab:red", ms=7,
            label="references H(s_i)")
    ax.plot(robots[:, 0], robots[:, 1], "o", color="tab:green", ms=7, label="robots P_i")
    for i, (x, y) in enumerate(robots):
        ax.annotate(f"{i}", (x, y), textcoords="offset points", xytext=(5, 5), fontsize=8)
    start = path.point(-0.3)
    ax.plot(*start, "s", color="0.3", ms=10, label="fluid source")
    goal = path.point(path.length)
    ax.plot(*goal, "o", ms=16, mfc="none", mec="tab:blue", mew=2, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Robots, references and goal at t = {trace.times[sample]:.1f} s")
    ax.legend(loc="upper left", fontsize=8)
    return fig, ax


def plot_consensus_estimates(consensus_trace, loss_probability, ax=None):
    """Fig. 3.2: each robot's local estimate ``xi_i`` over time (minus the drift ``v t``)."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 4))
    else:
        fig = ax.figure
    t = consensus_trace.times
    drift = consensus_trace.truth - consensus_trace.truth[0]
    for i, color in enumerate(_robot_colors(consensus_trace.estimates.shape[1])):
        ax.plot(t, consensus_trace.estimates[:, i] - drift, color=color, label=f"robot {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("local estimate ξ_i − v t (m)")
    ax.set_title(f"Consensus on ξ with {100 * loss_probability:.0f} % of messages lost")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_messages(consensus_trace, n_robots, ax=None):
    """Fig. 3.3: messages delivered at each step (out of ``n (n - 1)`` sent)."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 3))
    else:
        fig = ax.figure
    t = consensus_trace.times[1:]
    ax.vlines(t, 0, consensus_trace.delivered, color="tab:blue", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("messages delivered per step")
    ax.set_ylim(0, max(1, consensus_trace.delivered.max()) + 0.5)
    ax.set_title(f"Delivered messages ({n_robots * (n_robots - 1)} sent per step); "
                 f"mean {consensus_trace.delivered.mean():.2f}")
    ax.grid(alpha=0.3, axis="y")
    return fig, ax


def plot_block_diagram():
    """Fig. 3.4: the local control of robot ``i`` in the distributed scheme, drawn with boxes."""
    plt = _plt()
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    fig, ax = plt.subplots(figsize=(11, 4.4))
    ax.set_xlim(0, 11)
    ax.set_ylim(0, 4.4)
    ax.axis("off")
    width, height = 2.1, 1.1
    boxes = {
        "network": (0.1, 3.2, "Communication network\n(each message lost\nwith probability p)"),
        "consensus": (2.9, 3.2, "Consensus module i\neq. 3.5\nξ̇_i = v − Σ_j a_ij (ξ_i − ξ_j)"),
        "cooperation": (5.7, 3.2, "Cooperation module i\neq. 3.6 (PI)\nu_i = v + Kp ê_i + Ki ∫ê_i"),
        "path": (8.5, 3.2, "Path tracking module i\nṡ_i = u_i\nvirtual robot H(s_i)"),
        "tracker": (8.5, 0.8, "Reference tracker i\nPI in x and y\nF_i, clamped to Fmax_i"),
        "robot": (5.7, 0.8, "Robot i on the hose\neq. 3.2, 3.3\nm V̇_i = F'_i − T_{i−1} + T_i"),
        "neighbours": (2.9, 0.8, "Robots i − 1, i + 1\n(spring chain)"),
    }
    centers = {}
    for key, (x, y, text) in boxes.items():
        color = "#f4f4f4" if key in ("network", "neighbours") else "#e8f0fa"
        ax.add_patch(FancyBboxPatch((x, y - height / 2), width, height,
                                    boxstyle="round,pad=0.05", fc=color, ec="0.2"))
        ax.text(x + width / 2, y, text, ha="center", va="center", fontsize=8)
        centers[key] = (x + width / 2, y)

    def arrow(start, end, label, dy=0.12):
        ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=12,
                                     color="0.15", shrinkA=0, shrinkB=0))
        ax.text((start[0] + end[0]) / 2, (start[1] + end[1]) / 2 + dy, label, ha="center",
                va="center", fontsize=8, color="0.1")

    def right(key, dy=0.0):
        return centers[key][0] + width / 2 + 0.05, centers[key][1] + dy

    def left(key, dy=0.0):
        return centers[key][0] - width / 2 - 0.05, centers[key][1] + dy

    arrow(right("network", 0.2), left("consensus", 0.2), "ξ_j, j ≠ i")
    arrow(left("consensus", -0.2), right("network", -0.2), "ξ_i", dy=-0.15)
    arrow(right("consensus"), left("cooperation"), "ξ_i")
    arrow(right("cooperation", 0.2), left("path", 0.2), "u_i")
    arrow(left("path", -0.2), right("cooperation", -0.2), "s_i", dy=-0.15)
    top = (centers["path"][0], centers["path"][1] - height / 2 - 0.05)
    bottom = (centers["tracker"][0], centers["tracker"][1] + height / 2 + 0.05)
    ax.add_patch(FancyArrowPatch(top, bottom, arrowstyle="-|>", mutation_scale=12,
                                 color="0.15", shrinkA=0, shrinkB=0))
    ax.text(top[0] + 0.1, (top[1] + bottom[1]) / 2, "reference H(s_i)", ha="left",
            va="center", fontsize=8)
    arrow(left("tracker", 0.2), right("robot", 0.2), "F_i")
    arrow(right("robot", -0.2), left("tracker", -0.2), "P_i", dy=-0.15)
    arrow(right("neighbours", 0.2), left("robot", 0.2), "hose")
    arrow(left("robot", -0.2), right("neighbours", -0.2), "P_i", dy=-0.15)
    ax.set_title("Local control of robot i in the distributed asynchronous scheme (Fig. 3.4)")
    return fig, ax


def plot_reference_error(trace, title, ax=None):
    """Figs. 3.6, 3.8, 3.10, 3.12: ``|P_i - H(s_i)|`` over time for every robot."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
    else:
        fig = ax.figure
    error = trace.reference_error
    for i, color in enumerate(_robot_colors(error.shape[1])):
        ax.plot(trace.times, 100 * error[:, i], color=color, label=f"robot {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("reference-position error |P_i − H(s_i)| (cm)")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_distances(trace, spacing, title, ax=None):
    """Figs. 3.7, 3.9, 3.11, 3.13: ``|P_i - P_{i+1}|`` over time for every pair, and ``L``."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
    else:
        fig = ax.figure
    distances = trace.distances
    for i, color in enumerate(_robot_colors(distances.shape[1])):
        ax.plot(trace.times, 100 * distances[:, i], color=color, label=f"robots {i}–{i + 1}")
    ax.axhline(100 * spacing, color="k", ls="--", lw=1, label=f"L = {100 * spacing:.0f} cm")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance |P_i − P_{i+1}| (cm)")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_sweep(frame, title):
    """Heat map(s) of e_pos growth (%) over Ks (x) and the weak robot's Fmax (y).

    ``frame`` has columns ``Ks, weak_fmax, growth_percent`` and optionally ``force_bound``
    (one panel per value). A diverging colour map centred on 0 %: red where the hose makes
    tracking worse, blue where it helps.
    """
    plt = _plt()
    from matplotlib.colors import TwoSlopeNorm

    groups = list(frame.groupby("force_bound")) if "force_bound" in frame else [("", frame)]
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.2), squeeze=False)
    values = frame["growth_percent"].to_numpy()
    low, high = min(values.min(), -1.0), max(values.max(), 1.0)
    norm = TwoSlopeNorm(vcenter=0.0, vmin=low, vmax=high)
    image = None
    for ax, (name, group) in zip(axes[0], groups, strict=True):
        table = group.pivot(index="weak_fmax", columns="Ks", values="growth_percent")
        ks, fmax = table.columns.to_numpy(), table.index.to_numpy()
        image = ax.pcolormesh(_edges(ks), _edges(fmax), table.to_numpy(), cmap="RdBu_r",
                              norm=norm, shading="flat")
        ax.set_xlabel("hose stiffness Ks (N/m)")
        ax.set_ylabel("weak robot's Fmax (N)")
        ax.set_title(f"Fmax bounds the {name} force" if name else title, fontsize=10)
        ax.plot([40], [2.5], "k*", ms=10, label="thesis setting")
        ax.legend(loc="lower right", fontsize=8)
    fig.colorbar(image, ax=axes[0].tolist(), label="e_pos growth vs Ks = 0 (%)")
    fig.suptitle(title, fontsize=11)
    return fig, axes[0]


def _edges(centers):
    centers = np.asarray(centers, dtype=float)
    if centers.size == 1:
        return np.array([centers[0] - 0.5, centers[0] + 0.5])
    mids = (centers[1:] + centers[:-1]) / 2
    return np.concatenate([[2 * centers[0] - mids[0]], mids, [2 * centers[-1] - mids[-1]]])
