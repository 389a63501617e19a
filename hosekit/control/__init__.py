"""Control of a formation along a path (thesis §2.2, §3.2–3.3): the path ``H(s)``, the consensus
estimator and the PI laws."""

from hosekit.control.consensus import simulate_consensus
from hosekit.control.controllers import cooperation_velocity, tracker_force
from hosekit.control.path import Path

__all__ = ["Path", "cooperation_velocity", "simulate_consensus", "tracker_force"]
