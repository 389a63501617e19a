"""Chapter 4 of the thesis: Q-learning, Dyna-Q and TRQ-learning compared on toy-text tasks
(§4.7). Home of the notebook ``ch4_rl_algorithms``."""
