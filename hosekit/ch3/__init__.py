"""Chapter 3 of the thesis: consensus-based PI control of a robot formation carrying a hose
(§3.4, Tables 3.1–3.2, Figs. 3.1–3.13). Home of the notebook ``ch3_consensus_control``:
:mod:`~hosekit.ch3.settings`, :mod:`~hosekit.ch3.loop` (the closed loop),
:mod:`~hosekit.ch3.jobs` (the sweeps), :mod:`~hosekit.ch3.tables`, :mod:`~hosekit.ch3.commentary`
and :mod:`~hosekit.ch3.plots`; :mod:`~hosekit.ch3.experiments` gathers the names the notebook
uses."""
