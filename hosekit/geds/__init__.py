"""The GEDS hose model (thesis §2.3): parameters, energies, dynamics and the :class:`Hose`."""

from hosekit.geds.hose import (
    KINDS,
    Hose,
    MoveResult,
    NotConvergedError,
    NotFiniteError,
    SimulationError,
    StrainLimitError,
)
from hosekit.geds.params import HoseParams, SolverParams

__all__ = ["KINDS", "Hose", "HoseParams", "MoveResult", "NotConvergedError", "NotFiniteError",
           "SimulationError", "SolverParams", "StrainLimitError"]
