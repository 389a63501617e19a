"""Reward systems of Table 5.1 (thesis §5.4) and of the team task, Tables 5.4–5.5 (§5.9),
selected by their code.

``outcome`` is the class of the state reached: "goal" (S_G), "failure" (S_F) or "inconclusive"
(S_I). ``distance`` is d(pr, pg) between the robot and the goal, measured as the task's
``reward_distance`` reading says (centimetres by default; cells, or cells between cell
centres, are §5.6's "discrete coordinates": see
:data:`hosekit.deploy.settings.REWARD_DISTANCE_READINGS`); ``i`` and ``c`` are the binary state
variables of the state reached.
"""

from __future__ import annotations

import math

import numpy as np

from hosekit import linalg
from hosekit.deploy.settings import REWARD_CODES, TEAM_REWARD_CODES_ALL

OUTCOMES = ("goal", "failure", "inconclusive")
"""Outcome classes of an episode (§5.3): S_G, S_F, or the step limit reached in S_I."""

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


DISTANCE_FREE = frozenset({10, 20, 50})
"""Systems whose reward on S_I is a constant (0): they need no distance."""


def inconclusive_reward(code: int, distance: float, i: int, c: int) -> float:
    """Reward of an inconclusive state under system ``code``."""
    if code in DISTANCE_FREE:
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


# --- the team task (Tables 5.4–5.5) -----------------------------------------------------------

def spacing_ratio(lead, middle, source=(0.0, 0.0)) -> float:
    """g(pr1, pr2) = max(|r1|, |r2|) of Tables 5.4–5.5, with
    r1 = d(pr1, pr2) / d(pr2, (0, 0)) (∞ if d(pr2, (0, 0)) = 0) and
    r2 = d(pr2, (0, 0)) / d(pr1, pr2) (∞ if d(pr1, pr2) = 0).

    g >= 1, and g = 1 when the middle robot is as far from the source as from the lead robot.
    """
    lead, middle, source = (np.asarray(p, dtype=float) for p in (lead, middle, source))
    outer = linalg.norm(lead - middle)
    inner = linalg.norm(middle - source)
    r1 = outer / inner if inner != 0 else math.inf
    r2 = inner / outer if outer != 0 else math.inf
    return max(abs(r1), abs(r2))


def team_spacing_ratio(robots, source=(0.0, 0.0)) -> float:
    """g for a team: the largest :func:`spacing_ratio` over consecutive triples of the chain
    lead, robot 2, ..., robot n, source. For two robots it is exactly the thesis's g(pr1, pr2);
    for more robots this extension is our choice."""
    chain = [np.asarray(p, dtype=float) for p in robots] + [np.asarray(source, dtype=float)]
    if len(chain) < 3:
        raise ValueError("team_spacing_ratio needs at least two robots")
    return max(spacing_ratio(chain[k], chain[k + 1], chain[k + 2])
               for k in range(len(chain) - 2))


def terminal_rewards(code: int) -> tuple[float, float]:
    """(reward on reaching S_G, reward on reaching S_F) of system ``code``: Table 5.1 for
    10..90, +100 and -100 for the team systems 200, 210, 220 (Tables 5.4-5.5). The two
    differ for every system, so a terminal reward names its outcome."""
    if code in TERMINAL_REWARDS:
        return TERMINAL_REWARDS[code]
    if code not in TEAM_REWARD_TERMS:
        raise ValueError(f"reward code must be one of {TEAM_REWARD_CODES_ALL}, got {code!r}")
    return 100.0, -100.0


TEAM_REWARD_TERMS = {200: (20.0, False), 210: (20.0, True), 220: (70.0, True)}
"""(numerator of the spacing term, whether o(Vr1, Vr2) is added) of systems 200, 210, 220."""


def team_reward(code: int, outcome: str, distance: float, i: int = 0, c: int = 0,
                spacing: float = 1.0, collision_flags: int = 0,
                collision_sign: float = 1.0) -> float:
    """Immediate reward of reaching a state of class ``outcome`` (``"goal"``, ``"failure"``,
    ``"inconclusive"``) under system ``code``.

    Parameters
    ----------
    code
        10..90: Table 5.1 applied to the lead robot (``spacing`` and ``collision_flags`` are
        ignored); 200, 210, 220: Tables 5.4–5.5.
    distance
        d(pr1, pg) in the task's distance unit (cm by default).
    i, c
        The lead robot's binary state variables.
    spacing
        g(pr1, pr2) (:func:`spacing_ratio`), >= 1 or ``math.inf``; the term k/g is 0 at ∞.
    collision_flags
        Σ_i Vr1,i + Σ_i Vr2,i, the number of set V flags over the team.
    collision_sign
        Sign of o(V) in 210 and 220: +1 as printed, -1 the penalty reading
        (``TaskSettings.collision_sign``).

    Notes
    -----
    Tables 5.4–5.5 as written: +100 on S_G, -100 on S_F, and on S_I
    f = -(d/10 + 10 i + 10 c) + k / g  (+ o(V) for 210 and 220), k = 20 (200, 210) or 70 (220),
    o(Vr1, Vr2) = 5 Σ Vr1,i + 5 Σ Vr2,i. The tables add o with a plus sign (thesis text lines
    5218, 5247), so a predicted collision *raises* the reward: ``collision_sign=1`` implements
    the sign as printed, ``-1`` the penalty the term's name suggests.
    """
    if collision_sign not in (1.0, -1.0) or isinstance(collision_sign, bool):
        raise ValueError(f"collision_sign must be 1.0 or -1.0, got {collision_sign!r}")
    if code in REWARD_CODES:
        return reward(code, outcome, distance, i, c)
    if code not in TEAM_REWARD_TERMS:
        raise ValueError(f"reward code must be one of {TEAM_REWARD_CODES_ALL}, got {code!r}")
    if outcome == "goal":
        return 100.0
    if outcome == "failure":
        return -100.0
    if outcome != "inconclusive":
        raise ValueError(f"outcome must be 'goal', 'failure' or 'inconclusive', got {outcome!r}")
    numerator, with_flags = TEAM_REWARD_TERMS[code]
    if not spacing >= 1 and not math.isinf(spacing):
        raise ValueError(f"spacing must be >= 1 or inf (g is a max of x and 1/x), got "
                         f"{spacing!r}")
    value = -(distance / 10.0 + 10.0 * int(i) + 10.0 * int(c))
    value += 0.0 if math.isinf(spacing) else numerator / spacing
    if with_flags:
        value += collision_sign * 5.0 * int(collision_flags)
    return float(value)
