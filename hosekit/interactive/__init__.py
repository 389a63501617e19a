"""Interactive widgets for the notebooks (JupyterLab, ipywidgets), above the chapters they use.

- :class:`HosePlayground` (chapter 2): move the GEDS hose's tip robot by hand; its force, the
  strain along the hose and the chapter 5 task's verdict on the move under each reading.
- :class:`ConsensusExplorer` (chapter 3): the closed loop of §3.3–3.4 for one seed, with and
  without the hose, beside Tables 3.1–3.2.
- :class:`PolicyReplay` (chapter 5): step through a greedy episode of one learned policy, the
  state it sees and its Q values, for one robot or two.

Each widget is a class holding its state; its callbacks are plain methods, and its ipywidgets
controls are built on first use. Shown as a cell's result it is live where a browser renders
widgets and a static PNG of its current state in a batch run
(:func:`hosekit.report.show_widgets`); it never writes to ``figures/`` or ``data/``.
"""

from hosekit.interactive.consensus import ConsensusExplorer
from hosekit.interactive.playground import HosePlayground, Verdict
from hosekit.interactive.replay import PolicyReplay

__all__ = ["ConsensusExplorer", "HosePlayground", "PolicyReplay", "Verdict"]
