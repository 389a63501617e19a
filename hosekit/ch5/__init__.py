"""Chapter 5 of the thesis: learning to deploy the hose with one robot (§5.3–5.7, module
:mod:`hosekit.ch5.single`) and with two or more (§5.8–5.9, :mod:`hosekit.ch5.team`): experiment
settings, protocols, tables, replication rows and plots. Home of the notebooks
``ch5_single_robot`` and ``ch5_two_robots``."""
