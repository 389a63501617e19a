"""The compiled task kernels keep every episode as it was.

Random-action episodes of :class:`~hosekit.deploy.HoseDeployEnv` (every state model, both
readings, 0.5 and 0.2 m cells, the pool of initial states on), of
:class:`~hosekit.deploy.HoseTeamEnv` (2 robots) and of the simple hose model, compared with a
reference recorded from the Python code before the kernels (``tests/data/deploy_episodes.npz``,
written by ``python tests/test_deploy_compiled.py``; the GEDS solver of that time,
:data:`EARLIER`): observations, outcomes and reasons exactly,
rewards to ``REWARD_RTOL``, robot positions and final hose control points within ``TOLERANCE``.

The last bit of a float computed by NumPy depends on the host. On an AVX-512 host,
NumPy's own SIMD ``exp``, ``log``, ``hypot`` and ``arctan2`` put up to 7,826 of 100,000 values one
bit off the C library's, which the compiled kernels call. OpenBLAS also picks kernels by CPU. So
the float comparisons with NumPy (:func:`_numpy_math_is_libm`) and with the recorded reference
allow a few ulps; the discrete fields stay exact.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from hosekit.bspline import uniform_samples
from hosekit.ch5.single import DeployRun
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv
from hosekit.deploy.initial import random_polyline, rounded_centerline
from hosekit.deploy.settings import TeamConfig
from hosekit.experiment.protocol import notebook_base

EARLIER = {"dt": 0.2, "friction": "lagged", "newton_tol": 1e-8, "n_quad": 4,
           "newton_stop": "update"}
"""A second GEDS solver of the recorded reference: SolverParams' own defaults at a 0.2 s step."""

REFERENCE = Path(__file__).parent / "data" / "deploy_episodes.npz"
TOLERANCE = 1e-12
"""Largest difference of a robot position or control point (m) that still counts as the same
episode (the GEDS integrator itself is untouched; the laying may round differently)."""
REWARD_RTOL = 1e-13
"""Relative difference of a reward that still counts as the same (a few ulps: the reference was
recorded on a host whose NumPy gave the C library's bits)."""
CENTERLINE_ATOL = 1e-13
"""Largest difference (m) of a compiled centerline point from the NumPy version's where NumPy's
``hypot`` is not the C library's (seen: 1.5e-15 m)."""
RECORDED_RULES = {"strain_cap_fails": True}
"""The reference's rule for a move refused at the strain cap: it failed the episode in both
readings (the thesis reading now refuses it and goes on; this test is about the kernels)."""
N_EPISODES = 40
OUTCOMES = ("inconclusive", "goal", "failure")


def _single(reading: str, state_model: str, cell_size: float, **fields):
    run, _ = notebook_base(DeployRun, reading, robot_max_force=0.0, youngs_modulus=0.0,
                           hose_length=0.0, max_strain=0.0, max_turn_deg=0.0)
    task = run.task.replace(state_model=state_model, cell_size=cell_size, **EARLIER,
                            **RECORDED_RULES, **fields)
    return lambda: HoseDeployEnv(task, hose_params=run.hose, state_pool=True)


def _team(reading: str):
    return lambda: HoseTeamEnv(TeamConfig.for_reading(reading, n_robots=2, **EARLIER,
                                                      **RECORDED_RULES), state_pool=True)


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
    np.testing.assert_allclose(got["rewards"], reference[_key(case, "rewards")], rtol=REWARD_RTOL,
                               atol=0, err_msg="rewards")
    for field in ("robots", "control"):
        np.testing.assert_allclose(got[field], reference[_key(case, field)], rtol=0,
                                   atol=TOLERANCE, err_msg=field)


def _numpy_rounded_centerline(polyline: np.ndarray, corner_radius: float,
                              n_points: int = 400) -> np.ndarray:
    """The polyline with each corner replaced by a tangent circular arc (a fillet) of radius
    ``corner_radius`` (smaller where a segment is too short), and the last segment lengthened
    so that the total length is the polyline's. Returns ``n_points`` points.

    A real hose has no sharp corners, and a cubic spline through samples of one overshoots:
    with sharp 90 degree corners the interpolated hose starts stretched by tens of percent.
    """
    polyline = np.asarray(polyline, dtype=float)
    length = float(np.sum(np.hypot(*np.diff(polyline, axis=0).T)))
    points = [polyline[0]]
    for k in range(1, len(polyline) - 1):
        before, after = polyline[k] - polyline[k - 1], polyline[k + 1] - polyline[k]
        la, lb = np.linalg.norm(before), np.linalg.norm(after)
        da, db = before / la, after / lb
        turn = math.atan2(da[0] * db[1] - da[1] * db[0], float(da @ db))
        if abs(turn) < 1e-9:
            continue
        radius = min(corner_radius, 0.5 * min(la, lb) / math.tan(abs(turn) / 2))
        offset = radius * math.tan(abs(turn) / 2)
        start = polyline[k] - offset * da
        normal = np.array([-da[1], da[0]]) * math.copysign(1.0, turn)
        centre = start + radius * normal
        phi0 = math.atan2(*(start - centre)[::-1])
        arc = np.linspace(0.0, turn, max(3, int(abs(turn) * 20)))
        points.extend(centre + radius * np.column_stack([np.cos(phi0 + arc),
                                                         np.sin(phi0 + arc)]))
    points.append(polyline[-1])
    rounded = np.array(points)
    missing = length - float(np.sum(np.hypot(*np.diff(rounded, axis=0).T)))
    direction = rounded[-1] - rounded[-2]
    rounded[-1] = rounded[-1] + missing * direction / np.linalg.norm(direction)
    return uniform_samples(rounded, n_points)


def _numpy_math_is_libm() -> bool:
    """Whether this NumPy's ``hypot`` gives the C library's bits (``math.hypot``) on a probe of
    10,000 pairs; NumPy's SIMD versions (AVX-512 hosts) differ in the last bit of some."""
    x, y = np.random.default_rng(0).uniform(-7.0, 7.0, (2, 10_000))
    return all(float(h) == math.hypot(a, b) for h, a, b in zip(np.hypot(x, y), x, y, strict=True))


def _assert_same_centerline(got: np.ndarray, want: np.ndarray, exact: bool) -> None:
    if exact:
        np.testing.assert_array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, rtol=0, atol=CENTERLINE_ATOL)


@pytest.mark.parametrize("corners", [1, 2, 4, 7, 12])
def test_rounded_centerline_same_bits_as_numpy(corners):
    """The compiled fillet and resampling give NumPy's bits (pairwise sums past 8 and 128
    points, corners down to straight, radii clipped by short segments), where NumPy's ``hypot``
    is the C library's; within ``CENTERLINE_ATOL`` where it is not."""
    exact = _numpy_math_is_libm()
    rng = np.random.default_rng(corners)
    for _ in range(300):
        polyline = random_polyline(rng, float(rng.uniform(0.3, 3.0)), corners,
                                   float(rng.uniform(10.0, 180.0)))
        radius = float(rng.choice([0.0001, 0.05, 0.2, 1.0]))
        n_points = int(rng.choice([2, 7, 50, 400, 1000]))
        _assert_same_centerline(rounded_centerline(polyline, radius, n_points),
                                _numpy_rounded_centerline(polyline, radius, n_points), exact)
    straight = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    _assert_same_centerline(rounded_centerline(straight, 0.1),
                            _numpy_rounded_centerline(straight, 0.1), exact)


if __name__ == "__main__":
    arrays = {}
    for seed, (case, make) in enumerate(CASES.items()):
        for field, value in _episodes(make, seed).items():
            arrays[_key(case, field)] = value
    np.savez_compressed(REFERENCE, **arrays)
    print(f"wrote {REFERENCE} ({len(CASES)} cases)")
