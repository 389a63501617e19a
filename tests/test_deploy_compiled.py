"""The compiled task kernels of issue 15 (item 2) keep every episode as it was.

Random-action episodes of :class:`~hosekit.deploy.HoseDeployEnv` (every state model, both
readings, 0.5 and 0.2 m cells, the pool of initial states on), of
:class:`~hosekit.deploy.HoseTeamEnv` (2 robots) and of the simple hose model, compared with a
reference recorded from the Python code before the kernels (``tests/data/deploy_episodes.npz``,
written by ``python tests/test_deploy_compiled.py``): observations, rewards, outcomes and
reasons exactly, robot positions and final hose control points within ``TOLERANCE``.
"""

from pathlib import Path

import numpy as np
import pytest

from hosekit.ch5.protocol import notebook_base
from hosekit.ch5.single import DeployRun
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv
from hosekit.deploy.settings import TeamConfig

REFERENCE = Path(__file__).parent / "data" / "deploy_episodes.npz"
TOLERANCE = 1e-12
"""Largest difference of a robot position or control point (m) that still counts as the same
episode (the GEDS integrator itself is untouched; the laying may round differently)."""
N_EPISODES = 40
OUTCOMES = ("inconclusive", "goal", "failure")


def _single(reading: str, state_model: str, cell_size: float, **fields):
    run, _ = notebook_base(DeployRun, reading, robot_max_force=0.0, youngs_modulus=0.0,
                           hose_length=0.0, max_strain=0.0, max_turn_deg=0.0)
    task = run.task.replace(state_model=state_model, cell_size=cell_size, **fields)
    return lambda: HoseDeployEnv(task, hose_params=run.hose, state_pool=True)


def _team(reading: str):
    return lambda: HoseTeamEnv(TeamConfig.for_reading(reading, n_robots=2), state_pool=True)


CASES = {
    **{f"{reading} {model} 0.5": _single(reading, model, 0.5)
       for reading in ("thesis", "physical") for model in ("X0", "X1", "X2", "Xc", "XP")},
    **{f"{reading} {model} 0.2": _single(reading, model, 0.2)
       for reading in ("thesis", "physical") for model in ("X0", "X1")},
    "thesis X1 0.5 simple": _single("thesis", "X1", 0.5, hose_model="simple"),
    "team thesis": _team("thesis"),
    "team physical": _team("physical"),
}


def _episodes(make, seed: int) -> dict:
    """``N_EPISODES`` random-action episodes; the first reset seeded, the pool then grows."""
    env = make()
    rng = np.random.default_rng(seed)
    obs, rewards, outcomes, reasons, robots, control = [], [], [], [], [], []
    for episode in range(N_EPISODES):
        state, _ = env.reset(seed=seed if episode == 0 else None)
        obs.append(state)
        rewards.append(np.nan)
        outcomes.append(-1)
        reasons.append("reset")
        robots.append(env.robots.ravel().copy())
        done = False
        while not done:
            state, r, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
            obs.append(state)
            rewards.append(r)
            outcomes.append(OUTCOMES.index(info["outcome"]))
            reasons.append(info["reason"])
            robots.append(env.robots.ravel().copy())
            done = terminated or truncated
        control.append(env.hose.control_points.copy())
    return {"obs": np.array(obs), "rewards": np.array(rewards), "outcomes": np.array(outcomes),
            "reasons": np.array(reasons), "robots": np.array(robots),
            "control": np.array(control)}


def _key(case: str, field: str) -> str:
    return f"{case}/{field}"


@pytest.fixture(scope="module")
def reference():
    with np.load(REFERENCE) as data:
        return {key: data[key] for key in data.files}


@pytest.mark.parametrize("case", list(CASES))
def test_episodes_unchanged(case, reference):
    seed = list(CASES).index(case)
    got = _episodes(CASES[case], seed)
    for field in ("obs", "outcomes", "reasons"):
        np.testing.assert_array_equal(got[field], reference[_key(case, field)], err_msg=field)
    np.testing.assert_array_equal(got["rewards"], reference[_key(case, "rewards")])
    for field in ("robots", "control"):
        np.testing.assert_allclose(got[field], reference[_key(case, field)], rtol=0,
                                   atol=TOLERANCE, err_msg=field)


if __name__ == "__main__":
    arrays = {}
    for seed, (case, make) in enumerate(CASES.items()):
        for field, value in _episodes(make, seed).items():
            arrays[_key(case, field)] = value
    np.savez_compressed(REFERENCE, **arrays)
    print(f"wrote {REFERENCE} ({len(CASES)} cases)")
