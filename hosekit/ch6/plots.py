"""Figures of the chapter 6 study: GEDS learning curves of the four transfer protocols against
the GEDS simulator steps and the wall time spent training. Every function returns
``(fig, axes)``; saving is :func:`hosekit.report.savefig`."""

from __future__ import annotations

import matplotlib.pyplot as plt

from hosekit.ch6.layered import PROTOCOL_LABELS, PROTOCOLS

PROTOCOL_COLOURS = {"geds": "#1f3b73", "simple_only": "#868e96", "simple_then_trq": "#2b8a3e",
                    "simple_then_q": "#e8590c"}
"""Colour of each protocol's curve."""


def learning_curves_figure(curves, x: str = "geds_steps", level=None, task: str = ""):
    """GEDS greedy test success (mean over seeds at each curve point) against ``x``
    (``"geds_steps"``: GEDS simulator steps spent training, symmetric-log axis so the
    simple-model phase, at 0, shows; ``"train_time_s"``: wall time of both phases), one panel
    per reading and cell size; ``level`` (a frame of :func:`~hosekit.ch6.layered.reach_table`)
    draws the compared success level as a dotted line; ``task`` (e.g. ``"two robots"``) is
    named in the title."""
    panels = sorted({(r, c) for r, c in zip(curves["reading"], curves["cell_size"],
                                            strict=True)}, key=lambda k: (k[0], -k[1]))
    n_cols = max(1, min(2, len(panels)))
    n_rows = (len(panels) + n_cols - 1) // n_cols
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5 * n_cols, 3.4 * n_rows), squeeze=False,
                             sharey=True)
    for ax, (reading, cell) in zip(axes.flat, panels, strict=False):
        part = curves[(curves.reading == reading) & (curves.cell_size == cell)]
        for protocol in PROTOCOLS:
            runs = part[part.protocol == protocol].copy()
            if runs.empty:
                continue
            runs["point"] = runs.groupby("replicate").cumcount()
            mean = runs.groupby("point")[[x, "success"]].mean()
            ax.plot(mean[x], 100 * mean["success"], "o-", ms=3, lw=1.5, clip_on=False,
                    color=PROTOCOL_COLOURS[protocol], label=PROTOCOL_LABELS[protocol])
        if level is not None:
            value = level[(level.reading == reading) & (level.cell_size == cell)]["level"]
            if len(value):
                ax.axhline(100 * float(value.iloc[0]), color="0.4", ls=":", lw=1,
                           label="90 % of (a)'s final success (the level of the reach table)")
        if x == "geds_steps":
            ax.set_xscale("symlog", linthresh=100)
            ax.set_xlabel("GEDS simulator steps spent training")
        else:
            ax.set_xlabel("training wall time, both models (s)")
        ax.set_xlim(left=0)  # steps and seconds start at 0 (no empty negative decade)
        ax.set_title(f"{reading} reading, {cell:g} m cells", fontsize=10)
        ax.set_ylim(0, 100)
    for ax in axes[:, 0]:
        ax.set_ylabel("GEDS greedy test success (%)")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    n_seeds = curves["replicate"].nunique()
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Learning on the simple model, refining on GEDS{f', {task}' if task else ''} "
                 f"(mean of {n_seeds} seeds)", fontsize=11)
    fig.tight_layout()
    return fig, axes
