"""The learning agents of thesis chapter 4 (Q-learning, Dyna-Q, TRQ-learning) behind one small
interface; their numba kernels are in :mod:`hosekit.agents.kernels`."""

from hosekit.agents.tabular import (
    ALGORITHMS,
    FILE_FORMAT,
    POLICIES,
    AgentCounters,
    AgentSettings,
    DynaQ,
    Evaluation,
    QLearning,
    TabularAgent,
    TRQLearning,
    discrete_sizes,
    make_agent,
    optimal_q_values,
    resolve_deterministic,
    resolve_restore,
    toy_text_restore,
)

__all__ = ["ALGORITHMS", "FILE_FORMAT", "POLICIES", "AgentCounters", "AgentSettings", "DynaQ",
           "Evaluation", "QLearning", "TRQLearning", "TabularAgent", "discrete_sizes",
           "make_agent", "optimal_q_values", "resolve_deterministic", "resolve_restore",
           "toy_text_restore"]
