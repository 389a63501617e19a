"""Chapter 3 of the thesis: consensus-based PI control of a robot formation carrying a hose
(§3.4, Tables 3.1–3.2, Figs. 3.1–3.13). Home of the notebook ``ch3_consensus_control``."""
