"""Chapter 2 of the thesis, home of the notebooks ``ch2_proof_of_concept`` and ``ch2_hose_model``.

The §2.2 proof of concept (robots carrying a cable along a line and a path): ``robots`` (the
cables, the robots' drive and the team on a GEDS cable), ``heuristics`` (the segment state of
§2.2.1, the quantised PID of §2.2.2), ``experiments`` (the runs, tables over seeds, the thesis's
claims as measures), ``tables`` (the notebook's settings, sensitivity and replication tables) and
``poc_plots`` (Figs. 2.2–2.7). The GEDS hose model (§2.3): ``validation`` (analytic checks),
``scenarios`` and ``geds_plots`` (Figs. 2.1, 2.8–2.12).
"""
