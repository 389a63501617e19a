"""Chapter 6 of the thesis, its future work measured: learn on a simple hose model, refine on
GEDS (:mod:`hosekit.ch6.layered`: protocols, model agreement, ceilings, tables; plots in
:mod:`hosekit.ch6.plots`). Home of the notebook ``ch6_future_work``."""
