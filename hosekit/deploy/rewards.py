"""Reward systems of Table 5.1 (thesis §5.4), selected by their code.

``outcome`` is the class of the state reached: "goal" (S_G), "failure" (S_F) or "inconclusive"
(S_I). ``distance`` is d(pr, pg) between the robot and the goal, expressed in the task's
distance unit (centimetres by default, see ``TaskConfig.distance_unit``); ``i`` and ``c`` are
the binary state variables of the state reached.
"""

from __future__ import annotations

from hosekit.deploy.config import REWARD_CODES

OUTCOMES = ("goal", "failure", "inconclusive")

TERMINAL_REWARDS = {
    10: (1.0, -1.0), 20: (100.0, -100.0), 30: (100.0, -1000.0), 40: (100.0, -100.0),
    50: (1.0, 0.0), 60: (100.0, -100.0), 70: (100.0, -1000.0), 80: (100.0, -100.0),
    90: (-1000.0, 1000.0),
}
"""(reward on reaching S_G, reward on reaching S_F) of each system, Table 5.1."""


def f30(d, i, c):
    """f30 = -(d/10 + 10 i + 10 c)."""
    return -(d / 10.0 + 10.0 * i + 10.0 * c)


def f40(d, i, c):
    """f40 = (100 - d/2) - 10 i - 10 c."""
    return (100.0 - d / 2.0) - 10.0 * i - 10.0 * c


def f60(d):
    """f60 = 100 - d/2."""
    return 100.0 - d / 2.0


def f70(d, i, c):
    """f70 = (100 - d/2) - 10 i - 10 c (as written in Table 5.1, the same as f40)."""
    return (100.0 - d / 2.0) - 10.0 * i - 10.0 * c


def f80(d, i, c):
    """f80 = -(d/10 + 10 i + 10 c) (as written in Table 5.1, the same as f30)."""
    return -(d / 10.0 + 10.0 * i + 10.0 * c)


def f90(d, i):
    """f90 = d + 100 i."""
    return d + 100.0 * i


def inconclusive_reward(code: int, distance: float, i: int, c: int) -> float:
    """Reward of an inconclusive state under system ``code``."""
    if code in (10, 20, 50):
        return 0.0
    if code == 30:
        return f30(distance, i, c)
    if code == 40:
        return f40(distance, i, c)
    if code == 60:
        return f60(distance)
    if code == 70:
        return f70(distance, i, c)
    if code == 80:
        return f80(distance, i, c)
    return f90(distance, i)


def reward(code: int, outcome: str, distance: float, i: int = 0, c: int = 0) -> float:
    """Immediate reward of reaching a state of class ``outcome`` under system ``code``."""
    if code not in REWARD_CODES:
        raise ValueError(f"reward code must be one of {REWARD_CODES} (Table 5.1), got {code!r}")
    if outcome == "goal":
        return TERMINAL_REWARDS[code][0]
    if outcome == "failure":
        return TERMINAL_REWARDS[code][1]
    if outcome == "inconclusive":
        return float(inconclusive_reward(code, distance, int(i), int(c)))
    raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
