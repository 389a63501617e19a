"""Chapter 2 of the thesis: the §2.2 proof of concept (robots carrying a cable along a path)
and the GEDS hose model's validation cases and figures (§2.3). Home of the notebooks
``ch2_hose_model`` and ``ch2_proof_of_concept``."""
