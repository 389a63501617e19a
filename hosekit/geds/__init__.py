"""The GEDS hose model (thesis §2.3): parameters, energies, dynamics and the :class:`Hose`."""

from hosekit.geds.hose import Hose, MoveResult, SimulationError
from hosekit.geds.params import HoseParams, SolverParams

__all__ = ["Hose", "HoseParams", "MoveResult", "SimulationError", "SolverParams"]
