"""Figures of thesis §5.8–5.9 (the hose carried by a team of robots) and of the team-size study.

Every function returns ``(fig, ax)`` or ``(fig, axes)``; saving is
:func:`hosekit.report.savefig`. Rates are drawn in percent with the confidence intervals of
:func:`hosekit.stats.summarise` as error bars.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from hosekit.ch5.plots import mark_not_run
from hosekit.ch5.team import ALGORITHM_LABELS
from hosekit.deploy.base import ROBOT_COLOURS

RATE_TITLES = {"success": "success rate (goal reached)", "failure": "failure rate",
               "inconclusive": "inconclusive rate (step limit reached)",
               "blocked": "blocked (infeasible move) rate"}
SERIES_COLOURS = {("q_learning", 0.5): "#74c0fc", ("trq", 0.5): "#1864ab",
                  ("q_learning", 0.2): "#ffc078", ("trq", 0.2): "#d9480f"}


def _seeds_text(summary) -> str:
    """``" (3 seeds)"`` (or ``" (2-3 seeds)"``) from ``summary``'s ``n_seeds``, else ``""``."""
    if "n_seeds" not in summary or summary["n_seeds"].isna().all():
        return ""
    low, high = int(summary["n_seeds"].min()), int(summary["n_seeds"].max())
    return f" ({low} seeds)" if low == high else f" ({low}-{high} seeds)"


def rate_bars(summary, rate: str, reward_codes=None, title: str | None = None):
    """Figs. 5.20–5.22: ``rate`` (percent) by reward system, one bar per algorithm and cell
    size present in ``summary`` (grouped by ``cell_size``, ``algorithm``, ``reward_code``),
    with CI error bars over seeds. Only the reward systems that ran are on the axis (unless
    ``reward_codes`` names them); a bar a series did not run is marked "not run", never drawn
    as a zero. The legend sits below the axes, off the bars."""
    if rate not in RATE_TITLES:
        raise ValueError(f"rate must be one of {sorted(RATE_TITLES)}, got {rate!r}")
    codes = sorted(summary["reward_code"].unique()) if reward_codes is None else \
        list(reward_codes)
    series = sorted({(a, c) for a, c in zip(summary["algorithm"], summary["cell_size"],
                                            strict=True)}, key=lambda s: (-s[1], s[0]))
    width = 0.8 / max(1, len(series))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(codes) + 2), 4.2))
    x = np.arange(len(codes))
    for k, (algorithm, cell) in enumerate(series):
        rows = summary[(summary["algorithm"] == algorithm) & (summary["cell_size"] == cell)]
        rows = rows.set_index("reward_code")
        mean = np.array([rows[rate].get(c, np.nan) for c in codes], dtype=float) * 100
        low = np.array([rows[f"{rate}_low"].get(c, np.nan) for c in codes], dtype=float) * 100
        high = np.array([rows[f"{rate}_high"].get(c, np.nan) for c in codes], dtype=float) * 100
        error = np.vstack([np.nan_to_num(mean - low), np.nan_to_num(high - mean)])
        positions = x + (k - (len(series) - 1) / 2) * width
        ax.bar(positions, mean, width, yerr=error, capsize=2,
               color=SERIES_COLOURS.get((algorithm, cell), f"C{k}"),
               label=f"{ALGORITHM_LABELS[algorithm]}, {cell:g} m")
        mark_not_run(ax, positions[~np.isfinite(mean)])
    ax.set_xticks(x, [str(c) for c in codes])
    ax.set_xlabel("reward system (Table 5.1: lead robot only; 200–220: Tables 5.4–5.5)")
    ax.set_ylabel("% of test episodes")
    ax.set_ylim(0, 100)
    ax.set_title(title or f"Two robots: {RATE_TITLES[rate]}{_seeds_text(summary)}")
    ax.legend(fontsize=7.5, ncol=min(len(series), 4), loc="upper center",
              bbox_to_anchor=(0.5, -0.2), frameon=False)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig, ax


def draw_frame(ax, episode: dict, step: int) -> None:
    """The grid, goal cell, hose and robots of ``episode`` after ``step`` steps."""
    half, size = 0.5 * episode["workspace"], episode["cell_size"]
    for t in np.arange(-half, half + 1e-9, size):
        ax.axhline(t, color="0.88", lw=0.6)
        ax.axvline(t, color="0.88", lw=0.6)
    corner = episode["goal_cell"] - size / 2
    ax.add_patch(Rectangle(tuple(corner), size, size, color="#b2f2bb", alpha=0.8, zorder=0))
    ax.plot(*episode["hoses"][step].T, color="#1f3b73", lw=2.5)
    ax.plot(0, 0, "ks", ms=6)
    robots = episode["robots"]
    for r in range(robots.shape[1]):
        colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
        ax.plot(*robots[: step + 1, r].T, ":", color=colour, lw=1)
        ax.plot(*robots[step, r], "o", color=colour, ms=9 if r == 0 else 7,
                label=f"robot {r + 1}" + (" (tip)" if r == 0 else ""))
    ax.plot(*episode["goal"], "*", color="#2b8a3e", ms=13)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")


def _acted(episode: dict, step: int, prefix: str) -> str:
    robot, action = episode["actions"][step - 1]
    return f"{prefix}robot {robot + 1} {action}"


def episode_figure(episode: dict, n_panels: int = 4, description: str = ""):
    """A greedy test episode of the team: ``n_panels`` snapshots from start to end.
    ``description`` says what is shown (algorithm, reward system, cell, the seed and
    replicate of the training run) in the title, beside which of the test configurations tried
    (``episode["searched"]``) this is."""
    last = len(episode["hoses"]) - 1
    steps = sorted(set(np.linspace(0, last, min(n_panels, last + 1)).round().astype(int)))
    fig, axes = plt.subplots(1, len(steps), figsize=(3.1 * len(steps), 3.3), squeeze=False)
    for ax, step in zip(axes[0], steps, strict=True):
        draw_frame(ax, episode, step)
        acted = "" if step == 0 else _acted(episode, step, " — ")
        ax.set_title(f"step {step}{acted}", fontsize=9)
        ax.set_xlabel("x (m)")
    axes[0, 0].set_ylabel("y (m)")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    reason = f" ({episode['reason']})" if episode["reason"] else ""
    which = f", test configuration {episode['searched']}" if "searched" in episode else ""
    shown = f"{description}{which}: " if description or which else ""
    fig.suptitle(f"Greedy test episode from a fresh configuration ({shown}"
                 f"{episode['outcome']}{reason})", fontsize=10)
    fig.tight_layout()
    return fig, axes


def episode_frames(episode: dict, dpi: int = 70) -> list[np.ndarray]:
    """RGB frames of every step of ``episode`` (for a GIF)."""
    frames = []
    for step in range(len(episode["hoses"])):
        fig, ax = plt.subplots(figsize=(4, 4), dpi=dpi)
        draw_frame(ax, episode, step)
        acted = "start" if step == 0 else _acted(episode, step, "")
        ax.set_title(f"step {step}: {acted}", fontsize=9)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
        plt.close(fig)
    return frames


def team_size_figure(summary):
    """Success, simulator steps and distinct states visited against the number of robots (one
    line per cell size and algorithm in ``summary``, grouped by ``n_robots``, ``cell_size``,
    ``algorithm`` with the columns ``success``, ``env_steps``, ``states_visited`` and
    ``product_states``). The number of robots is a count, so lines join its values. Training
    cost is drawn as simulator steps, which a re-run reproduces; the wall times are in
    ``data/timings.csv``."""
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.8))
    for (cell, algorithm), rows in summary.groupby(["cell_size", "algorithm"]):
        rows = rows.sort_values("n_robots")
        label = f"{ALGORITHM_LABELS[algorithm]}, {cell:g} m"
        n = rows["n_robots"].to_numpy()
        for ax, column, scale in ((axes[0], "success", 100), (axes[1], "env_steps", 1),
                                  (axes[2], "states_visited", 1)):
            mean = rows[column].to_numpy(dtype=float) * scale
            low = np.nan_to_num(mean - rows[f"{column}_low"].to_numpy(dtype=float) * scale)
            high = np.nan_to_num(rows[f"{column}_high"].to_numpy(dtype=float) * scale - mean)
            ax.errorbar(n, mean, yerr=[low, high], marker="o", capsize=3, label=label)
        axes[2].plot(n, rows["product_states"], "k--", lw=1,
                     label=f"dense product, {cell:g} m")
    axes[0].set_ylabel("success (% of test episodes)")
    axes[0].set_ylim(0, 100)
    axes[1].set_ylabel("simulator steps while training")
    axes[2].set_ylabel("distinct states")
    axes[2].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("robots on the hose")
        ax.set_xticks(sorted(summary["n_robots"].unique()))
        ax.grid(alpha=0.3)
    axes[0].set_title("success" + _seeds_text(summary))
    axes[1].set_title("training cost")
    axes[2].set_title("states visited while training")
    handles, labels = axes[2].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=min(len(labels), 4),
               frameon=False)
    return fig, axes




OUTCOME_COLOURS = {"success": "#2b8a3e", "failure": "#c92a2a", "inconclusive": "#adb5bd"}


def outcome_split_figure(panels):
    """Stacked horizontal bars of the success, failure and inconclusive rates (percent, means
    over seeds) of each row of each ``(title, summary, label column)`` panel, with the success
    interval as an error bar; for the readings of reward 210 and the strain rules."""
    fig, axes = plt.subplots(len(panels), 1, figsize=(8.5, 1.2 + sum(0.42 * len(s) + 0.6
                                                                       for _, s, _ in panels)),
                             gridspec_kw={"height_ratios": [len(s) for _, s, _ in panels]},
                             squeeze=False)
    for ax, (title, summary, labels) in zip(axes[:, 0], panels, strict=True):
        y = np.arange(len(summary))
        left = np.zeros(len(summary))
        for rate, colour in OUTCOME_COLOURS.items():
            values = summary[rate].to_numpy() * 100
            ax.barh(y, values, left=left, color=colour, label=rate, height=0.7)
            if rate == "success":
                error = np.vstack([values - summary["success_low"].to_numpy() * 100,
                                   summary["success_high"].to_numpy() * 100 - values])
                ax.errorbar(values, y, xerr=np.clip(error, 0, None), fmt="none", color="k",
                            capsize=2, lw=0.8)
            left += values
        ax.set_yticks(y, list(labels))
        ax.invert_yaxis()
        ax.set_xlim(0, 100)
        ax.set_title(title, fontsize=10)
    axes[-1, 0].set_xlabel("share of validation episodes (%)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    top = 1 - 0.45 / fig.get_figheight()  # room for one legend row, inches
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, top))
    return fig, axes



def long_curve_figure(curves):
    """Success (percent) on the fixed test configurations against training episodes (log
    scale) of the long two-robot runs (:mod:`hosekit.ch5.team_scale`): one colour per reward
    and reading, a thin line per seed and the mean over seeds in bold."""
    from hosekit.ch5.tables import reading_label

    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    keys = ["reward_code", "distance_reading", "collision_sign"]
    for k, (key, group) in enumerate(curves.groupby(keys, sort=True)):
        code, distance, sign = key
        colour = f"C{k}"
        for _, seed_curve in group.groupby("seed"):
            ax.plot(seed_curve["episodes"], 100 * seed_curve["success"], color=colour, lw=0.6,
                    alpha=0.45)
        mean = group.groupby("episodes")["success"].mean()
        label = f"#{code}" + ("" if code < 200 else f", {reading_label(distance, sign)}")
        seeds = group["seed"].nunique()
        ax.plot(mean.index, 100 * mean.to_numpy(), color=colour, lw=2,
                label=f"{label} ({seeds} seed{'s' if seeds > 1 else ''})")
    ax.set_xscale("log")
    ax.set_xlabel("training episodes")
    ax.set_ylabel("success on the fixed test configurations (%)")
    readings = ", ".join(sorted(curves["reading"].unique()))
    ax.set_title(f"TRQ-learning, two robots, {readings} reading: success against training")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig, ax


__all__ = ["draw_frame", "episode_figure", "episode_frames", "long_curve_figure",
           "outcome_split_figure", "rate_bars", "team_size_figure"]
