"""Chapter 6 of the thesis, its future work measured: learn on a simple hose model, refine on
GEDS (:mod:`hosekit.ch6.layered`: protocols, model agreement, ceilings, tables; plots in
:mod:`hosekit.ch6.plots`), home of the notebook ``ch6_future_work``; and beyond the tabular
state, deep-RL baselines that see the hose (:mod:`hosekit.ch6.deep`, the optional extra
``hosekit[deep]``), home of the notebook ``ch6_deep_rl``."""
