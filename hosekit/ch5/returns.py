"""What each reward system pays for stalling, reaching the goal and failing, from its formulas
alone (thesis Tables 5.1, 5.4–5.5; no learning).

With γ = 0.9 a policy maximises the discounted return, so a reward system whose inconclusive
reward is large enough makes it better to stay inconclusive than to reach the goal, and one whose
inconclusive reward is negative enough makes failing at once (ending the episode) better than
wandering. :func:`reward_returns` measures, for every reward system and every declared reading
of its formulas (the distance unit of ``TaskSettings.reward_distance`` and ``distance_unit``;
the sign of o(V), ``TaskSettings.collision_sign``), which of three plans is best from each
state of the 0.5 m grid:

- **stall**: stay inconclusive until the step limit (the team holds still with None, §5.8; the
  single robot, which has no stay action, cycles between its cell and the best neighbouring
  one; under the thesis reading a move refused at the strain cap also holds still, which the
  single robot never meets), over the task's step limit and over an unbounded horizon;
- **goal**: walk the shortest lattice path to the goal cell (the team's lead robot moves every
  other step, the middle robot holding still between), the inconclusive rewards on the way
  and the goal reward at the end;
- **fail**: end the episode now in S_F.

States are every robot cell, goal cell (not the tip's), i and c (single robot), and for the
team every middle-robot cell and a count of set V flags (0, 1, 4 or 8); robots sit at cell
centres, so the "cells" and "cell_centres" readings coincide here, and i, c and the flags are
held fixed along a plan. The shares are over this enumeration, not over the states a task
visits: they say which readings make stalling or failing optimal *somewhere* and how widely.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pandas as pd

from hosekit import validate
from hosekit.deploy.rewards import TERMINAL_REWARDS, reward, team_reward, team_spacing_ratio
from hosekit.deploy.settings import (
    REWARD_CODES,
    REWARD_DISTANCE_READINGS,
    TEAM_REWARD_CODES,
    THESIS_STEP_LIMITS,
)

RETURN_READINGS = ("centimetres", "metres", "cells")
"""Distance readings of the table (at cell centres "cell_centres" equals "cells")."""

FLAG_COUNTS = (0, 1, 4, 8)
"""Numbers of set V flags enumerated for the team (two robots, four moves each: 0 to 8)."""

SINGLE_STEP_LIMIT = 10
"""The single-robot task's step limit at 0.5 m (thesis §5.6)."""


def _centres(cell_size: float, workspace: float) -> np.ndarray:
    n = int(round(workspace / cell_size))
    half = 0.5 * workspace
    return np.array([((col + 0.5) * cell_size - half, (row + 0.5) * cell_size - half)
                     for row in range(n) for col in range(n)])


def _unit(reading: str, cell_size: float) -> float:
    """Metres per unit of the reward formulas' distance under ``reading``."""
    fields = REWARD_DISTANCE_READINGS[reading]
    return fields["distance_unit"] if fields["reward_distance"] == "unit" else cell_size


def _lattice_path(start: np.ndarray, goal: np.ndarray, cell_size: float) -> list[np.ndarray]:
    """Cell centres after each move of a shortest path (x first, then y), the goal's last."""
    path, point = [], start.copy()
    for axis in (0, 1):
        while abs(goal[axis] - point[axis]) > 1e-9:
            point = point.copy()
            point[axis] += math.copysign(cell_size, goal[axis] - point[axis])
            path.append(point)
    return path


def _discounted(rewards, gamma: float) -> float:
    return float(sum(r * gamma**k for k, r in enumerate(rewards)))


def _single_rows(code: int, reading: str, centres: np.ndarray, cell_size: float,
                 gamma: float, horizon: int) -> dict:
    unit = _unit(reading, cell_size)

    @functools.cache
    def r_i(distance_key: float, i: int, c: int) -> float:
        return reward(code, "inconclusive", distance_key, i, c)

    def r_at(point, goal, i, c):
        return r_i(round(float(np.hypot(*(point - goal))) / unit, 9), i, c)

    r_goal, r_fail = TERMINAL_REWARDS[code]
    records = []
    steps = cell_size * np.array([(0, 1), (0, -1), (1, 0), (-1, 0)])
    half = 0.5 * (len(centres) ** 0.5) * cell_size
    for (a, start), (b, goal) in itertools.product(enumerate(centres), repeat=2):
        if a == b:
            continue
        for i, c in itertools.product((0, 1), repeat=2):
            here = r_at(start, goal, i, c)
            best_t = best_inf = -math.inf
            for step in steps:
                other = start + step
                if np.any(np.abs(other) > half) or np.allclose(other, goal):
                    continue
                there = r_at(other, goal, i, c)
                cycle = [there if k % 2 == 0 else here for k in range(horizon)]
                best_t = max(best_t, _discounted(cycle, gamma))
                best_inf = max(best_inf, (there + gamma * here) / (1 - gamma**2))
            path = _lattice_path(start, goal, cell_size)
            rewards = [r_at(p, goal, i, c) for p in path[:-1]] + [r_goal]
            goal_return = _discounted(rewards, gamma) if len(path) <= horizon else \
                _discounted([r_at(p, goal, i, c) for p in path[:horizon]], gamma)
            records.append((here, best_t, best_inf, goal_return, r_fail))
    return _summary(np.array(records), "single robot", code, reading, 1.0, horizon)


def _team_rows(code: int, reading: str, sign: float, centres: np.ndarray, cell_size: float,
               gamma: float, horizon: int) -> dict:
    unit = _unit(reading, cell_size)

    @functools.cache
    def r_i(distance_key: float, i: int, c: int, spacing: float, flags: int) -> float:
        return team_reward(code, "inconclusive", distance_key, i, c, spacing, flags, sign)

    def keys(lead, middle, goal):
        spacing = team_spacing_ratio([lead, middle])
        return (round(float(np.hypot(*(lead - goal))) / unit, 9),
                round(spacing, 9) if math.isfinite(spacing) else math.inf)

    # The terms in i, c and the flags are constants added to f (Tables 5.4-5.5), and the plans
    # hold them fixed: each plan's return is its return at i = c = 0 and no flag, plus that
    # constant times the discount weights of its inconclusive steps.
    extras = list(itertools.product((0, 1), (0, 1), FLAG_COUNTS))
    records = []
    for (a, lead), (m, middle), (b, goal) in itertools.product(enumerate(centres), repeat=3):
        if a == b or a == m:
            continue
        distance, spacing = keys(lead, middle, goal)
        here = r_i(distance, 0, 0, spacing, 0)
        path = _lattice_path(lead, goal, cell_size)
        rewards, weights = [], []  # the lead moves on even steps, the middle robot holds between
        for k, point in enumerate(path):
            if k:
                rewards.append(r_i(*keys(path[k - 1], middle, goal)[:1], 0, 0,
                                   keys(path[k - 1], middle, goal)[1], 0))
                weights.append(1.0)
            if k == len(path) - 1:
                rewards.append(100.0)
                weights.append(0.0)
            else:
                d, g = keys(point, middle, goal)
                rewards.append(r_i(d, 0, 0, g, 0))
                weights.append(1.0)
        goal_zero = _discounted(rewards[:horizon], gamma)
        goal_weight = _discounted(weights[:horizon], gamma)
        stall_weight = (1 - gamma**horizon) / (1 - gamma)
        for i, c, flags in extras:
            constant = r_i(distance, i, c, spacing, flags) - here
            value = here + constant
            records.append((value, value * stall_weight, value / (1 - gamma),
                            goal_zero + constant * goal_weight, -100.0))
    return _summary(np.array(records), "two robots", code, reading, sign, horizon)


def _summary(records: np.ndarray, task: str, code: int, reading: str, sign: float,
             horizon: int) -> dict:
    r_i, stall_t, stall_inf, goal, fail = records.T
    best = np.argmax(np.stack([goal, stall_t, fail]), axis=0)  # ties: goal first
    return {"task": task, "reward_code": code, "distance_reading": reading,
            "collision_sign": sign, "step_limit": horizon, "states": len(records),
            "inconclusive_min": r_i.min(), "inconclusive_max": r_i.max(),
            "stall_return_min": stall_t.min(), "stall_return_max": stall_t.max(),
            "stall_unbounded_min": stall_inf.min(), "stall_unbounded_max": stall_inf.max(),
            "goal_return_min": goal.min(), "goal_return_max": goal.max(),
            "fail_return": fail[0],
            "goal_optimal": float(np.mean(best == 0)),
            "stall_optimal": float(np.mean(best == 1)),
            "fail_optimal": float(np.mean(best == 2))}


def reward_returns(gamma: float = 0.9, cell_size: float = 0.5,
                   workspace: float = 2.0) -> pd.DataFrame:
    """One row per reward system (Table 5.1 for the single robot; 200, 210, 220 for two robots)
    and reading (distance reading; for 210 and 220 also the sign of o(V)): the range of the
    inconclusive reward, of the stalling return (over the step limit: 10 single, 30 two robots
    at 0.5 m; and unbounded), of the return of walking to the goal, the failure return, and
    the shares of enumerated states where reaching the goal, stalling or failing at once is
    the best of the three plans (see the module docstring)."""
    validate.number("gamma", gamma, 0.0, 1.0, high_open=True)
    validate.positive("cell_size", cell_size, "m")
    validate.positive("workspace", workspace, "m")
    centres = _centres(cell_size, workspace)
    team_limit = THESIS_STEP_LIMITS.get(round(cell_size, 9), max(1, round(15.0 / cell_size)))
    single_limit = max(1, int(round(SINGLE_STEP_LIMIT * 0.5 / cell_size)))
    rows = []
    for reading in RETURN_READINGS:
        rows += [_single_rows(code, reading, centres, cell_size, gamma, single_limit)
                 for code in REWARD_CODES]
        for code in TEAM_REWARD_CODES:
            for sign in ((1.0,) if code == 200 else (1.0, -1.0)):
                rows.append(_team_rows(code, reading, sign, centres, cell_size, gamma,
                                       team_limit))
    return pd.DataFrame(rows)


__all__ = ["RETURN_READINGS", "reward_returns"]
