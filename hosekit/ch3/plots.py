"""Figures of chapter 3 (Figs. 3.1-3.13 and the Ks x Fmax sweep), drawn from library results.

Each function returns ``(fig, ax)`` (or ``(fig, axes)``); saving is the caller's business
(:func:`hosekit.report.savefig`). Figures are drawn on the current backend (never switched), so
they show inline in JupyterLab; legends sit outside the data.
"""

from __future__ import annotations

import numpy as np

MODEL_COLORS = {"literal": "tab:blue", "net": "tab:gray", "one_sided": "tab:red",
                "load_only": "tab:orange"}
"""One colour per model of :data:`hosekit.ch3.experiments.MODELS`."""


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _axes(ax, figsize):
    """``(fig, ax)``: the figure of a given ``ax``, else a new figure of ``figsize`` inches."""
    if ax is None:
        return _plt().subplots(figsize=figsize)
    return ax.figure, ax


def _legend_right(ax, **kwargs):
    """A legend outside the axes, to their right."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8,
              **kwargs)


def _robot_colors(n):
    plt = _plt()
    cmap = plt.get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.9, n)]


def plot_path(path, spacing=None, n_robots=None, ax=None):
    """Fig. 3.5: the path ``H(s)``, with arc-length marks every metre and the start/goal.

    If ``spacing`` and ``n_robots`` are given, also the initial formation ``psi_H(0, L, i)``.
    """
    fig, ax = _axes(ax, (5.5, 4.5))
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
    _legend_right(ax)
    ax.set_title(f"Path of experiments A and B ({path.length:.2f} m, our choice)")
    return fig, ax


def plot_scene(path, trace, sample, ax=None):
    """Fig. 3.1: robots (green), their references ``H(s_i)`` (red) and the goal at one sample of
    a :class:`hosekit.ch3.experiments.Trace`; the hose drawn as straight segments."""
    fig, ax = _axes(ax, (6, 4.5))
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
    _legend_right(ax)
    return fig, ax


def plot_consensus_estimates(consensus_trace, loss_probability, ax=None):
    """Fig. 3.2: each robot's local estimate ``xi_i`` over time (minus the drift ``v t``)."""
    fig, ax = _axes(ax, (6.5, 4))
    t = consensus_trace.times
    drift = consensus_trace.truth - consensus_trace.truth[0]
    for i, color in enumerate(_robot_colors(consensus_trace.estimates.shape[1])):
        ax.plot(t, consensus_trace.estimates[:, i] - drift, color=color, label=f"robot {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("local estimate ξ_i − v t (m)")
    ax.set_title(f"Consensus on ξ with {100 * loss_probability:.0f} % of messages lost")
    _legend_right(ax)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_messages(consensus_trace, n_robots, ax=None):
    """Fig. 3.3: messages delivered at each step (out of ``n (n - 1)`` sent)."""
    fig, ax = _axes(ax, (6.5, 3))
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
    fig, ax = _axes(ax, (6.5, 3.8))
    error = trace.reference_error
    for i, color in enumerate(_robot_colors(error.shape[1])):
        ax.plot(trace.times, 100 * error[:, i], color=color, label=f"robot {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("reference-position error |P_i − H(s_i)| (cm)")
    ax.set_title(title)
    _legend_right(ax)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_distances(trace, spacing, title, ax=None):
    """Figs. 3.7, 3.9, 3.11, 3.13: ``|P_i - P_{i+1}|`` over time for every pair, and ``L``."""
    fig, ax = _axes(ax, (6.5, 3.8))
    distances = trace.distances
    for i, color in enumerate(_robot_colors(distances.shape[1])):
        ax.plot(trace.times, 100 * distances[:, i], color=color, label=f"robots {i}–{i + 1}")
    ax.axhline(100 * spacing, color="k", ls="--", lw=1, label=f"L = {100 * spacing:.0f} cm")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance |P_i − P_{i+1}| (cm)")
    ax.set_title(title)
    _legend_right(ax)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_growth_map(frame, x, y, xlabel, ylabel, title, labels=None, marker=None,
                    marker_label=None):
    """Heat maps of e_pos growth (%) over two unstated values, one column per model and one row
    per experiment (when ``frame`` has several), each cell annotated with its value.

    ``frame`` has columns ``model``, ``x``, ``y``, ``growth_percent`` (seed means) and optionally
    ``experiment``. Both axes are categorical (one cell per value, in order). The diverging
    colour scale is centred on 0 % and symmetric (``-m .. m`` with ``m`` the largest magnitude):
    red where the hose makes tracking worse than the unlinked design, blue where it helps.
    ``marker`` is an ``(x, y)`` cell to star (for example the thesis's setting); ``labels`` maps
    a model to its column title.
    """
    plt = _plt()
    from matplotlib.colors import Normalize

    labels = labels or {}
    models = list(dict.fromkeys(frame["model"]))
    experiments = (list(dict.fromkeys(frame["experiment"])) if "experiment" in frame
                   else [None])
    xs = sorted(frame[x].unique())
    ys = sorted(frame[y].unique())
    fig, axes = plt.subplots(len(experiments), len(models),
                             figsize=(max(3.6, 0.42 * len(xs)) * len(models) + 1.6,
                                      max(2.4, 0.36 * len(ys)) * len(experiments) + 1.4),
                             squeeze=False, layout="constrained")
    magnitude = max(1.0, float(np.nanmax(np.abs(frame["growth_percent"].to_numpy()))))
    norm = Normalize(vmin=-magnitude, vmax=magnitude)
    image = None
    for row, experiment in enumerate(experiments):
        part = frame if experiment is None else frame[frame["experiment"] == experiment]
        for column, model in enumerate(models):
            ax = axes[row, column]
            table = (part[part["model"] == model]
                     .pivot_table(index=y, columns=x, values="growth_percent")
                     .reindex(index=ys, columns=xs))
            values = table.to_numpy()
            image = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                                  values, cmap="RdBu_r", norm=norm, shading="flat")
            for (j, i), value in np.ndenumerate(values):
                if np.isfinite(value):
                    ax.text(i, j, f"{value:.0f}", ha="center", va="center", fontsize=6,
                            color="white" if abs(value) > 0.6 * magnitude else "black")
            if marker is not None and marker[0] in xs and marker[1] in ys:
                ax.plot(xs.index(marker[0]), ys.index(marker[1]), "*", ms=13, mfc="none",
                        mec="gold", mew=1.6, label=marker_label)
            ax.grid(False)
            ax.set_xticks(np.arange(len(xs)), [f"{v:g}" for v in xs], fontsize=7, rotation=90)
            ax.set_yticks(np.arange(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
            ax.set_xlabel(xlabel, fontsize=8)
            if column == 0:
                prefix = "" if experiment is None else f"Exp. {experiment}: "
                ax.set_ylabel(prefix + ylabel, fontsize=8)
            ax.set_title(labels.get(model, model), fontsize=8)
    fig.colorbar(image, ax=axes, label="e_pos growth vs Ks = 0 (%)", shrink=0.9)
    handles, names = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, names, loc="outside lower center", fontsize=8)
    fig.suptitle(title, fontsize=10)
    return fig, axes


def plot_growth_lines(summary, axis, xlabel, thesis_growth, labels=None, xscale="linear"):
    """Line plots of e_pos growth (%) against one unstated value, one panel per experiment, one
    line per model with its 95 % interval as a band; the thesis's growth dashed.

    ``summary`` comes from :func:`hosekit.ch3.tables.growth_summary` grouped by
    ``experiment, axis, model``; ``thesis_growth`` maps an experiment to the thesis's growth.
    """
    plt = _plt()
    labels = labels or {}
    experiments = list(dict.fromkeys(summary["experiment"]))
    fig, axes = plt.subplots(1, len(experiments), figsize=(5.0 * len(experiments) + 2.6, 3.9),
                             squeeze=False, sharey=True, layout="constrained")
    for ax, experiment in zip(axes[0], experiments, strict=True):
        part = summary[summary["experiment"] == experiment]
        for model, group in part.groupby("model", sort=False):
            group = group.sort_values(axis)
            color = MODEL_COLORS.get(model)
            ax.plot(group[axis], group["growth_percent"], "o-", color=color, ms=4,
                    label=labels.get(model, model))
            ax.fill_between(group[axis], group["growth_percent_low"],
                            group["growth_percent_high"], color=color, alpha=0.18, lw=0)
        ax.axhline(thesis_growth[experiment], color="k", ls="--", lw=1, label="thesis")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xscale(xscale)
        ax.set_xlabel(xlabel)
        ax.set_title(f"Experiment {experiment}", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("e_pos growth with the hose (%)")
    _legend_right(axes[0, -1])
    return fig, axes[0]


def plot_start_effect(summary, thesis_growth, labels=None):
    """Bars of e_pos growth (%) per model, robots starting at rest against at cruise speed, with
    95 % intervals; one panel per experiment. ``summary`` is grouped by
    ``experiment, start, model``."""
    plt = _plt()
    labels = labels or {}
    experiments = list(dict.fromkeys(summary["experiment"]))
    fig, axes = plt.subplots(1, len(experiments), figsize=(4.6 * len(experiments) + 2.4, 3.8),
                             squeeze=False, sharey=True, layout="constrained")
    starts = list(dict.fromkeys(summary["start"]))
    for ax, experiment in zip(axes[0], experiments, strict=True):
        part = summary[summary["experiment"] == experiment]
        models = list(dict.fromkeys(part["model"]))
        width = 0.8 / len(starts)
        for k, start in enumerate(starts):
            rows = part[part["start"] == start].set_index("model").loc[models]
            x = np.arange(len(models)) + (k - (len(starts) - 1) / 2) * width
            error = np.vstack([rows["growth_percent"] - rows["growth_percent_low"],
                               rows["growth_percent_high"] - rows["growth_percent"]])
            ax.bar(x, rows["growth_percent"], width, yerr=error, capsize=3,
                   color=["tab:blue", "tab:green"][k % 2], alpha=0.8,
                   label=f"robots start {'at rest' if start == 'rest' else 'at cruise speed'}")
        ax.axhline(thesis_growth[experiment], color="k", ls="--", lw=1, label="thesis")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xticks(np.arange(len(models)), [labels.get(m, m) for m in models], rotation=20,
                      ha="right", fontsize=8)
        ax.set_title(f"Experiment {experiment}", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].set_ylabel("e_pos growth with the hose (%)")
    _legend_right(axes[0, -1])
    return fig, axes[0]


def plot_increase_pattern(tables, labels=None):
    """Per robot, the e_pos increase with the hose (1e-3 m^2) for every model beside the
    thesis's (Tables 3.1, 3.2), one panel per experiment, with 95 % intervals.

    ``tables`` maps ``(experiment, model)`` to :func:`hosekit.ch3.experiments.increase_table`.
    """
    plt = _plt()
    labels = labels or {}
    experiments = list(dict.fromkeys(e for e, _ in tables))
    fig, axes = plt.subplots(1, len(experiments), figsize=(5.0 * len(experiments) + 2.6, 3.9),
                             squeeze=False, layout="constrained")
    for ax, experiment in zip(axes[0], experiments, strict=True):
        models = [m for e, m in tables if e == experiment]
        width = 0.8 / (len(models) + 1)
        first = tables[experiment, models[0]]
        robots = first["robot"].to_numpy()
        ax.bar(robots - 0.4 + width / 2, first["thesis"], width, color="k", alpha=0.75,
               label="thesis")
        for k, model in enumerate(models, start=1):
            table = tables[experiment, model]
            error = np.vstack([table["increase"] - table["increase_low"],
                               table["increase_high"] - table["increase"]])
            ax.bar(robots - 0.4 + (k + 0.5) * width, table["increase"], width, yerr=error,
                   capsize=2, color=MODEL_COLORS.get(model), label=labels.get(model, model))
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xticks(robots, [f"robot {i}" for i in robots])
        ax.set_ylabel("e_pos increase with the hose (1e-3 m²)")
        ax.set_title(f"Experiment {experiment}", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    _legend_right(axes[0, -1])
    return fig, axes[0]


def _edges(centers):
    centers = np.asarray(centers, dtype=float)
    if centers.size == 1:
        return np.array([centers[0] - 0.5, centers[0] + 0.5])
    mids = (centers[1:] + centers[:-1]) / 2
    return np.concatenate([[2 * centers[0] - mids[0]], mids, [2 * centers[-1] - mids[-1]]])
